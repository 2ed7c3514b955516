// Object motion (issue "Moving objects"): poses in closed form, keyframe interpolation, and the
// parsing rules of the scene file's "motion" key.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/raytrace/scene/object_motion.h>

namespace warpcheck {
namespace {

constexpr double kPi = std::numbers::pi;
// Double rounding of a few products and sums of metre-scale values (a handful of ulps).
constexpr double kTol = 1e-12;

glm::dvec3 apply(const glm::dmat4& m, const glm::dvec3& p) { return glm::dvec3(m * glm::dvec4(p, 1.0)); }

ObjectMotion motionOf(const char* text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  JsonObject o(j, "scene.json", "/objects/0/motion");
  return parseObjectMotion(o);
}

std::string errorOf(const char* text) {
  try {
    motionOf(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ObjectMotion, StaticMotionBetweenAnyTimesIsTheIdentityExactly) {
  ObjectTransform t;
  t.translationM = {3000, 3040, 52.5};
  t.rotationXyzw = {0, 0, std::sin(0.3), std::cos(0.3)};
  EXPECT_EQ(objectMotionBetween(t, ObjectMotion{}, 0.0, 1.5), glm::dmat4(1.0));
  const ObjectMotion moving = motionOf(R"({"linear_m_s": [12, 0, 0]})");
  EXPECT_EQ(objectMotionBetween(t, moving, 0.7, 0.7), glm::dmat4(1.0));
}

TEST(ObjectMotion, ConstantVelocityTranslatesByVTimesDt) {
  ObjectTransform t;
  t.translationM = {10, 20, 3};
  const ObjectMotion m = motionOf(R"({"linear_m_s": [12, -2, 0.5]})");
  const ObjectPose at2 = objectPoseAt(t, m, 2.0);
  EXPECT_EQ(at2.translation, glm::dvec3(10 + 24, 20 - 4, 3 + 1));
  const glm::dvec3 x(11, 19, 4), moved = apply(objectMotionBetween(t, m, 0.5, 1.25), x);
  EXPECT_NEAR(moved.x, 11 + 12 * 0.75, kTol);
  EXPECT_NEAR(moved.y, 19 - 2 * 0.75, kTol);
  EXPECT_NEAR(moved.z, 4 + 0.5 * 0.75, kTol);
}

TEST(ObjectMotion, AngularVelocityRotatesAboutTheObjectOriginInWorldAxes) {
  ObjectTransform t;
  t.translationM = {100, 200, 0};
  t.rotationXyzw = {0, 0, std::sin(kPi / 8), std::cos(kPi / 8)};  // yaw 45° at t = 0
  const ObjectMotion m = motionOf(R"({"angular_deg_s": [0, 0, 30]})");
  // From tb = 1 to tk = 2.5 the object turns 45° about the vertical through its origin:
  // scene flow of a point at r from the origin is R(ωΔt)·r − r.
  const glm::dvec3 origin(100, 200, 0), r(3, -1, 2);
  const glm::dvec3 atTb = origin + r;
  const glm::dvec3 moved = apply(objectMotionBetween(t, m, 1.0, 2.5), atTb);
  const double a = 45.0 * kPi / 180.0;
  const glm::dvec3 rotated(std::cos(a) * r.x - std::sin(a) * r.y,
                           std::sin(a) * r.x + std::cos(a) * r.y, r.z);
  EXPECT_NEAR(moved.x - atTb.x, rotated.x - r.x, kTol * 100);
  EXPECT_NEAR(moved.y - atTb.y, rotated.y - r.y, kTol * 100);
  EXPECT_NEAR(moved.z - atTb.z, 0.0, kTol * 100);
  // R(t) = exp(t[ω]×)·R(q): at t = 1.5 the yaw is 45° + 45°.
  const glm::dmat4 w = objectPoseAt(t, m, 1.5).worldFromObject();
  EXPECT_NEAR(w[0][0], 0.0, kTol);  // object x axis points north (yaw 90°)
  EXPECT_NEAR(w[0][1], 1.0, kTol);
}

TEST(ObjectMotion, PoseMatrixAndItsInverseAreExactInverses) {
  ObjectTransform t;
  t.translationM = {-5, 7, 1.25};
  const double h = 0.5 * 0.7;
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  t.rotationXyzw = {axis.x * std::sin(h), axis.y * std::sin(h), axis.z * std::sin(h), std::cos(h)};
  t.scale = 2.5;
  const ObjectPose pose = poseOf(t);
  const glm::dvec3 p(0.3, -0.2, 0.9);
  const glm::dvec3 back = apply(pose.objectFromWorld(), apply(pose.worldFromObject(), p));
  EXPECT_NEAR(back.x, p.x, kTol);
  EXPECT_NEAR(back.y, p.y, kTol);
  EXPECT_NEAR(back.z, p.z, kTol);
  // world = translation + R(q) · (scale · p): the length from the origin scales by 2.5.
  const glm::dvec3 w = apply(pose.worldFromObject(), p);
  EXPECT_NEAR(glm::length(w - glm::dvec3(-5, 7, 1.25)), 2.5 * glm::length(p), kTol);
}

TEST(ObjectMotion, KeyframesHitTheirKeysInterpolateAndHoldOutside) {
  const ObjectMotion m = motionOf(R"({"keyframes": [
    {"time_s": 1, "translation_m": [0, 0, 0], "rotation_xyzw": [0, 0, 0, 1], "scale": 1},
    {"time_s": 3, "translation_m": [10, -4, 2], "rotation_xyzw": [0, 0, 0.7071067811865476, 0.7071067811865476], "scale": 3}]})");
  const ObjectTransform ignored;
  EXPECT_EQ(objectPoseAt(ignored, m, 0.0).translation, glm::dvec3(0));   // holds before
  EXPECT_EQ(objectPoseAt(ignored, m, 9.0).translation, glm::dvec3(10, -4, 2));  // and after
  EXPECT_EQ(objectPoseAt(ignored, m, 3.0).scale, 3.0);
  const ObjectPose mid = objectPoseAt(ignored, m, 2.0);
  EXPECT_NEAR(mid.translation.x, 5, kTol);
  EXPECT_NEAR(mid.translation.y, -2, kTol);
  EXPECT_NEAR(mid.scale, 2, kTol);
  // slerp halfway between yaw 0 and yaw 90° is yaw 45°.
  const glm::dmat3 r = glm::mat3_cast(mid.rotation);
  EXPECT_NEAR(std::atan2(r[0][1], r[0][0]), kPi / 4, 1e-12);
  EXPECT_NEAR(glm::length(mid.rotation), 1.0, 1e-15);
}

TEST(ObjectMotion, SlerpTakesTheShorterArcWhenKeysHaveOppositeSigns) {
  // q and −q are the same rotation: yaw 0 to yaw 90° written with a negated second key.
  const ObjectMotion m = motionOf(R"({"keyframes": [
    {"time_s": 0, "rotation_xyzw": [0, 0, 0, 1]},
    {"time_s": 1, "rotation_xyzw": [0, 0, -0.7071067811865476, -0.7071067811865476]}]})");
  const glm::dmat3 r = glm::mat3_cast(objectPoseAt(ObjectTransform{}, m, 0.5).rotation);
  EXPECT_NEAR(std::atan2(r[0][1], r[0][0]), kPi / 4, 1e-12);
}

