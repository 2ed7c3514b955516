// `warpcheck validate --images` per pair, piece by piece (docs/validate-your-warp.md "Warped
// images"): the image metrics (PSNR, SSIM, holes over all / covisible / disoccluded), the
// covisible split (one occlusion ray per target pixel) and reading the candidate file (float
// EXR, 8-bit PNG), in ns per pixel at 320x240 and 1920x1080, on real renders of
// scenes/hills.json (base and a target 2 m forward and 1° yawed).
//
//   bench_image_metrics [--threads N] [google-benchmark flags]
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <unistd.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/warps/covisibility.h>
#include <warpcheck/validate/warps/image_metrics.h>
#include <warpcheck/validate/warps/image_warp.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace warpcheck {
namespace {

const Scene& hills() {
  static const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  return scene;
}

/// A base and a target render, the base's colour as the (unwarped) candidate, its covisible
/// mask, and the candidate written as EXR and PNG.
struct Pair {
  Camera base, target;
  Frame baseFrame, targetFrame;
  WarpedImage candidate;
  std::vector<uint8_t> covisible;
  std::string exrFile, pngFile;
};

std::map<std::pair<int, int>, std::unique_ptr<Pair>>& pairs() {
  static std::map<std::pair<int, int>, std::unique_ptr<Pair>> cache;
  return cache;
}

const Pair& pairAt(int width, int height) {
  auto& cache = pairs();
  auto& slot = cache[{width, height}];
  if (slot) return *slot;
  const Scene& scene = hills();
  auto p = std::make_unique<Pair>();
  const double x = 3000.0, y = 3000.0;
  p->base.intrinsics = Intrinsics::fromHfov(width, height, 60.0);
  p->base.worldFromCamera =
      poseFromHeadingPitchRoll({x, y, scene.terrainHeight(x, y) + 60.0}, 30.0, -10.0, 0.0);
  p->target = p->base;
  Motion m{};
  m[2] = -2.0;  // 2 m forward (p is the point motion)
  m[4] = 0.0175;
  p->target.worldFromCamera = p->base.worldFromCamera * rigidInverse(transformFromMotion(m));
  p->baseFrame = render(scene, p->base);
  p->targetFrame = render(scene, p->target);
  p->candidate = WarpedImage{width, height, 3, p->baseFrame.rgb};
  p->covisible = covisibleFromBase(scene, p->base, p->target, p->targetFrame.depth);
  const std::string stem =
      (std::filesystem::temp_directory_path() /
       ("bench_image_metrics_" + std::to_string(::getpid()) + "_" + std::to_string(width)))
          .string();
  p->exrFile = stem + ".exr";
  p->pngFile = stem + ".png";
  const ExrChannelOut channels[] = {{"B", ExrSampleType::Float, p->baseFrame.rgb.data() + 2, {}, 3},
                                    {"G", ExrSampleType::Float, p->baseFrame.rgb.data() + 1, {}, 3},
                                    {"R", ExrSampleType::Float, p->baseFrame.rgb.data(), {}, 3}};
  writeExrChannels(p->exrFile, width, height, {}, channels);
  std::vector<uint8_t> encoded(p->baseFrame.rgb.size());
  std::transform(p->baseFrame.rgb.begin(), p->baseFrame.rgb.end(), encoded.begin(), linearToSrgb8);
  writeImage8(p->pngFile, width, height, 3, encoded.data());
  slot = std::move(p);
  return *slot;
}

void perPixel(benchmark::State& state, int width, int height) {
  state.counters["ns_per_px"] =
      benchmark::Counter(double(state.iterations()) * double(width) * double(height) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_CompareImages(benchmark::State& state) {
  const int w = int(state.range(0)), h = int(state.range(1));
  const Pair& p = pairAt(w, h);
  for (auto _ : state) {
    ImageMetrics m = compareImages(p.candidate, p.targetFrame.rgb, p.covisible);
    benchmark::DoNotOptimize(m);
  }
  perPixel(state, w, h);
}

void BM_Covisibility(benchmark::State& state) {
  const int w = int(state.range(0)), h = int(state.range(1));
  const Pair& p = pairAt(w, h);
  for (auto _ : state) {
    std::vector<uint8_t> c = covisibleFromBase(hills(), p.base, p.target, p.targetFrame.depth);
    benchmark::DoNotOptimize(c.data());
  }
  perPixel(state, w, h);
}

void BM_ReadCandidate(benchmark::State& state) {
  const int w = int(state.range(0)), h = int(state.range(1));
  const Pair& p = pairAt(w, h);
  const std::string& file = state.range(2) ? p.pngFile : p.exrFile;
  state.SetLabel(state.range(2) ? "png 8-bit sRGB" : "exr float RGB");
  for (auto _ : state) {
    WarpedImage im = readWarpedImage(file);
    benchmark::DoNotOptimize(im.pixels.data());
  }
  perPixel(state, w, h);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({320, 240})->Args({1920, 1080})->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_CompareImages)->Apply(sizes);
BENCHMARK(BM_Covisibility)->Apply(sizes);
BENCHMARK(BM_ReadCandidate)
    ->Args({320, 240, 0})
    ->Args({320, 240, 1})
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace warpcheck

int main(int argc, char** argv) {
  // --threads N (first argument): cap TBB's parallelism, as bench_flow.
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
  for (const auto& [size, pair] : warpcheck::pairs()) {  // the candidate files written above
    std::filesystem::remove(pair->exrFile);
    std::filesystem::remove(pair->pngFile);
  }
  return 0;
}
