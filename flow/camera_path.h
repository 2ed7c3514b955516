#pragma once
/// Camera paths: a strictly validated JSON file that gives the intrinsics and one
/// world_from_camera pose per frame, either integrated from the camera's ego-motion or listed
/// explicitly (docs/design.md §2, §3, §8; format in docs/flow-notes.md).
///
/// Ego-motion is given in the body frame = camera axes (x right, y down, z forward):
/// tz > 0 flies forward, ty > 0 moves down, rx > 0 pitches the nose up, ry > 0 yaws right,
/// rz > 0 rolls the right side down. The point motion p of the flow models (motion.h) is the
/// inverse of the ego-motion: to first order each DOF maps to the same axis with the opposite
/// sign (forward flight gives Tz < 0).
#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {

/// Largest accepted "frames", "substeps" and frames × substeps (bounds memory and time
/// before any allocation).
inline constexpr int kMaxPathFrames = 100000;
inline constexpr int kMaxPathSubsteps = 1000;
inline constexpr long long kMaxPathSteps = 10000000;

/// One body-frame velocity DOF: constant (start == end) or a linear ramp from `start` at the
/// first frame to `end` at the last frame. SI units (m/s, rad/s).
struct VelocityRamp {
  double start = 0, end = 0;
  double at(double fraction) const { return start + (end - start) * fraction; }
};

/// The ego-motion section of a path, converted to SI, in docs/design.md §3 order
/// (tx, ty, tz, rx, ry, rz).
struct EgoVelocity {
  std::array<VelocityRamp, 6> dof;
  /// The body twist (v in m/s, w in rad/s) at a fraction in [0, 1] of the path's duration.
  Twist at(double fraction) const;
};

struct CameraPath {
  double fps = 0;
  int frames = 0;
  Intrinsics intrinsics;
  std::vector<glm::dmat4> worldFromCamera;  ///< one pose per frame, frames entries
  std::string name;         ///< "name", default: the file's stem
  std::string file;         ///< the file it was loaded from (empty for in-memory JSON)
  std::string description;  ///< free text ("description"), e.g. the assumed fps and FOV
  int substeps = 1;         ///< integration substeps per frame ("substeps")
  std::optional<EgoVelocity> ego;  ///< set for ego-motion paths, empty for "poses" paths

  /// Time of frame k in seconds (k / fps).
  double timeOf(int k) const { return double(k) / fps; }
  Camera cameraAt(int k) const { return Camera{intrinsics, worldFromCamera.at(size_t(k))}; }
};

/// Signature of the terrain height used for "altitude_agl_m" (pass Scene::terrainHeight).
using TerrainHeightFn = std::function<double(double x, double y)>;

class Scene;
/// The scene's terrain height for loadCameraPath, or an empty function when the scene has no
/// terrain (a path over such a scene must give 3D positions or poses; "altitude_agl_m" is
/// then an InputError saying so).
TerrainHeightFn terrainHeightOf(const Scene& scene);

/// Loads and strictly validates a camera path file. `terrainHeight` resolves
/// "altitude_agl_m"; it may be empty when the file gives 3D positions or poses. Unknown keys,
/// wrong types, non-finite or out-of-range values, both unit variants of one DOF, ramps that
/// are not two numbers and a pose count other than "frames" are InputErrors naming the file
/// and the JSON path.
CameraPath loadCameraPath(const std::string& path, const TerrainHeightFn& terrainHeight);

/// The same from an already parsed JSON value; `file` is used in messages and for the
/// default name.
CameraPath parseCameraPath(const nlohmann::json& value, const std::string& file,
                           const TerrainHeightFn& terrainHeight);

/// Integrates body-frame ego-motion exactly per substep: pose ← pose · exp(h · twist(t_mid))
/// (SE(3) exponential, h = 1/(fps · substeps), twist evaluated at the substep's midpoint time),
/// starting from `start`. Returns `frames` poses.
std::vector<glm::dmat4> integrateEgoMotion(const glm::dmat4& start, const EgoVelocity& ego,
                                           double fps, int frames, int substeps);

/// Point motion p from frame `base` to frame `target` of the path (motionFromTransform of
/// targetFromBase).
Motion relativeMotion(const CameraPath& path, int base, int target);

}  // namespace warpcheck