TEST(ObjectMotion, RotationVectorOfZeroIsTheIdentity) {
  EXPECT_EQ(rotationVectorToQuat(glm::dvec3(0)), glm::dquat(1, 0, 0, 0));
  const glm::dquat q = rotationVectorToQuat(glm::dvec3(0, 0, kPi));
  EXPECT_NEAR(q.w, 0.0, 1e-16);
  EXPECT_NEAR(q.z, 1.0, 1e-16);
}

TEST(ObjectMotionParse, BadMotionIsAnInputErrorNamingThePathAndRule) {
  EXPECT_NE(errorOf(R"({"keyframes": [{"time_s": 2}, {"time_s": 1}]})")
                .find("/objects/0/motion/keyframes/1/time_s"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"keyframes": [{"time_s": 1}, {"time_s": 1}]})").find("strictly increasing"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"keyframes": [{"time_s": 0, "rotation_xyzw": [0, 0, 0, 2]}]})")
                .find("unit quaternion"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"keyframes": [{"time_s": 0, "scale": 0}]})").find("/keyframes/0/scale"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"keyframes": []})").find("non-empty"), std::string::npos);
  EXPECT_NE(errorOf(R"({"linear_m_s": [1, 2]})").find("/objects/0/motion/linear_m_s"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"linear_m_s": [1, "fast", 0]})").find("/objects/0/motion/linear_m_s"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"linear_m_s": [1, 0, 0], "keyframes": [{"time_s": 0}]})")
                .find("one kind of motion"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"speed": 3})").find("/objects/0/motion"), std::string::npos);
  EXPECT_NE(errorOf(R"({"linear_m_s": [1, 0, 0], "spin": 1})").find("spin"), std::string::npos);
}

}  // namespace
}  // namespace warpcheck
