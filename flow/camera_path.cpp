#include <warpcheck/flow/camera_path.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/raytrace/scene/scene.h>

namespace warpcheck {

namespace {

// Sanity caps on ego velocities (far beyond any helicopter; they catch unit mistakes and keep
// the integration finite): 1000 m/s = 3600 km/h, 4π rad/s = 720 °/s.
constexpr double kMaxSpeedMS = 1000.0;
constexpr double kMaxTurnRadS = 4.0 * std::numbers::pi;
constexpr double kMaxFps = 1000.0;

struct DofKeys {
  const char* base;        // "tx"
  const char* unitA;       // "_kmh" or "_deg_s"
  double toSiA;            // km/h → m/s or deg/s → rad/s
  const char* unitB;       // "_m_s" or "_rad_s"
  double capSi;
};

constexpr double kKmh = 1.0 / 3.6, kDeg = std::numbers::pi / 180.0;
constexpr DofKeys kDofKeys[6] = {
    {"tx", "_kmh", kKmh, "_m_s", kMaxSpeedMS},      {"ty", "_kmh", kKmh, "_m_s", kMaxSpeedMS},
    {"tz", "_kmh", kKmh, "_m_s", kMaxSpeedMS},      {"rx", "_deg_s", kDeg, "_rad_s", kMaxTurnRadS},
    {"ry", "_deg_s", kDeg, "_rad_s", kMaxTurnRadS}, {"rz", "_deg_s", kDeg, "_rad_s", kMaxTurnRadS}};

/// A number (constant) or a two-element array [first frame, last frame] (linear ramp).
VelocityRamp parseRamp(JsonObject& o, const std::string& key, double toSi, double capSi) {
  const nlohmann::json& v = o.raw(key);
  const std::string path = o.pathOf(key);
  const Range cap = Range::closed(-capSi / toSi, capSi / toSi);
  if (v.is_number()) {
    const double value = checkedNumber(v, o.file(), path, cap) * toSi;
    return {value, value};
  }
  if (!v.is_array() || v.size() != 2) {
    o.fail(key, fmt::format("expected a number (constant) or an array [first, last] of two "
                            "numbers (linear ramp), got {}",
                            shortDump(v)));
  }
  return {checkedNumber(v[0], o.file(), path + "/0", cap) * toSi,
          checkedNumber(v[1], o.file(), path + "/1", cap) * toSi};
}

EgoVelocity parseEgoVelocity(JsonObject& e) {
  EgoVelocity ego;
  for (size_t d = 0; d < 6; ++d) {
    const DofKeys& k = kDofKeys[d];
    const std::string a = std::string(k.base) + k.unitA, b = std::string(k.base) + k.unitB;
    if (e.has(a) && e.has(b)) {
      e.fail(b, fmt::format("give one of \"{}\" or \"{}\", not both", a, b));
    }
    if (e.has(a)) ego.dof[d] = parseRamp(e, a, k.toSiA, k.capSi);
    if (e.has(b)) ego.dof[d] = parseRamp(e, b, 1.0, k.capSi);
  }
  e.finish();
  return ego;
}

glm::dmat4 parseStart(JsonObject& s, const TerrainHeightFn& terrainHeight) {
  const nlohmann::json& pos = s.raw("position_m");
  if (!pos.is_array() || (pos.size() != 2 && pos.size() != 3)) {
    s.fail("position_m", fmt::format("expected [x, y] (with \"altitude_agl_m\") or [x, y, z], "
                                     "got {}",
                                     shortDump(pos)));
  }
  glm::dvec3 p(0.0);
  for (size_t i = 0; i < pos.size(); ++i) {
    p[int(i)] = checkedNumber(pos[i], s.file(), fmt::format("{}/{}", s.pathOf("position_m"), i),
                              Range::any());
  }
  if (pos.size() == 3) {
    if (s.has("altitude_agl_m")) {
      s.fail("altitude_agl_m", "not allowed with a 3D \"position_m\" (give [x, y] instead)");
    }
  } else {
    if (!s.has("altitude_agl_m")) {
      s.fail("altitude_agl_m", "required with a 2D \"position_m\" [x, y]");
    }
    const double agl = s.number("altitude_agl_m", Range::nonNegative());
    if (!terrainHeight) {
      s.fail("altitude_agl_m",
             "needs a scene with a terrain to resolve the height above ground (none was given, "
             "or the scene has no terrain: give a 3D \"position_m\" [x, y, z] instead)");
    }
    const double ground = terrainHeight(p.x, p.y);
    if (!std::isfinite(ground)) {
      s.fail("position_m", fmt::format("terrain height at [{}, {}] is not finite", p.x, p.y));
    }
    p.z = ground + agl;
  }
  if (const auto problem = positionProblem(p)) {
    s.fail(pos.size() == 3 ? "position_m" : "altitude_agl_m", *problem);
  }
  const glm::dmat4 pose =
      poseFromHeadingPitchRoll(p, s.number("heading_deg", 0.0, Range::closed(-360, 360)),
                               s.number("pitch_deg", 0.0, Range::closed(-90, 90)),
                               s.number("roll_deg", 0.0, Range::closed(-180, 180)));
  s.finish();
  return pose;
}

std::vector<glm::dmat4> parsePoses(JsonObject& root, int frames) {
  const nlohmann::json& poses = root.raw("poses");
  if (!poses.is_array()) root.fail("poses", "expected an array of 4x4 row matrices");
  if (poses.size() != size_t(frames)) {
    root.fail("poses", fmt::format("{} poses for \"frames\": {} (counts must be equal)",
                                   poses.size(), frames));
  }
  std::vector<glm::dmat4> out;
  out.reserve(poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    // parseRigidRows reads a key of an object; a one-key object at path "/poses" with key
    // "<k>" makes its messages name "/poses/<k>/<row>/<col>".
    const std::string key = std::to_string(k);
    const nlohmann::json holder = {{key, poses[k]}};
    JsonObject element(holder, root.file(), root.pathOf("poses"));
    out.push_back(parseRigidRows(element, key.c_str()));
    if (const auto problem = positionProblem(glm::dvec3(out.back()[3]))) {
      element.fail(key, *problem);
    }
  }
  return out;
}

bool finitePose(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

std::string defaultName(const std::string& file) {
  const std::string stem = std::filesystem::path(file).stem().string();
  return stem.empty() ? "path" : stem;
}

}  // namespace

Twist EgoVelocity::at(double fraction) const {
  return Twist{{dof[0].at(fraction), dof[1].at(fraction), dof[2].at(fraction)},
               {dof[3].at(fraction), dof[4].at(fraction), dof[5].at(fraction)}};
}

std::vector<glm::dmat4> integrateEgoMotion(const glm::dmat4& start, const EgoVelocity& ego,
                                           double fps, int frames, int substeps) {
  std::vector<glm::dmat4> poses;
  poses.reserve(size_t(frames));
  poses.push_back(start);
  glm::dmat4 pose = start;
  const double h = 1.0 / (fps * substeps);
  // Ramps run from the first frame (fraction 0) to the last (fraction 1).
  const double fractionPerFrame = frames > 1 ? 1.0 / double(frames - 1) : 0.0;
  for (int k = 0; k + 1 < frames; ++k) {
    for (int s = 0; s < substeps; ++s) {
      const double frameTime = k + (s + 0.5) / substeps;  // substep midpoint, in frames
      const Twist t = ego.at(frameTime * fractionPerFrame);
      // Body-frame velocity: the exponential multiplies on the right (pose_{k+1} = pose_k ·
      // exp(h ξ)), exact for a twist that is constant over the substep.
      pose = pose * expSE3(h * t.v, h * t.w);
    }
    poses.push_back(pose);
  }
  return poses;
}

CameraPath parseCameraPath(const nlohmann::json& value, const std::string& file,
                           const TerrainHeightFn& terrainHeight) {
  JsonObject root(value, file);
  CameraPath path;
  path.file = file;
  path.name = root.string("name", defaultName(file));
  path.description = root.string("description", "");
  path.fps = root.number("fps", Range{0.0, kMaxFps, true, false});
  path.frames = int(root.integer("frames", 1, kMaxPathFrames));
  {
    JsonObject camera = root.object("camera");
    path.intrinsics = parseIntrinsics(camera);
    camera.finish();
  }
  const bool hasPoses = root.has("poses");
  if (hasPoses) {
    for (const char* key : {"start", "ego_velocity", "substeps"}) {
      if (root.has(key)) root.fail(key, "not allowed with \"poses\" (poses are explicit)");
    }
    path.worldFromCamera = parsePoses(root, path.frames);
  } else {
    if (!root.has("start") || !root.has("ego_velocity")) {
      root.fail(root.has("start") ? "ego_velocity" : "start",
                "missing: give \"start\" and \"ego_velocity\", or \"poses\"");
    }
    path.substeps = int(root.integer("substeps", 1, 1, kMaxPathSubsteps));
    if ((long long)path.frames * path.substeps > kMaxPathSteps) {
      root.fail("substeps", fmt::format("frames x substeps = {} is above the cap of {}",
                                        (long long)path.frames * path.substeps, kMaxPathSteps));
    }
    JsonObject start = root.object("start");
    const glm::dmat4 startPose = parseStart(start, terrainHeight);
    JsonObject egoObject = root.object("ego_velocity");
    path.ego = parseEgoVelocity(egoObject);
    root.finish();  // reject unknown keys before the (possibly long) integration
    path.worldFromCamera =
        integrateEgoMotion(startPose, *path.ego, path.fps, path.frames, path.substeps);
    // A tiny fps (e.g. 1e-200) makes the substep h = 1/(fps · substeps) so long that h · twist
    // overflows (NaN rotation, infinite translation) although every value is within its range.
    for (size_t k = 0; k < path.worldFromCamera.size(); ++k) {
      if (!finitePose(path.worldFromCamera[k])) {
        root.fail("fps", fmt::format("the integrated pose of frame {} is not finite: 1/(fps x "
                                     "substeps) = {} s per substep is too long for the ego "
                                     "velocity",
                                     k, 1.0 / (path.fps * path.substeps)));
      }
      // The velocity caps bound each step, not the whole flight: a long path can still leave
      // the coordinates float ray tracing resolves (camera.h).
      if (const auto problem = positionProblem(glm::dvec3(path.worldFromCamera[k][3]))) {
        root.fail("ego_velocity",
                  fmt::format("the camera leaves the bounds at frame {} (t = {:g} s): {}", k,
                              path.timeOf(int(k)), *problem));
      }
    }
  }
  root.finish();
  return path;
}

CameraPath loadCameraPath(const std::string& path, const TerrainHeightFn& terrainHeight) {
  return parseCameraPath(loadJsonFile(path), path, terrainHeight);
}

Motion relativeMotion(const CameraPath& path, int base, int target) {
  return motionFromTransform(
      targetFromBase(path.worldFromCamera.at(size_t(base)), path.worldFromCamera.at(size_t(target))));
}

TerrainHeightFn terrainHeightOf(const Scene& scene) {
  if (!scene.hasTerrain()) return {};
  return [&scene](double x, double y) { return scene.terrainHeight(x, y); };
}

}  // namespace warpcheck
