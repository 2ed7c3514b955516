// `warpcheck validate` per pair at 320x240 and 1920x1080 (docs/validate-your-warp.md
// "Performance"): the whole judgement of one pair (validateDataset over a one-pair dataset: the
// base frame EXR, the truth EXR, the candidate file, the metrics) beside its parts — reading
// the candidate in each format, reading the truth, and the metrics alone (compareFlows over
// the all and noc sets) — so that the README can say what dominates.
//
//   bench_validate [google-benchmark flags]
//
// The dataset is exported once per size into a temporary directory from scenes/hills.json and a
// two-frame forward flight; the candidate is the truth plus (0.25, 0) px.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/metrics/metrics.h>
#include <warpcheck/validate/warps/validation.h>
#include <warpcheck/validate/warps/warp.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

/// A one-pair dataset of the given size and the candidate files beside it.
struct BenchDataset {
  fs::path root;
  DatasetIndex index;
  FlowField truth;
  std::vector<float> depth;
  std::string candidateDir(const std::string& ext) const { return (root / ("cand" + ext)).string(); }
  std::string candidateFile(const std::string& ext) const {
    return candidateDir(ext) + "/000000-000001" + ext;
  }
};

const char* const kFormats[] = {".flo", ".exr", ".npy", ".pfm", ".png"};

BenchDataset makeDataset(int width, int height) {
  BenchDataset ds;
  ds.root = fs::temp_directory_path() / fmt::format("warpcheck_bench_validate_{}_{}x{}",
                                                    ::getpid(), width, height);
  fs::remove_all(ds.root);
  fs::create_directories(ds.root);
  const Scene scene =
      Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  const std::string pathFile = (ds.root / "path.json").string();
  std::ofstream(pathFile) << fmt::format(
      R"({{"name": "bench", "fps": 30, "frames": 2,
          "camera": {{"width": {}, "height": {}, "hfov_deg": 60}},
          "start": {{"position_m": [0, 0], "altitude_agl_m": 60, "heading_deg": 30,
                     "pitch_deg": -10, "roll_deg": 0}},
          "ego_velocity": {{"tz_kmh": 150, "ry_deg_s": 3}}}})",
      width, height);
  const CameraPath path =
      loadCameraPath(pathFile, [&](double x, double y) { return scene.terrainHeight(x, y); });
  DatasetOptions options;
  options.refresh = 1;
  options.models = {"gt"};
  exportDataset(scene, path, options, (ds.root / "ds").string(), "hills.json", pathFile);
  ds.index = readDatasetIndex((ds.root / "ds").string());
  ds.truth = readFlowFile(ds.index.pathOf(ds.index.pairs.at(0).flow));
  ds.depth = readFrameExr(ds.index.pathOf(ds.index.frames.at(0).image)).depth;
  FlowField candidate = ds.truth;
  candidate.mask.clear();
  for (float& u : candidate.u) u += 0.25f;
  for (const char* ext : kFormats) {
    fs::create_directories(ds.candidateDir(ext));
    writeFlowFile(ds.candidateFile(ext), candidate);
  }
  return ds;
}

/// One dataset per size for the whole process, removed at exit.
const BenchDataset& dataset(int width, int height) {
  struct Cache {
    std::map<std::pair<int, int>, BenchDataset> sets;
    ~Cache() {
      for (auto& [size, ds] : sets) fs::remove_all(ds.root);
    }
  };
  static Cache cache;
  auto it = cache.sets.find({width, height});
  if (it == cache.sets.end()) it = cache.sets.emplace(std::pair{width, height}, makeDataset(width, height)).first;
  return it->second;
}

void perPixel(benchmark::State& state, const BenchDataset& ds) {
  const double pixels = double(ds.truth.pixelCount());
  state.counters["ns_per_px"] =
      benchmark::Counter(pixels * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                            benchmark::Counter::kInvert);
}

void BM_ValidatePair(benchmark::State& state) {
  const BenchDataset& ds = dataset(int(state.range(0)), int(state.range(1)));
  const std::unique_ptr<Warp> warp = makeCandidateDirWarp(ds.candidateDir(".flo"), "");
  for (auto _ : state) {
    ValidationResult r = validateDataset(ds.index, *warp);
    benchmark::DoNotOptimize(r.pairs.front().metrics.noc.meanPx);
  }
  perPixel(state, ds);
}

void BM_ReadCandidate(benchmark::State& state, const char* ext) {
  const BenchDataset& ds = dataset(int(state.range(0)), int(state.range(1)));
  const std::string file = ds.candidateFile(ext);
  for (auto _ : state) {
    FlowField f = readFlowFile(file);
    benchmark::DoNotOptimize(f.u.data());
  }
  perPixel(state, ds);
}

void BM_ReadTruthAndBaseFrame(benchmark::State& state) {
  const BenchDataset& ds = dataset(int(state.range(0)), int(state.range(1)));
  for (auto _ : state) {
    FlowField truth = readFlowFile(ds.index.pathOf(ds.index.pairs[0].flow));
    Frame base = readFrameExr(ds.index.pathOf(ds.index.frames[0].image));
    benchmark::DoNotOptimize(truth.u.data());
    benchmark::DoNotOptimize(base.depth.data());
  }
  perPixel(state, ds);
}

void BM_CompareFlows(benchmark::State& state) {
  const BenchDataset& ds = dataset(int(state.range(0)), int(state.range(1)));
  const FlowField candidate = readFlowFile(ds.candidateFile(".flo"));
  for (auto _ : state) {
    FrameMetrics m = compareFlows(ds.truth, candidate, ds.depth);
    benchmark::DoNotOptimize(m.noc.meanPx);
  }
  perPixel(state, ds);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({320, 240})->Args({1920, 1080})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_ValidatePair)->Apply(sizes);
BENCHMARK(BM_ReadTruthAndBaseFrame)->Apply(sizes);
BENCHMARK(BM_CompareFlows)->Apply(sizes);
BENCHMARK_CAPTURE(BM_ReadCandidate, flo, ".flo")->Apply(sizes);
BENCHMARK_CAPTURE(BM_ReadCandidate, exr, ".exr")->Apply(sizes);
BENCHMARK_CAPTURE(BM_ReadCandidate, npy, ".npy")->Apply(sizes);
BENCHMARK_CAPTURE(BM_ReadCandidate, pfm, ".pfm")->Apply(sizes);
BENCHMARK_CAPTURE(BM_ReadCandidate, kitti_png, ".png")->Apply(sizes);

}  // namespace
}  // namespace warpcheck

BENCHMARK_MAIN();
