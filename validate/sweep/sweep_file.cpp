#include <warpcheck/validate/sweep/sweep_file.h>

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/scene/scene_desc.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/experiment/experiment.h>

namespace warpcheck {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

enum Axis : size_t {
  kDof = 0, kSpeed, kRefresh, kLinearization, kResolution, kHfov, kFps, kScene, kSceneSeed,
  kAltitude
};

/// One value of one axis; `value` is null for an axis the sweep does not list (the job keeps
/// what its path and scene files say).
struct AxisValue {
  json value;
  std::string text;      ///< as printed in sweep.csv (empty: filled from the resolved files)
  std::string where;     ///< JSON path of the value
  std::string resolved;  ///< scene and dof: the file the value names
};

/// The single-DOF names and the camera-path key prefix of each (flow/camera_path.h).
constexpr std::array<std::pair<const char*, const char*>, 6> kSingleDofs = {
    {{"Tx", "tx"}, {"Ty", "ty"}, {"Tz", "tz"}, {"Rx", "rx"}, {"Ry", "ry"}, {"Rz", "rz"}}};

const char* singleDofKey(const std::string& dof) {
  for (const auto& [name, key] : kSingleDofs)
    if (dof == name) return key;
  return nullptr;
}

/// Everything a combination is resolved against.
struct SweepContext {
  std::string file;
  fs::path baseDir;
  std::map<std::string, std::string> dofPaths;  ///< dof name -> camera path file
  std::string defaultScene, defaultSceneText;
  double thresholdPx = 0.5;
  json runOptions;  ///< frame_limit, occlusion, image_metrics, timing_repeats, search_longest
  std::map<std::string, json> loaded;  ///< JSON files read so far
};

const json& loadCached(SweepContext& ctx, const std::string& file) {
  auto it = ctx.loaded.find(file);
  if (it == ctx.loaded.end()) it = ctx.loaded.emplace(file, loadJsonFile(file)).first;
  return it->second;
}

std::string resolveFile(const JsonObject& o, const std::string& key, const std::string& given,
                        const fs::path& baseDir) {
  const fs::path resolved = fs::path(given).is_absolute() ? fs::path(given) : baseDir / given;
  if (const auto problem = inputFileProblem(resolved.string(), kMaxJsonFileBytes)) {
    o.fail(key, fmt::format("\"{}\" {} (resolved to {})", given, *problem, resolved.string()));
  }
  // Absolute: a job's resolved scene is written elsewhere, and its heightmap is found from here.
  return fs::absolute(resolved).lexically_normal().string();
}

// ---- one axis value -----------------------------------------------------------------------

/// A one-element holder so a list element can be read with JsonObject's checks and named
/// "/axes/<axis>/<i>" in messages.
struct Element {
  json holder;
  JsonObject view;
  std::string key;
  Element(const json& v, const std::string& file, const std::string& parent, std::string k)
      : holder(json::object({{k, v}})), view(holder, file, parent), key(std::move(k)) {}
};

std::string numberText(double v) { return fmt::format("{}", v); }

AxisValue parseDof(Element& e, const SweepContext& ctx) {
  const std::string dof = e.view.string(e.key);
  const auto it = ctx.dofPaths.find(dof);
  if (it == ctx.dofPaths.end()) {
    std::string names;
    for (const auto& [name, file] : ctx.dofPaths) names += (names.empty() ? "" : ", ") + name;
    e.view.fail(e.key, fmt::format("\"{}\" is not a DOF or named combination (expected one of: "
                                   "{}; add others under \"paths\")",
                                   dof, names));
  }
  return {dof, dof, e.view.pathOf(e.key), it->second};
}

AxisValue parseSpeed(Element& e) {
  const json& v = e.view.raw(e.key);
  const std::string where = e.view.pathOf(e.key);
  // A multiplier of the path's velocity; the path parser caps the result (3600 km/h, 720°/s).
  if (v.is_number()) {
    const double m = checkedNumber(v, e.view.file(), where, Range{0.0, 1000.0, true, false});
    return {json::object({{"multiplier", m}}), numberText(m) + "x", where, ""};
  }
  if (!v.is_object()) {
    throw InputError(e.view.file(), where,
                     fmt::format("expected a multiplier (number) or {{\"kmh\": v}} or "
                                 "{{\"deg_s\": v}}, got {}",
                                 shortDump(v)));
  }
  JsonObject o(v, e.view.file(), where);
  if (o.has("kmh") == o.has("deg_s")) {
    throw InputError(e.view.file(), where,
                     fmt::format("expected a multiplier (number) or {{\"kmh\": v}} (Tx, Ty, Tz) "
                                 "or {{\"deg_s\": v}} (Rx, Ry, Rz), got {}",
                                 shortDump(v)));
  }
  const bool kmh = o.has("kmh");
  const double value = kmh ? o.number("kmh", Range::closed(0, 3600))
                           : o.number("deg_s", Range::closed(0, 720));
  o.finish();
  return {json::object({{kmh ? "kmh" : "deg_s", value}}), numberText(value) + (kmh ? "kmh" : "deg_s"),
          where, ""};
}

AxisValue parseRefreshValue(Element& e) {
  const json& v = e.view.raw(e.key);
  const std::string where = e.view.pathOf(e.key);
  if (v.is_number()) {
    const double n = checkedNumber(v, e.view.file(), where, Range::closed(1, 100000));
    if (n != std::floor(n)) {
      throw InputError(e.view.file(), where,
                       fmt::format("an open-loop interval must be an integer number of frames, "
                                   "got {}",
                                   n));
    }
    return {json::object({{"policy", "open"}, {"interval", int(n)}}), numberText(n), where, ""};
  }
  JsonObject o(v, e.view.file(), where);
  const double t = o.number("threshold_px", Range{0.0, kMaxThresholdPx, true, false});
  o.finish();
  return {json::object({{"policy", "closed"}, {"threshold_px", t}}), "closed:" + numberText(t),
          where, ""};
}

AxisValue parseLinearization(Element& e) {
  const std::string rule = e.view.choice(e.key, {"half", "start", "end"});
  return {rule, rule, e.view.pathOf(e.key), ""};
}

AxisValue parseResolution(Element& e) {
  const auto wh = e.view.numbers(e.key, 2, Range::closed(1, kMaxImageSide));
  if (wh[0] != std::floor(wh[0]) || wh[1] != std::floor(wh[1])) {
    e.view.fail(e.key, "width and height must be integers");
  }
  if (!imageSizeWithinCaps((long long)wh[0], (long long)wh[1])) {
    e.view.fail(e.key, fmt::format("{}x{} is above the cap of {} pixels (kMaxImagePixels)", wh[0],
                                   wh[1], kMaxImagePixels));
  }
  return {json::array({int(wh[0]), int(wh[1])}), fmt::format("{}x{}", wh[0], wh[1]),
          e.view.pathOf(e.key), ""};
}

AxisValue parseNumberAxis(Element& e, Range range) {
  const double v = e.view.number(e.key, range);
  return {v, numberText(v), e.view.pathOf(e.key), ""};
}

AxisValue parseScene(Element& e, const SweepContext& ctx) {
  const std::string given = e.view.string(e.key);
  return {given, given, e.view.pathOf(e.key), resolveFile(e.view, e.key, given, ctx.baseDir)};
}

AxisValue parseSeed(Element& e) {
  const uint64_t seed = e.view.seed(e.key, 0);
  return {seed, std::to_string(seed), e.view.pathOf(e.key), ""};
}

AxisValue parseAxisValue(size_t axis, const json& v, const std::string& parent,
                         const std::string& key, const SweepContext& ctx) {
  Element e(v, ctx.file, parent, key);
  switch (axis) {
    case kDof: return parseDof(e, ctx);
    case kSpeed: return parseSpeed(e);
    case kRefresh: return parseRefreshValue(e);
    case kLinearization: return parseLinearization(e);
    case kResolution: return parseResolution(e);
    case kHfov: return parseNumberAxis(e, Range{0.0, kMaxHfovDeg, true, false});
    case kFps: return parseNumberAxis(e, Range{0.0, 1000.0, true, false});
    case kScene: return parseScene(e, ctx);
    case kSceneSeed: return parseSeed(e);
    default: return parseNumberAxis(e, Range::closed(0, 100000));
  }
}

// ---- applying a combination to the files ---------------------------------------------------

[[noreturn]] void failAt(const SweepContext& ctx, const AxisValue& v, const std::string& what) {
  throw InputError(ctx.file, v.where, what);
}

void applySpeed(json& path, const std::string& dof, const AxisValue& v, const SweepContext& ctx) {
  if (!path.contains("ego_velocity")) {
    failAt(ctx, v, "speed applies to ego-motion camera paths; this job's path lists poses");
  }
  json& ego = path["ego_velocity"];
  if (v.value.contains("multiplier")) {
    const double m = v.value["multiplier"].get<double>();
    for (auto& [key, value] : ego.items()) {
      if (value.is_number()) value = value.get<double>() * m;
      if (value.is_array())
        for (json& x : value)
          if (x.is_number()) x = x.get<double>() * m;
    }
    return;
  }
  const bool kmh = v.value.contains("kmh");
  const char* key = singleDofKey(dof);
  const bool translation = key && key[0] == 't';
  if (!key || translation != kmh) {
    failAt(ctx, v,
           fmt::format("{} applies to {} only; this job's dof is {} (use a multiplier)",
                       kmh ? "km/h" : "deg/s", kmh ? "Tx, Ty, Tz" : "Rx, Ry, Rz", dof));
  }
  // Keep the direction the path flies in (e.g. Ty climbs with a negative velocity).
  const std::string unitA = std::string(key) + (kmh ? "_kmh" : "_deg_s");
  const std::string unitB = std::string(key) + (kmh ? "_m_s" : "_rad_s");
  double sign = 1;
  for (const std::string& k : {unitA, unitB}) {
    if (ego.contains(k) && ego[k].is_number() && ego[k].get<double>() < 0) sign = -1;
    ego.erase(k);
  }
  ego[unitA] = sign * v.value[kmh ? "kmh" : "deg_s"].get<double>();
}

void applyCamera(json& path, const AxisValue& resolution, const AxisValue& hfov,
                 const SweepContext& ctx) {
  if (resolution.value.is_null() && hfov.value.is_null()) return;
  if (!path.contains("camera") || !path["camera"].is_object()) {
    failAt(ctx, resolution.value.is_null() ? hfov : resolution,
           "this job's camera path has no \"camera\" object to change");
  }
  json& cam = path["camera"];
  if (!resolution.value.is_null()) {
    const int w = resolution.value[0].get<int>(), h = resolution.value[1].get<int>();
    // A new size keeps the horizontal field of view and centres the principal point, like
    // the experiment's "resolution" (validate/experiment/experiment_runner.cpp).
    if (cam.contains("focal_px") && cam["focal_px"].is_number() && cam.contains("width") &&
        cam["width"].is_number() && cam["width"].get<double>() > 0) {
      cam["focal_px"] = cam["focal_px"].get<double>() * w / cam["width"].get<double>();
    }
    cam["width"] = w;
    cam["height"] = h;
    cam.erase("principal_point_px");
  }
  if (!hfov.value.is_null()) {
    cam.erase("focal_px");
    cam["hfov_deg"] = hfov.value;
  }
}

void applyAltitude(json& path, const AxisValue& v, const SweepContext& ctx) {
  if (v.value.is_null()) return;
  if (!path.contains("start") || !path["start"].is_object() ||
      !path["start"].contains("position_m") || path["start"]["position_m"].size() != 2) {
    failAt(ctx, v, "altitude_agl_m needs a camera path whose \"start\" gives a 2D position_m");
  }
  path["start"]["altitude_agl_m"] = v.value;
}

json resolvedScene(SweepContext& ctx, const std::string& sceneFile, const AxisValue& seed) {
  json scene = loadCached(ctx, sceneFile);
  scene.erase("name");
  scene.erase("description");
  if (scene.contains("terrain") && scene["terrain"].is_object()) {
    json& terrain = scene["terrain"];
    // The job's scene.json is written elsewhere: a heightmap path must not depend on where.
    if (terrain.contains("file") && terrain["file"].is_string()) {
      const fs::path f = terrain["file"].get<std::string>();
      if (!f.is_absolute()) {
        terrain["file"] = (fs::path(sceneFile).parent_path() / f).lexically_normal().string();
      }
    }
    if (!seed.value.is_null()) {
      if (terrain.value("type", "") != "procedural") {
        failAt(ctx, seed, "scene_seed applies to procedural terrain; this job's scene is not");
      }
      terrain["seed"] = seed.value;
    }
  } else if (!seed.value.is_null()) {
    failAt(ctx, seed, "scene_seed applies to procedural terrain; this job's scene has none");
  }
  // Objects' mesh files likewise (they resolve against the scene file's directory).
  if (scene.contains("objects") && scene["objects"].is_array()) {
    for (json& object : scene["objects"]) {
      if (!object.is_object() || !object.contains("file") || !object["file"].is_string()) continue;
      const fs::path f = object["file"].get<std::string>();
      if (!f.is_absolute())
        object["file"] = (fs::path(sceneFile).parent_path() / f).lexically_normal().string();
    }
  }
  return scene;
}

/// Fills the sweep.csv text of the axes the sweep does not list from the resolved files.
void fillDefaultText(std::vector<std::string>& text, const json& scene, const json& path,
                     const SweepContext& ctx) {
  const auto number = [](const json& o, const char* key) {
    return o.is_object() && o.contains(key) && o[key].is_number() ? o[key].dump() : std::string();
  };
  const json cam = path.value("camera", json::object());
  if (text[kSpeed].empty()) text[kSpeed] = "1x";
  if (text[kLinearization].empty()) text[kLinearization] = "half";
  if (text[kResolution].empty()) text[kResolution] = number(cam, "width") + "x" + number(cam, "height");
  if (text[kHfov].empty()) text[kHfov] = number(cam, "hfov_deg");
  if (text[kFps].empty()) text[kFps] = number(path, "fps");
  if (text[kScene].empty()) text[kScene] = ctx.defaultSceneText;
  if (text[kSceneSeed].empty()) text[kSceneSeed] = number(scene.value("terrain", json()), "seed");
  if (text[kAltitude].empty()) text[kAltitude] = number(path.value("start", json()), "altitude_agl_m");
}

json refreshConfig(const AxisValue& v, double thresholdPx) {
  RefreshPolicy r;
  const bool closed = v.value["policy"] == "closed";
  if (closed) {
    r.kind = RefreshPolicy::Kind::Closed;
    r.thresholdPx = v.value["threshold_px"].get<double>();
  } else {
    r.interval = v.value["interval"].get<int>();
    // Open loop ignores the threshold when refreshing; the engine's longest-interval search
    // reads it, and for a sweep that is the sweep's budget.
    r.thresholdPx = thresholdPx;
  }
  return {{"policy", closed ? "closed" : "open"},  {"interval", r.interval},
          {"threshold_px", r.thresholdPx},         {"predictor", "sample"},
          {"sample_stride_px", r.sampleStridePx},  {"initial_interval", r.initialInterval},
          {"max_interval", r.maxInterval}};
}

/// Resolves one combination into a job and parses its scene and path (validation before work).
SweepJob resolveJob(const std::array<const AxisValue*, kSweepAxisCount>& combo, std::string where,
                    SweepContext& ctx) {
  SweepJob job;
  job.where = std::move(where);
  for (size_t a = 0; a < kSweepAxisCount; ++a) job.axisText.push_back(combo[a]->text);
  const std::string dof = combo[kDof]->value.get<std::string>();
  const std::string sceneFile =
      combo[kScene]->value.is_null() ? ctx.defaultScene : combo[kScene]->resolved;

  json scene = resolvedScene(ctx, sceneFile, *combo[kSceneSeed]);
  json path = loadCached(ctx, combo[kDof]->resolved);
  path.erase("description");
  path["name"] = dof;
  if (!combo[kSpeed]->value.is_null()) applySpeed(path, dof, *combo[kSpeed], ctx);
  applyCamera(path, *combo[kResolution], *combo[kHfov], ctx);
  if (!combo[kFps]->value.is_null()) path["fps"] = combo[kFps]->value;
  applyAltitude(path, *combo[kAltitude], ctx);
  fillDefaultText(job.axisText, scene, path, ctx);

  // Parse what the job will load, now: a bad combination fails the sweep before any job runs.
  // The terrain height is not known without building the scene; 0 checks every key and range.
  try {
    parseSceneDesc(scene, sceneFile);
    parseCameraPath(path, combo[kDof]->resolved, [](double, double) { return 0.0; });
  } catch (const InputError& e) {
    throw InputError(ctx.file, job.where,
                     fmt::format("the combination ({}) gives a file that does not load: {}",
                                 fmt::join(job.axisText, ", "), e.what()));
  }
  job.config = {{"format", "warpcheck-sweep-job/1"},
                {"scene", scene},
                {"path", path},
                {"refresh", refreshConfig(*combo[kRefresh], ctx.thresholdPx)},
                {"linearization", combo[kLinearization]->value.is_null()
                                      ? json("half")
                                      : combo[kLinearization]->value},
                {"threshold_px", ctx.thresholdPx},
                {"run", ctx.runOptions}};
  job.id = jobId(job.config, WARPCHECK_VERSION);
  return job;
}

// ---- the file ----------------------------------------------------------------------------

std::map<std::string, std::string> dofPathFiles(JsonObject& o, const fs::path& baseDir) {
  std::map<std::string, std::string> paths;
  const std::string dir = scenesDirectory() + "/paths/";
  for (const auto& [name, key] : kSingleDofs) paths[name] = dir + key + ".json";
  paths["full"] = dir + "full.json";
  if (!o.has("paths")) return paths;
  JsonObject extra = o.object("paths");
  for (const auto& [name, value] : o.raw("paths").items()) {
    if (const auto problem = outputNameProblem(name)) extra.fail(name, "the name " + *problem);
    paths[name] = resolveFile(extra, name, extra.string(name), baseDir);
  }
  extra.finish();
  return paths;
}

std::vector<std::vector<AxisValue>> parseAxes(JsonObject& o, const SweepContext& ctx) {
  JsonObject axes = o.object("axes");
  std::vector<std::vector<AxisValue>> values(kSweepAxisCount);
  for (size_t a = 0; a < kSweepAxisCount; ++a) {
    const char* name = kSweepAxes[a];
    if (!axes.has(name)) {
      if (a == kDof || a == kRefresh) axes.fail(name, "required (a non-empty list)");
      values[a].push_back(AxisValue{});
      continue;
    }
    const json& list = axes.raw(name);
    if (!list.is_array() || list.empty() || list.size() > kMaxAxisValues) {
      axes.fail(name, fmt::format("expected a list of 1 to {} values, got {}", kMaxAxisValues,
                                  shortDump(list)));
    }
    for (size_t i = 0; i < list.size(); ++i) {
      values[a].push_back(parseAxisValue(a, list[i], axes.pathOf(name), std::to_string(i), ctx));
    }
  }
  axes.finish();
  return values;
}

long long gridSize(const std::vector<std::vector<AxisValue>>& values, const JsonObject& o) {
  long long n = 1;
  for (const auto& v : values) {
    n *= (long long)v.size();  // each factor <= kMaxAxisValues: no overflow before the check
    if (n > kMaxSweepJobs) {
      o.fail("axes", fmt::format("the grid has more than {} jobs (kMaxSweepJobs)", kMaxSweepJobs));
    }
  }
  return n;
}

/// Extra combinations: objects with one value per axis; an axis not given takes the grid's
/// first value.
std::vector<std::array<AxisValue, kSweepAxisCount>> parseExtras(
    JsonObject& o, const std::vector<std::vector<AxisValue>>& grid, const SweepContext& ctx) {
  std::vector<std::array<AxisValue, kSweepAxisCount>> extras;
  if (!o.has("extra")) return extras;
  const json& list = o.raw("extra");
  if (!list.is_array() || list.size() > size_t(kMaxSweepJobs)) {
    o.fail("extra", fmt::format("expected a list of at most {} combination objects", kMaxSweepJobs));
  }
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = fmt::format("/extra/{}", i);
    JsonObject e(list[i], ctx.file, where);
    std::array<AxisValue, kSweepAxisCount> combo;
    for (size_t a = 0; a < kSweepAxisCount; ++a) {
      combo[a] = e.has(kSweepAxes[a]) ? parseAxisValue(a, e.raw(kSweepAxes[a]), where,
                                                       kSweepAxes[a], ctx)
                                      : grid[a].front();
    }
    e.finish();
    extras.push_back(std::move(combo));
  }
  return extras;
}

