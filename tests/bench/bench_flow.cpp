// Flow-model throughput beside a streaming copy of the same bytes (docs/design.md §7): ns/pixel and
// bytes/pixel for ground truth (with and without occlusion rays), the depth-image warp (per
// frame and incremental), the linearized flow (setup, evaluation, incremental) and splatting,
// at 320x240 and 1920x1080, on the depth of a real render of scenes/hills.json.
//
//   bench_flow [google-benchmark flags]
//   bench_flow --dump-depth DIR   writes DIR/depth_WxH.npy, DIR/gt_WxH.npy (u, v, mask as
//                                 float32 H x W x 3) and DIR/setup.json for numpy_flow.py
//
// Bytes per pixel count what each model must read and write once (float = 4, mask = 1); the
// "copy" rows stream exactly those bytes with a trivial loop, so the ratio model / copy says
// how far a model is from memory-bound.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/flow/splat.h>
#include <warpcheck/flow/vector_rows.h>
#include <warpcheck/validate/metrics/metrics.h>

namespace warpcheck {
namespace {

constexpr int kRowGrain = 8;  // the models' TBB grain, so the copy has the same parallel shape
constexpr int kRefreshFrames = 30;  // incremental models restart after this many frames

/// One frame of a helicopter at ~30 m/s and 30 fps, banking gently: ego-motion 1 m forward and
/// a little sideways/up, with small rotations; p is the point motion (docs/design.md §3).
Motion benchMotion() {
  return Motion(std::array<double, 6>{0.05, 0.02, -1.0, 0.002, 0.004, 0.001});
}

struct View {
  Camera base, target;
  Frame frame;             ///< depth-only render of the base view
  std::vector<float> rgb;  ///< a synthetic colour image for the splat (its values do not matter)
};

const Scene& hills() {
  static const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  return scene;
}

/// Base camera 60 m above the ground at the terrain centre, heading 30°, pitch −10°, hfov 60°.
const View& view(int width, int height) {
  static std::map<std::pair<int, int>, std::unique_ptr<View>> cache;
  auto& slot = cache[{width, height}];
  if (!slot) {
    const Scene& scene = hills();
    auto v = std::make_unique<View>();
    const double x = 3000.0, y = 3000.0;
    const glm::dvec3 position(x, y, scene.terrainHeight(x, y) + 60.0);
    v->base.intrinsics = Intrinsics::fromHfov(width, height, 60.0);
    v->base.worldFromCamera = poseFromHeadingPitchRoll(position, 30.0, -10.0, 0.0);
    v->target = v->base;
    v->target.worldFromCamera =
        v->base.worldFromCamera * rigidInverse(transformFromMotion(benchMotion()));
    RenderOptions options;
    options.depthOnly = true;
    v->frame = render(scene, v->base, options);
    v->rgb.resize(3 * v->frame.pixelCount());
    for (size_t k = 0; k < v->rgb.size(); ++k) v->rgb[k] = float(k % 251) / 251.0f;
    slot = std::move(v);
  }
  return *slot;
}

glm::dmat4 benchTargetFromBase(const View& v) {
  return targetFromBase(v.base.worldFromCamera, v.target.worldFromCamera);
}

void setCounters(benchmark::State& state, size_t pixels, double bytesPerPixel) {
  const double done = double(state.iterations()) * double(pixels);
  state.counters["ns_per_px"] =
      benchmark::Counter(done * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["bytes_per_px"] = bytesPerPixel;
  state.counters["GBps"] =
      benchmark::Counter(done * bytesPerPixel * 1e-9, benchmark::Counter::kIsRate);
}

int width(const benchmark::State& s) { return int(s.range(0)); }
int height(const benchmark::State& s) { return int(s.range(1)); }

// ---- streaming copies of the bytes the models touch -------------------------------------------

/// Reads depth, writes u and v (and a mask byte): 12 or 13 bytes per pixel, like DI and GT.
/// Vectorised by the compiler (checked with -fopt-info-vec) and run through the models' own
/// row dispatch (flow/vector_isa.h), so it gets the same ISA and parallel shape as DI.
template <bool kWithMask>
[[gnu::always_inline]] inline void copyRow(const float* __restrict depth, float* __restrict u,
                                           float* __restrict v, uint8_t* __restrict mask,
                                           size_t n) {
  for (size_t i = 0; i < n; ++i) {
    u[i] = depth[i];
    v[i] = depth[i];
    if constexpr (kWithMask) mask[i] = uint8_t(std::bit_cast<uint32_t>(depth[i]) >> 24);
  }
}

template <bool kWithMask>
void BM_CopyDepthToFlow(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const size_t w = size_t(width(state)), n = v.frame.pixelCount();
  FlowField out;
  out.allocate(width(state), height(state), kWithMask ? WithMask::kYes : WithMask::kNo);
  const float* depth = v.frame.depth.data();
  for (auto _ : state) {
    forEachRowVectorized(
        height(state), [&](int j) __attribute__((always_inline)) {
          const size_t o = size_t(j) * w;
          copyRow<kWithMask>(depth + o, out.u.data() + o, out.v.data() + o,
                             kWithMask ? out.mask.data() + o : nullptr, w);
        });
    benchmark::DoNotOptimize(out.u.data());
    benchmark::ClobberMemory();
  }
  setCounters(state, n, kWithMask ? 13.0 : 12.0);
}

/// memcpy of 12 bytes per pixel (one depth-sized read and two writes' worth), in parallel.
void BM_Memcpy12(benchmark::State& state) {
  const size_t n = size_t(width(state)) * size_t(height(state));
  std::vector<float> src(3 * n, 1.0f), dst(3 * n, 0.0f);
  const size_t chunk = 3 * size_t(width(state)) * kRowGrain;
  for (auto _ : state) {
    tbb::parallel_for(size_t(0), (src.size() + chunk - 1) / chunk, [&](size_t c) {
      const size_t begin = c * chunk, count = std::min(chunk, src.size() - begin);
      std::memcpy(dst.data() + begin, src.data() + begin, count * sizeof(float));
    });
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  // 12 B read + 12 B write per pixel: twice the traffic of the depth → flow copies.
  setCounters(state, n, 24.0);
}

// ---- models -----------------------------------------------------------------------------------

void BM_GroundTruth(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const glm::dmat4 g = benchTargetFromBase(v);
  FlowField out;
  groundTruthFlow(v.base.intrinsics, v.frame.depth, g, out);  // allocate outside the loop
  for (auto _ : state) {
    groundTruthFlow(v.base.intrinsics, v.frame.depth, g, out);
    benchmark::DoNotOptimize(out.u.data());
  }
  setCounters(state, v.frame.pixelCount(), 13.0);  // depth in; u, v, mask out
}

/// One vector kernel explicitly (0 SSE2, 1 AVX2, 2 AVX-512), to quote each path.
void BM_GroundTruthKernel(benchmark::State& state) {
  const VectorIsa kernels[] = {VectorIsa::Sse2, VectorIsa::Avx2, VectorIsa::Avx512};
  const VectorIsa kernel = kernels[state.range(2)];
  if (!vectorIsaAvailable(kernel)) {
    state.SkipWithError("kernel not available on this CPU");
    return;
  }
  const View& v = view(width(state), height(state));
  const glm::dmat4 g = benchTargetFromBase(v);
  FlowField out;
  detail::groundTruthFlowWith(kernel, v.base.intrinsics, v.frame.depth, g, out);
  for (auto _ : state) {
    detail::groundTruthFlowWith(kernel, v.base.intrinsics, v.frame.depth, g, out);
    benchmark::DoNotOptimize(out.u.data());
  }
  setCounters(state, v.frame.pixelCount(), 13.0);
}

void BM_GroundTruthWithOcclusion(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  FlowField out;
  for (auto _ : state) {
    groundTruthWithVisibility(hills(), v.base, v.target, v.frame.depth, out);
    benchmark::DoNotOptimize(out.mask.data());
  }
  // GT's 13 B, plus per traced pixel: mask re-read (1), depth re-read (4), index (4),
  // direction (12), hit t (4) — the scene's BVH traffic is not counted.
  setCounters(state, v.frame.pixelCount(), 13.0 + 25.0);
}

/// BM_GroundTruthWithOcclusion on the same scene built without the exact terrain fallback:
/// the difference is what the fallback's side tests cost (no segment of this view is
/// re-traced).
void BM_OcclusionWithoutExactFallback(benchmark::State& state) {
  static const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json",
                                         {.robust = true, .exactTerrainFallback = false});
  const View& v = view(width(state), height(state));
  FlowField out;
  for (auto _ : state) {
    groundTruthWithVisibility(scene, v.base, v.target, v.frame.depth, out);
    benchmark::DoNotOptimize(out.mask.data());
  }
  setCounters(state, v.frame.pixelCount(), 13.0 + 25.0);
}

/// The primary (depth-only) render of the same view, the yardstick of docs/design.md §7 for
/// ground truth with visibility; into a reused frame, as the paper run renders.
void BM_PrimaryRender(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  Frame frame;
  RenderOptions options;
  options.depthOnly = true;
  for (auto _ : state) {
    renderInto(hills(), v.base, options, frame);
    benchmark::DoNotOptimize(frame.depth.data());
  }
  setCounters(state, v.frame.pixelCount(), 8.0);  // depth and geometry id written
}

/// One comparison of the paper run (compareFlows: every statistic of both sets), ground truth
/// with masks against the depth-image warp of the same view, per pixel.
void BM_CompareFlows(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  FlowField gt, di;
  groundTruthWithVisibility(hills(), v.base, v.target, v.frame.depth, gt);
  depthImageWarp(v.base.intrinsics, v.frame.depth, benchMotion(), di);
  MetricsScratch scratch;
  for (auto _ : state) {
    benchmark::DoNotOptimize(compareFlows(gt, di, v.frame.depth, gt.mask, scratch));
  }
  // u, v of both flows, depth, mask read; EPE written and read back, compacted copies.
  setCounters(state, v.frame.pixelCount(), 8.0 + 8.0 + 4.0 + 1.0 + 16.0 + 16.0);
}

/// The metrics pass per comparison: the five comparisons of one warped frame of the paper run
/// (validate/experiment/sequence.cpp warpFrame: GT vs DI, DI vs LF on GT's mask, GT vs LF, GT vs each
/// incremental form) in one compareFlowsBatch call; ns_per_px_per_comparison is the goal's unit
/// (docs/design.md §7).
void compareFlowsBatchOnFrame(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const Intrinsics& in = v.base.intrinsics;
  FlowField gt, di, lf, diIncremental, lfIncremental;
  groundTruthWithVisibility(hills(), v.base, v.target, v.frame.depth, gt);
  depthImageWarp(in, v.frame.depth, benchMotion(), di);
  const Motion p = benchMotion();
  const LinearizedFlow lin = linearize(in, v.frame.depth, p * 0.5);  // p0 at half the motion
  evaluate(lin, p, lf);
  IncrementalDepthImageWarp(in, v.frame.depth, p, p).next(diIncremental);
  IncrementalLinearizedFlow(lin, p, p).next(lfIncremental);
  const FlowComparison comparisons[] = {
      {&gt, &di}, {&di, &lf}, {&gt, &lf}, {&gt, &diIncremental}, {&gt, &lfIncremental}};
  FrameMetrics out[std::size(comparisons)];
  MetricsScratch scratch;
  for (auto _ : state) {
    compareFlowsBatch(comparisons, v.frame.depth, gt.mask, out, scratch);
    benchmark::DoNotOptimize(out);
  }
  const double done =
      double(state.iterations()) * double(v.frame.pixelCount()) * double(std::size(comparisons));
  state.counters["ns_per_px_per_comparison"] =
      benchmark::Counter(done * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_CompareFlowsBatch(benchmark::State& state) { compareFlowsBatchOnFrame(state); }

/// The same on one TBB thread: its CPU time is the whole work, which a machine shared with other
/// jobs disturbs less than the wall time of two threads.
void BM_CompareFlowsBatchOneThread(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  compareFlowsBatchOnFrame(state);
}

/// The longest-interval search's statistic alone (meanEndpointErrorAll) on the same inputs.
void BM_MeanEndpointErrorAll(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  FlowField gt, di;
  groundTruthFlow(v.base.intrinsics, v.frame.depth, benchTargetFromBase(v), gt);
  depthImageWarp(v.base.intrinsics, v.frame.depth, benchMotion(), di);
  MetricsScratch scratch;
  for (auto _ : state) {
    benchmark::DoNotOptimize(meanEndpointErrorAll(gt, di, v.frame.depth, scratch));
  }
  setCounters(state, v.frame.pixelCount(), 8.0 + 8.0 + 4.0 + 1.0);
}

/// The same statistic as the search computes it (meanEndpointErrorAllLinearized): the
/// linearized flow evaluated row by row inside the pass, against evaluate() then
/// BM_MeanEndpointErrorAll.
void BM_MeanEndpointErrorAllLinearized(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  FlowField gt;
  groundTruthFlow(v.base.intrinsics, v.frame.depth, benchTargetFromBase(v), gt);
  const LinearizedFlow lf = linearize(v.base.intrinsics, v.frame.depth, benchMotion() * 0.5);
  MetricsScratch scratch;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        meanEndpointErrorAllLinearized(gt, lf, benchMotion(), v.frame.depth, scratch));
  }
  setCounters(state, v.frame.pixelCount(), 8.0 + 48.0 + 4.0 + 1.0);  // truth, 12 floats, depth, mask
}

void BM_DepthImageWarp(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const Motion p = benchMotion();
  FlowField out;
  depthImageWarp(v.base.intrinsics, v.frame.depth, p, out);
  for (auto _ : state) {
    depthImageWarp(v.base.intrinsics, v.frame.depth, p, out);
    benchmark::DoNotOptimize(out.u.data());
  }
  setCounters(state, v.frame.pixelCount(), 12.0);  // depth in; u, v out
}

/// The per-frame warp under one vector ISA explicitly (0 SSE2, 1 AVX2, 2 AVX-512).
void BM_DepthImageWarpIsa(benchmark::State& state) {
  const VectorIsa isas[] = {VectorIsa::Sse2, VectorIsa::Avx2, VectorIsa::Avx512};
  const VectorIsa isa = isas[state.range(2)];
  if (!vectorIsaAvailable(isa)) {
    state.SkipWithError("ISA not available on this CPU");
    return;
  }
  const ScopedVectorIsa scoped(isa);
  BM_DepthImageWarp(state);
}

void BM_DepthImageWarpIncremental(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const Motion p = benchMotion();
  auto di = std::make_unique<IncrementalDepthImageWarp>(v.base.intrinsics, v.frame.depth, p, p);
  FlowField out;
  di->next(out);
  for (auto _ : state) {
    if (di->frame() == kRefreshFrames) {
      // Restart (untimed) like a refresh, so the motion stays a realistic 1..30 frames.
      state.PauseTiming();
      di = std::make_unique<IncrementalDepthImageWarp>(v.base.intrinsics, v.frame.depth, p, p);
      state.ResumeTiming();
    }
    di->next(out);
    benchmark::DoNotOptimize(out.u.data());
  }
  // State N_u, N_v, c read and written (24), deltas read (12), u, v out (8).
  setCounters(state, v.frame.pixelCount(), 44.0);
}

void BM_LinearizeSetup(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const Motion p0 = benchMotion() * 2.0;  // p at half of a 4-frame refresh interval
  // Buffers reused across refreshes, as the sequence runner's gain timing does: a fresh
  // 48 B/px allocation would time page faults (~20 ns/px at 1080p), not the setup.
  LinearizedFlow lf = linearize(v.base.intrinsics, v.frame.depth, p0);
  for (auto _ : state) {
    linearize(v.base.intrinsics, v.frame.depth, p0, lf);
    benchmark::DoNotOptimize(lf.opx.data());
  }
  setCounters(state, v.frame.pixelCount(), 4.0 + 48.0);  // depth in; 12 floats out
}

void BM_LinearizedEvaluate(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const LinearizedFlow lf = linearize(v.base.intrinsics, v.frame.depth, benchMotion() * 2.0);
  const Motion p = benchMotion() * 3.0;
  FlowField out;
  evaluate(lf, p, out);
  for (auto _ : state) {
    evaluate(lf, p, out);
    benchmark::DoNotOptimize(out.u.data());
  }
  setCounters(state, v.frame.pixelCount(), 48.0 + 8.0);  // 12 floats in; u, v out
}

void BM_LinearizedIncremental(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  const Motion p = benchMotion();
  const LinearizedFlow lf = linearize(v.base.intrinsics, v.frame.depth, p * 2.0);
  auto inc = std::make_unique<IncrementalLinearizedFlow>(lf, p, p);
  FlowField out;
  inc->next(out);
  for (auto _ : state) {
    if (inc->frame() == kRefreshFrames) {
      state.PauseTiming();  // restart untimed, as in BM_DepthImageWarpIncremental
      inc = std::make_unique<IncrementalLinearizedFlow>(lf, p, p);
      state.ResumeTiming();
    }
    inc->next(out);
    benchmark::DoNotOptimize(out.u.data());
  }
  // State u, v read and written (16), increments read (8), u, v out (8).
  setCounters(state, v.frame.pixelCount(), 32.0);
}

void BM_Splat(benchmark::State& state) {
  const View& v = view(width(state), height(state));
  FlowField flow;
  groundTruthFlow(v.base.intrinsics, v.frame.depth, benchTargetFromBase(v), flow);
  const int w = width(state), h = height(state);
  SplatResult r;
  splatInto(r, w, h, v.rgb, flow, v.frame.depth);  // allocate outside the loop
  for (auto _ : state) {
    splatInto(r, w, h, v.rgb, flow, v.frame.depth);
    benchmark::DoNotOptimize(r.rgb.data());
  }
  // Sources: rgb 12, flow 8, depth 4 read (rgb gathered again in the resolve pass: 12);
  // targets: key init 8, atomic read-modify-write 16, resolve read 8, rgb 12, covered 1,
  // source 4 written.
  setCounters(state, v.frame.pixelCount(), 24.0 + 12.0 + 49.0);
}

/// "min" over repetitions (--benchmark_repetitions=N): on a shared machine the best run is the
/// one least disturbed by other work, as with numpy_flow.py's best of N.
double minimum(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

void common(benchmark::internal::Benchmark* b) {
  b->UseRealTime()->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", minimum);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({320, 240})->Args({1920, 1080});
  common(b);
}

BENCHMARK(BM_CopyDepthToFlow<true>)->Apply(sizes);
BENCHMARK(BM_CopyDepthToFlow<false>)->Apply(sizes);
BENCHMARK(BM_Memcpy12)->Apply(sizes);
BENCHMARK(BM_GroundTruth)->Apply(sizes);
/// Both sizes under each vector ISA (third argument 0 SSE2, 1 AVX2, 2 AVX-512).
void sizesAndIsas(benchmark::internal::Benchmark* b) {
  for (int isa = 0; isa < 3; ++isa) b->Args({320, 240, isa})->Args({1920, 1080, isa});
  common(b);
}

BENCHMARK(BM_GroundTruthKernel)->Apply(sizesAndIsas);
// The two visibility benchmarks are a contract (docs/design.md §7, read by an outside check as
// BM_GroundTruthWithOcclusion/W/H and BM_PrimaryRender/W/H): UseRealTime() would append
// "/real_time" to their names, so they keep the default name and the ratio is read from the
// JSON's real_time field, which Google Benchmark reports for every benchmark.
void contractSizes(benchmark::internal::Benchmark* b) {
  b->Args({320, 240})->Args({1920, 1080});
  b->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", minimum);
}
BENCHMARK(BM_GroundTruthWithOcclusion)->Apply(contractSizes);
BENCHMARK(BM_PrimaryRender)->Apply(contractSizes);
BENCHMARK(BM_OcclusionWithoutExactFallback)->Apply(sizes);
BENCHMARK(BM_CompareFlows)->Apply(sizes);
BENCHMARK(BM_CompareFlowsBatch)->Apply(sizes);
BENCHMARK(BM_CompareFlowsBatchOneThread)->Apply(sizes);
BENCHMARK(BM_MeanEndpointErrorAll)->Apply(sizes);
BENCHMARK(BM_MeanEndpointErrorAllLinearized)->Apply(sizes);
BENCHMARK(BM_DepthImageWarp)->Apply(sizes);
BENCHMARK(BM_DepthImageWarpIsa)->Apply(sizesAndIsas);
BENCHMARK(BM_DepthImageWarpIncremental)->Apply(sizes);
BENCHMARK(BM_LinearizeSetup)->Apply(sizes);
BENCHMARK(BM_LinearizedEvaluate)->Apply(sizes);
BENCHMARK(BM_LinearizedIncremental)->Apply(sizes);
BENCHMARK(BM_Splat)->Apply(sizes);

// ---- --dump-depth: inputs and reference output for tests/bench/numpy_flow.py -----------------

/// Writes a little-endian float32 .npy (format version 1.0) with the given shape.
void writeNpy(const std::string& path, const std::vector<size_t>& shape, const float* data,
              size_t count) {
  std::string dims;
  for (size_t d : shape) dims += fmt::format("{}, ", d);
  if (shape.size() > 1) dims.resize(dims.size() - 2);
  std::string header =
      fmt::format("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}), }}", dims);
  // Magic (6) + version (2) + header length (2) + header, padded with spaces to 64 bytes and
  // ended by a newline (the .npy format's alignment rule).
  const size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const uint16_t len = uint16_t(header.size());
  const char lenBytes[2] = {char(len & 0xFF), char(len >> 8)};
  out.write(lenBytes, 2);
  out.write(header.data(), std::streamsize(header.size()));
  out.write(reinterpret_cast<const char*>(data), std::streamsize(count * sizeof(float)));
  if (!out) throw std::runtime_error("cannot write " + path);
}

int dumpDepth(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::fprintf(stderr, "bench_flow: error: %s: cannot create the directory (%s)\n", dir.c_str(),
                 ec.message().c_str());
    return 2;
  }
  std::string json = "{\n  \"views\": [\n";
  bool first = true;
  for (auto [w, h] : {std::pair{320, 240}, std::pair{1920, 1080}}) {
    const View& v = view(w, h);
    const size_t n = v.frame.pixelCount();
    writeNpy(fmt::format("{}/depth_{}x{}.npy", dir, w, h), {size_t(h), size_t(w)},
             v.frame.depth.data(), n);
    FlowField flow;
    groundTruthFlow(v.base.intrinsics, v.frame.depth, benchTargetFromBase(v), flow);
    std::vector<float> uvm(3 * n);
    for (size_t k = 0; k < n; ++k) {
      uvm[3 * k] = flow.u[k];
      uvm[3 * k + 1] = flow.v[k];
      uvm[3 * k + 2] = float(flow.mask[k]);
    }
    writeNpy(fmt::format("{}/gt_{}x{}.npy", dir, w, h), {size_t(h), size_t(w), 3}, uvm.data(),
             uvm.size());
    const glm::dmat4 g = benchTargetFromBase(v);
    std::string rows;
    for (int r = 0; r < 4; ++r) {
      rows += fmt::format("[{:.17g}, {:.17g}, {:.17g}, {:.17g}]{}", g[0][r], g[1][r], g[2][r],
                          g[3][r], r < 3 ? ", " : "");
    }
    const Intrinsics& in = v.base.intrinsics;
    json += fmt::format(
        "{}    {{\"width\": {}, \"height\": {}, \"fx\": {:.17g}, \"fy\": {:.17g}, \"cx\": {:.17g}, "
        "\"cy\": {:.17g}, \"depth\": \"depth_{}x{}.npy\", \"gt\": \"gt_{}x{}.npy\", "
        "\"target_from_base\": [{}]}}",
        first ? "" : ",\n", w, h, in.fx, in.fy, in.cx, in.cy, w, h, w, h, rows);
    first = false;
  }
  json += "\n  ]\n}\n";
  std::ofstream(dir + "/setup.json") << json;
  std::printf("wrote %s/setup.json and the depth/gt .npy files\n", dir.c_str());
  return 0;
}

}  // namespace
}  // namespace warpcheck

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--dump-depth") == 0) {
    try {
      return warpcheck::dumpDepth(argv[2]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_flow: error: %s\n", e.what());
      return 2;
    }
  }
  // --threads N (first argument): cap TBB's parallelism, e.g. 1 for stable CPU-time numbers on
  // a shared machine.
  std::unique_ptr<tbb::global_control> threads;
  if (argc >= 3 && std::strcmp(argv[1], "--threads") == 0) {
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    size_t(std::max(1, std::atoi(argv[2]))));
    argv[2] = argv[0];
    argv += 2;
    argc -= 2;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
