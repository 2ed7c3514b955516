#include <fmt/format.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/experiment/experiment_runner.h>

#include <chrono>
#include <cmath>
#include <optional>

namespace warpcheck {

namespace {

/// Applies the experiment's frame limit and resolution override to a loaded path. A new
/// resolution keeps the horizontal field of view and centres the principal point.
void applyOverrides(const ExperimentConfig& c, CameraPath& path) {
  if (c.frameLimit > 0 && int(path.worldFromCamera.size()) > c.frameLimit) {
    path.worldFromCamera.resize(size_t(c.frameLimit));
    path.frames = c.frameLimit;
  }
  if (c.widthOverride > 0) {
    const double scale = double(c.widthOverride) / path.intrinsics.width;
    path.intrinsics =
        Intrinsics::fromFocal(c.widthOverride, c.heightOverride, path.intrinsics.fx * scale);
  }
}

}  // namespace

ExperimentOutcome runExperiment(const ExperimentConfig& config, const std::string& command,
                                const ExperimentProgress& onProgress) {
  const auto start = std::chrono::steady_clock::now();
  ExperimentOutcome outcome;
  std::optional<ScopedPhase> load(std::in_place, &outcome.profile, "scene_build");
  const Scene scene = Scene::load(config.sceneFile);
  const TerrainHeightFn height = terrainHeightOf(scene);
  std::vector<CameraPath> paths;
  long long totalFrames = 0;
  for (const SequenceSpec& spec : config.sequences) {
    paths.push_back(loadCameraPath(spec.pathFile, height));
    applyOverrides(config, paths.back());
    totalFrames += (long long)paths.back().worldFromCamera.size();
  }
  load.reset();

  const auto report = [&](const std::string& label, long long done) {
    if (onProgress) onProgress(label, done, totalFrames);
  };
  long long doneBefore = 0;
  std::string label = config.name;
  for (size_t s = 0; s < config.sequences.size(); ++s) {
    RunOptions options;
    options.occlusion = config.occlusion;
    options.imageMetrics = config.imageMetrics;
    options.timingRepeats = config.timingRepeats;
    options.searchLongestInterval = config.searchLongestInterval;
    options.searchThresholdPx = config.sequences[s].refresh.thresholdPx;
    label = fmt::format("{} [{}]", config.name, config.sequences[s].name);
    options.onFrame = [&](int done, int) { report(label, doneBefore + done); };
    options.profile = &outcome.profile;
    outcome.sequences.push_back(runSequence(scene, paths[s], config.sequences[s], options));
    doneBefore += (long long)paths[s].worldFromCamera.size();
  }
  report(label, doneBefore);
  outcome.metadata = collectRunMetadata(command);
  outcome.metadata.wallSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return outcome;
}

}  // namespace warpcheck