/// Two combinations with one id would write one directory: the sweep lists a job twice.
void rejectDuplicates(const std::vector<SweepJob>& jobs, const std::string& file) {
  std::map<std::string, size_t> seen;
  for (const SweepJob& job : jobs) {
    const auto [it, inserted] = seen.emplace(job.id, job.index);
    if (!inserted) {
      const SweepJob& first = jobs[it->second];
      throw InputError(file, job.where,
                       fmt::format("job {} ({}) is the same job as job {} ({}) of {}: id {}; "
                                   "list each combination once",
                                   job.index, fmt::join(job.axisText, ", "), first.index,
                                   fmt::join(first.axisText, ", "), first.where, job.id));
    }
  }
}

}  // namespace

uint64_t fnv1a64(std::string_view bytes) {
  uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string jobId(const json& config, std::string_view version) {
  return fmt::format("{:016x}", fnv1a64(config.dump() + "\nwarpcheck " + std::string(version)));
}

SweepSpec loadSweep(const std::string& path) { return parseSweep(loadJsonFile(path), path); }

SweepSpec parseSweep(const json& value, const std::string& path) {
  JsonObject o(value, path);
  SweepContext ctx;
  ctx.file = path;
  ctx.baseDir = fs::path(path).parent_path();
  SweepSpec spec;
  spec.file = path;
  spec.name = o.string("name", fs::path(path).stem().string());
  spec.description = o.string("description", "");
  spec.thresholdPx = o.number("threshold_px", 0.5, Range{0.0, kMaxThresholdPx, true, false});
  ctx.thresholdPx = spec.thresholdPx;
  ctx.defaultSceneText = o.string("scene", "");
  ctx.defaultScene = ctx.defaultSceneText.empty()
                         ? scenesDirectory() + "/hills.json"
                         : resolveFile(o, "scene", ctx.defaultSceneText, ctx.baseDir);
  if (ctx.defaultSceneText.empty()) ctx.defaultSceneText = "hills.json";
  ctx.runOptions = {
      {"frame_limit", o.integer("frames", 0, 0, 1000000)},
      {"occlusion", o.boolean("occlusion", true)},
      {"image_metrics", o.boolean("image_metrics", false)},
      {"timing_repeats", o.integer("timing_repeats", 1, 1, 1000)},
      {"search_longest_interval", o.boolean("search_longest_interval", true)}};
  ctx.dofPaths = dofPathFiles(o, ctx.baseDir);

  const auto grid = parseAxes(o, ctx);
  const long long total = gridSize(grid, o);
  const auto extras = parseExtras(o, grid, ctx);
  o.finish();

  // Grid order: the last axis varies fastest (an odometer over kSweepAxes).
  std::array<size_t, kSweepAxisCount> digit{};
  for (long long n = 0; n < total; ++n) {
    std::array<const AxisValue*, kSweepAxisCount> combo;
    for (size_t a = 0; a < kSweepAxisCount; ++a) combo[a] = &grid[a][digit[a]];
    spec.jobs.push_back(resolveJob(combo, "/axes", ctx));
    for (size_t a = kSweepAxisCount; a-- > 0;) {
      if (++digit[a] < grid[a].size()) break;
      digit[a] = 0;
    }
  }
  for (size_t i = 0; i < extras.size(); ++i) {
    std::array<const AxisValue*, kSweepAxisCount> combo;
    for (size_t a = 0; a < kSweepAxisCount; ++a) combo[a] = &extras[i][a];
    spec.jobs.push_back(resolveJob(combo, fmt::format("/extra/{}", i), ctx));
  }
  for (size_t i = 0; i < spec.jobs.size(); ++i) spec.jobs[i].index = i;
  rejectDuplicates(spec.jobs, path);
  return spec;
}

}  // namespace warpcheck
