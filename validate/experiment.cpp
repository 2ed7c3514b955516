#include <warpcheck/validate/experiment.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include <warpcheck/raytrace/input_error.h>
#include <warpcheck/raytrace/strict_json.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

std::string resolveExisting(JsonObject& o, const char* key, const fs::path& baseDir) {
  const std::string given = o.string(key);
  const fs::path resolved = fs::path(given).is_absolute() ? fs::path(given) : baseDir / given;
  // The error_code overloads: a name the OS refuses (e.g. ENAMETOOLONG) is an InputError too,
  // not a std::filesystem::filesystem_error.
  std::error_code ec;
  if (!fs::is_regular_file(resolved, ec)) {
    o.fail(key,
           ec ? fmt::format("\"{}\" cannot be checked: {} (resolved to {})", given, ec.message(),
                            resolved.string())
              : fmt::format("\"{}\" does not exist (resolved to {})", given, resolved.string()));
  }
  return resolved.lexically_normal().string();
}

/// "refresh": {"policy": "open", "interval": N} or {"policy": "closed", "threshold_px", …}.
RefreshPolicy parseRefresh(JsonObject o, const RefreshPolicy& defaults) {
  RefreshPolicy r = defaults;
  const std::string policy = o.choice("policy", {"open", "closed"},
                                      r.kind == RefreshPolicy::Kind::Open ? "open" : "closed");
  r.kind = policy == "open" ? RefreshPolicy::Kind::Open : RefreshPolicy::Kind::Closed;
  r.interval = int(o.integer("interval", r.interval, 1, 100000));
  r.thresholdPx = o.number("threshold_px", r.thresholdPx, Range::positive());
  const std::string predictor =
      o.choice("predictor", {"sample", "bound"},
               r.predictor == RefreshPolicy::Predictor::Sample ? "sample" : "bound");
  r.predictor =
      predictor == "sample" ? RefreshPolicy::Predictor::Sample : RefreshPolicy::Predictor::Bound;
  r.sampleStridePx = int(o.integer("sample_stride_px", r.sampleStridePx, 1, 1024));
  r.initialInterval = int(o.integer("initial_interval", r.initialInterval, 1, 100000));
  r.maxInterval = int(o.integer("max_interval", r.maxInterval, 1, 100000));
  o.finish();
  return r;
}

SequenceSpec parseSequence(JsonObject o, const fs::path& baseDir, const RefreshPolicy& defaults) {
  SequenceSpec s;
  s.pathFile = resolveExisting(o, "path", baseDir);
  s.name = o.string("name", fs::path(s.pathFile).stem().string());
  s.refresh = o.has("refresh") ? parseRefresh(o.object("refresh"), defaults) : defaults;
  if (o.has("candidate")) {
    const std::string given = o.string("candidate");
    const fs::path dir = fs::path(given).is_absolute() ? fs::path(given) : baseDir / given;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      o.fail("candidate",
             ec ? fmt::format("\"{}\" cannot be checked: {} (resolved to {})", given, ec.message(),
                              dir.string())
                : fmt::format("\"{}\" is not a directory (resolved to {})", given, dir.string()));
    }
    s.candidateDir = dir.lexically_normal().string();
  }
  if (o.has("paper")) {
    JsonObject paper = o.object("paper");
    s.paperRefresh = paper.number("refresh", Range::positive());
    s.paperMaxMsePx = paper.number("max_mse_px", Range::nonNegative());
    s.paperGain = paper.number("gain", Range::positive());
    s.hasPaperValues = true;
    paper.finish();
  }
  o.finish();
  return s;
}

}  // namespace

ExperimentConfig loadExperiment(const std::string& path) {
  return parseExperiment(loadJsonFile(path), path);
}

ExperimentConfig parseExperiment(const nlohmann::json& value, const std::string& path) {
  JsonObject o(value, path);
  const fs::path baseDir = fs::path(path).parent_path();
  ExperimentConfig c;
  c.file = path;
  c.name = o.string("name", fs::path(path).stem().string());
  o.string("description", "");
  c.sceneFile = resolveExisting(o, "scene", baseDir);
  const RefreshPolicy defaults =
      o.has("refresh") ? parseRefresh(o.object("refresh"), RefreshPolicy{}) : RefreshPolicy{};
  const nlohmann::json& sequences = o.raw("sequences");
  if (!sequences.is_array() || sequences.empty()) {
    o.fail("sequences", "expected a non-empty array of sequence objects");
  }
  for (size_t i = 0; i < sequences.size(); ++i) {
    c.sequences.push_back(parseSequence(
        JsonObject(sequences[i], path, fmt::format("/sequences/{}", i)), baseDir, defaults));
  }
  c.occlusion = o.boolean("occlusion", c.occlusion);
  c.imageMetrics = o.boolean("image_metrics", c.imageMetrics);
  c.timingRepeats = int(o.integer("timing_repeats", c.timingRepeats, 1, 1000));
  c.searchLongestInterval = o.boolean("search_longest_interval", c.searchLongestInterval);
  c.frameLimit = int(o.integer("frame_limit", 0, 0, 1000000));
  if (o.has("resolution")) {
    const auto wh = o.numbers("resolution", 2, Range::closed(1, 16384));
    if (wh[0] != std::floor(wh[0]) || wh[1] != std::floor(wh[1])) {
      o.fail("resolution", "width and height must be integers");
    }
    c.widthOverride = int(wh[0]);
    c.heightOverride = int(wh[1]);
  }
  o.finish();
  return c;
}

std::string scenesDirectory() {
#ifdef WARPCHECK_SOURCE_SCENES_DIR
  if (fs::is_directory(WARPCHECK_SOURCE_SCENES_DIR)) return WARPCHECK_SOURCE_SCENES_DIR;
#endif
#ifdef WARPCHECK_INSTALLED_SCENES_DIR
  if (fs::is_directory(WARPCHECK_INSTALLED_SCENES_DIR)) return WARPCHECK_INSTALLED_SCENES_DIR;
#endif
  throw RuntimeFailure("cannot find the scenes/ folder (neither the source tree nor the install)");
}

}  // namespace warpcheck
