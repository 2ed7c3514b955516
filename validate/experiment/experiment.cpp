#include <warpcheck/validate/experiment/experiment.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

std::string resolveExisting(JsonObject& o, const char* key, const fs::path& baseDir) {
  const std::string given = o.string(key);
  const fs::path resolved = fs::path(given).is_absolute() ? fs::path(given) : baseDir / given;
  // The same rule as every reader (raytrace/io/input_file.h), so "is a directory" or "is a FIFO"
  // is said here, at the key, before any work.
  if (const auto problem = inputFileProblem(resolved.string(), kMaxJsonFileBytes)) {
    o.fail(key, fmt::format("\"{}\" {} (resolved to {})", given, *problem, resolved.string()));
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
  r.thresholdPx = o.number("threshold_px", r.thresholdPx, Range{0.0, kMaxThresholdPx, true, false});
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
  const bool named = o.has("name");
  s.name = o.string("name", fs::path(s.pathFile).stem().string());
  if (const auto problem = outputNameProblem(s.name)) {
    o.fail(named ? "name" : "path",
           named ? *problem
                 : fmt::format("the default sequence name \"{}\" (the path's stem) {}; give a "
                               "\"name\"",
                               s.name, *problem));
  }
  s.refresh = o.has("refresh") ? parseRefresh(o.object("refresh"), defaults) : defaults;
  if (o.has("linearization")) {
    const std::string rule = o.choice("linearization", {"half", "start", "end"});
    s.linearization = rule == "start" ? LinearizationRule::kStart
                      : rule == "end" ? LinearizationRule::kEnd
                                      : LinearizationRule::kHalf;
  }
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

std::optional<std::string> outputNameProblem(std::string_view name) {
  if (name.empty()) return std::string("must not be empty");
  if (name.size() > kMaxOutputNameChars) {
    return fmt::format("is {} characters long, above the cap of {}", name.size(),
                       kMaxOutputNameChars);
  }
  if (name == "." || name == "..") {
    return fmt::format("\"{}\" is not allowed (it would name a directory above or at --out)", name);
  }
  for (const char c : name) {
    const bool allowed = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                         (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
    if (!allowed) {
      return fmt::format(
          "\"{}\" has a character outside [A-Za-z0-9._-] (it names a directory "
          "under --out)",
          name);
    }
  }
  return std::nullopt;
}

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
    const std::string where = fmt::format("/sequences/{}", i);
    c.sequences.push_back(parseSequence(JsonObject(sequences[i], path, where), baseDir, defaults));
    // Each sequence writes sequences/<name>/ under --out: a repeated name would overwrite.
    for (size_t k = 0; k < i; ++k) {
      if (c.sequences[k].name == c.sequences[i].name) {
        throw InputError(path, where + "/name",
                         fmt::format("\"{}\" is also the name of /sequences/{}; names must be "
                                     "unique",
                                     c.sequences[i].name, k));
      }
    }
  }
  c.occlusion = o.boolean("occlusion", c.occlusion);
  c.imageMetrics = o.boolean("image_metrics", c.imageMetrics);
  c.timingRepeats = int(o.integer("timing_repeats", c.timingRepeats, 1, 1000));
  c.searchLongestInterval = o.boolean("search_longest_interval", c.searchLongestInterval);
  c.frameLimit = int(o.integer("frame_limit", 0, 0, 1000000));
  if (o.has("resolution")) {
    const auto wh = o.numbers("resolution", 2, Range::closed(1, kMaxImageSide));
    if (wh[0] != std::floor(wh[0]) || wh[1] != std::floor(wh[1])) {
      o.fail("resolution", "width and height must be integers");
    }
    if (!imageSizeWithinCaps((long long)wh[0], (long long)wh[1])) {
      o.fail("resolution", fmt::format("{}x{} = {} pixels is above the cap of {} (kMaxImagePixels)",
                                       wh[0], wh[1], wh[0] * wh[1], kMaxImagePixels));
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
