#pragma once
/// How an object of the scene file moves (issue "Moving objects"; docs/design.md §5): its
/// `motion` key parsed, and its exact pose at any time. One clock for camera and objects:
/// frame k of a camera path is at t = k / fps.
#include <array>
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

class JsonObject;

/// A rigid pose with uniform scale: world point = translation + rotation · (scale · p).
struct ObjectPose {
  glm::dvec3 translation{0.0};
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};  ///< glm's (w, x, y, z) constructor order
  double scale = 1.0;
  /// The 4x4 world_from_object matrix.
  glm::dmat4 worldFromObject() const;
  /// Its exact inverse (object_from_world), built from the parts rather than by inversion.
  glm::dmat4 objectFromWorld() const;
};

/// The pose "transform" describes (unit quaternion as given; x, y, z, w order in the file).
ObjectPose poseOf(const ObjectTransform& transform);

/// The object's pose at time `timeS` (seconds on the camera path's clock).
ObjectPose objectPoseAt(const ObjectTransform& transform, const ObjectMotion& motion,
                        double timeS);

/// world_from_world of a point riding on the object from time tb to tk:
/// M(tk) · M(tb)⁻¹ (the identity, exactly, for a static object).
glm::dmat4 objectMotionBetween(const ObjectTransform& transform, const ObjectMotion& motion,
                               double tb, double tk);

/// The rotation exp([θ]×) of the rotation vector θ (radians), as a unit quaternion; exact at
/// θ = 0 (the identity).
glm::dquat rotationVectorToQuat(const glm::dvec3& theta);

/// Reads and checks an object's "motion" object: velocities finite; keyframes non-empty, in
/// strictly increasing time, each a valid transform. InputError naming the file, the JSON path
/// and the rule.
ObjectMotion parseObjectMotion(JsonObject& motion);


}  // namespace warpcheck
