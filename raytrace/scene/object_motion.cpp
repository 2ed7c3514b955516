#include <warpcheck/raytrace/scene/object_motion.h>

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace warpcheck {

namespace {

glm::dvec3 vec3Of(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

/// Linear interpolation of a and b at s in [0, 1], exact at both ends.
double lerp(double a, double b, double s) { return s == 1.0 ? b : a + (b - a) * s; }

glm::dvec3 lerp(const glm::dvec3& a, const glm::dvec3& b, double s) {
  return {lerp(a.x, b.x, s), lerp(a.y, b.y, s), lerp(a.z, b.z, s)};
}

/// Spherical linear interpolation along the shorter arc (Shoemake, "Animating rotation with
/// quaternion curves", SIGGRAPH 1985), exact at both ends; near-parallel keys interpolate
/// linearly and renormalise (the arc is then shorter than the rounding of sin).
glm::dquat slerpShortest(const glm::dquat& a, glm::dquat b, double s) {
  if (s == 0.0) return a;
  if (s == 1.0) return b;
  double cosHalf = glm::dot(a, b);
  if (cosHalf < 0) {
    b = -b;
    cosHalf = -cosHalf;
  }
  if (cosHalf > 1.0 - 1e-12) return glm::normalize(a * (1.0 - s) + b * s);
  const double half = std::acos(std::min(cosHalf, 1.0));
  const double wa = std::sin((1.0 - s) * half) / std::sin(half);
  const double wb = std::sin(s * half) / std::sin(half);
  return a * wa + b * wb;
}

ObjectPose keyframePoseAt(const std::vector<ObjectKeyframe>& keys, double t) {
  if (t <= keys.front().timeS) return poseOf(keys.front().pose);
  if (t >= keys.back().timeS) return poseOf(keys.back().pose);
  size_t k = 1;
  while (keys[k].timeS < t) ++k;  // keys[k-1].timeS < t <= keys[k].timeS
  const ObjectPose a = poseOf(keys[k - 1].pose), b = poseOf(keys[k].pose);
  const double s = (t - keys[k - 1].timeS) / (keys[k].timeS - keys[k - 1].timeS);
  return {lerp(a.translation, b.translation, s), slerpShortest(a.rotation, b.rotation, s),
          lerp(a.scale, b.scale, s)};
}

std::array<double, 3> vector3(JsonObject& o, std::string_view key) {
  const std::vector<double> v = o.numbers(key, 3);
  return {v[0], v[1], v[2]};
}

}  // namespace

glm::dmat4 ObjectPose::worldFromObject() const {
  const glm::dmat3 r = glm::mat3_cast(rotation);
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(r[c] * scale, 0.0);
  m[3] = glm::dvec4(translation, 1.0);
  return m;
}

glm::dmat4 ObjectPose::objectFromWorld() const {
  // (T R S)⁻¹ = S⁻¹ Rᵀ T⁻¹: p = Rᵀ (x − t) / s.
  const glm::dmat3 rt = glm::transpose(glm::mat3_cast(rotation));
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(rt[c] / scale, 0.0);
  m[3] = glm::dvec4(-(rt * translation) / scale, 1.0);
  return m;
}

ObjectPose poseOf(const ObjectTransform& t) {
  const auto& q = t.rotationXyzw;
  return {vec3Of(t.translationM), glm::dquat(q[3], q[0], q[1], q[2]), t.scale};
}

glm::dquat rotationVectorToQuat(const glm::dvec3& theta) {
  const double angle = glm::length(theta);
  if (angle == 0.0) return {1.0, 0.0, 0.0, 0.0};
  const glm::dvec3 axis = theta / angle;
  const double s = std::sin(0.5 * angle);
  return {std::cos(0.5 * angle), axis.x * s, axis.y * s, axis.z * s};
}

ObjectPose objectPoseAt(const ObjectTransform& transform, const ObjectMotion& motion,
                        double timeS) {
  switch (motion.kind) {
    case ObjectMotion::Kind::Static:
      return poseOf(transform);
    case ObjectMotion::Kind::Velocity: {
      ObjectPose pose = poseOf(transform);
      if (timeS == 0.0) return pose;
      constexpr double kDegToRad = std::numbers::pi / 180.0;
      pose.translation += vec3Of(motion.linearMS) * timeS;
      // R(t) = exp(t·[ω]×) · R(q): the world-axes rotation applied after the initial one.
      pose.rotation = rotationVectorToQuat(vec3Of(motion.angularDegS) * (kDegToRad * timeS)) *
                      pose.rotation;
      return pose;
    }
    case ObjectMotion::Kind::Keyframes:
      return keyframePoseAt(motion.keyframes, timeS);
  }
  return poseOf(transform);
}

glm::dmat4 objectMotionBetween(const ObjectTransform& transform, const ObjectMotion& motion,
                               double tb, double tk) {
  if (!motion.moves() || tb == tk) return glm::dmat4(1.0);
  return objectPoseAt(transform, motion, tk).worldFromObject() *
         objectPoseAt(transform, motion, tb).objectFromWorld();
}

ObjectMotion parseObjectMotion(JsonObject& o) {
  ObjectMotion m;
  const bool velocity = o.has("linear_m_s") || o.has("angular_deg_s");
  if (velocity && o.has("keyframes"))
    o.fail("keyframes", "cannot be combined with linear_m_s/angular_deg_s: give one kind of motion");
  if (velocity) {
    m.kind = ObjectMotion::Kind::Velocity;
    if (o.has("linear_m_s")) m.linearMS = vector3(o, "linear_m_s");
    if (o.has("angular_deg_s")) m.angularDegS = vector3(o, "angular_deg_s");
  } else if (o.has("keyframes")) {
    m.kind = ObjectMotion::Kind::Keyframes;
    const nlohmann::json& keys = o.raw("keyframes");
    const std::string path = o.pathOf("keyframes");
    if (!keys.is_array() || keys.empty())
      throw InputError(o.file(), path, "must be a non-empty array of {time_s, translation_m, "
                                       "rotation_xyzw, scale}");
    for (size_t k = 0; k < keys.size(); ++k) {
      JsonObject key(keys[k], o.file(), path + "/" + std::to_string(k));
      ObjectKeyframe frame;
      frame.timeS = key.number("time_s");
      if (k > 0 && !(frame.timeS > m.keyframes.back().timeS))
        key.fail("time_s", fmt::format("value {} is not after the previous key's {}: keyframes "
                                       "must be in strictly increasing time",
                                       frame.timeS, m.keyframes.back().timeS));
      frame.pose = parseObjectTransform(key);  // scene_desc.h: the transform keys, then finish()
      m.keyframes.push_back(frame);
    }
  } else {
    throw InputError(o.file(), o.path(), "needs linear_m_s and/or angular_deg_s, or keyframes");
  }
  o.finish();
  return m;
}

}  // namespace warpcheck
