// Ground truth with moving objects (flow/object_flow.h) in closed form: a fronto-parallel plane
// at known depth whose pixels belong to a moving object, the static world untouched.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/flow/object_flow.h>

namespace warpcheck {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr float kInf = std::numeric_limits<float>::infinity();
// The flow is stored in float: a flow of a few pixels carries ~1e-6 px of rounding.
constexpr double kFlowTol = 1e-5;

Intrinsics smallIntrinsics() {
  Intrinsics intr;
  intr.width = 33;  // odd sizes on purpose
  intr.height = 21;
  intr.fx = intr.fy = 40.0;
  intr.cx = 16.5;
  intr.cy = 10.5;
  return intr;
}

glm::dmat4 translation(double x, double y, double z) {
  glm::dmat4 m(1.0);
  m[3] = glm::dvec4(x, y, z, 1.0);
  return m;
}

/// Depth 10 everywhere but the last column (sky); object 1 on a block of pixels.
struct PlaneScene {
  Intrinsics intr = smallIntrinsics();
  std::vector<float> depth;
  std::vector<uint32_t> object;
  PlaneScene() {
    const size_t n = size_t(intr.pixelCount());
    depth.assign(n, 10.0f);
    object.assign(n, 0);
    for (int j = 0; j < intr.height; ++j) {
      depth[size_t(j) * intr.width + size_t(intr.width - 1)] = kInf;
      object[size_t(j) * intr.width + size_t(intr.width - 1)] = 0xFFFFFFFFu;
    }
    for (int j = 5; j < 12; ++j)
      for (int i = 4; i < 15; ++i) object[size_t(j) * intr.width + size_t(i)] = 1;
  }
};

TEST(ObjectFlow, TranslatingObjectUnderAStaticCameraMovesByFOverZTimesItsMotion) {
  PlaneScene s;
  PairObjectMotion motion;
  // World = camera axes (identity pose): the object moves 0.5 m right and 0.25 m down.
  motion.worldMotion = {glm::dmat4(1.0), translation(0.5, 0.25, 0.0)};
  FlowField flow;
  groundTruthFlowWithObjects(s.intr, s.depth, s.object, glm::dmat4(1.0), glm::dmat4(1.0), motion,
                             flow);
  for (size_t k = 0; k < s.object.size(); ++k) {
    if (s.object[k] == 1) {
      EXPECT_NEAR(flow.u[k], 40.0 * 0.5 / 10.0, kFlowTol) << k;
      EXPECT_NEAR(flow.v[k], 40.0 * 0.25 / 10.0, kFlowTol) << k;
    } else {
      // The static world does not move under a static camera (but for the kernel's rounding of
      // u = fx·(x/fx) + cx, ~1e-15 px).
      EXPECT_NEAR(flow.u[k], 0.0, 1e-12) << k;
      EXPECT_NEAR(flow.v[k], 0.0, 1e-12) << k;
    }
  }
}

TEST(ObjectFlow, ObjectMovingTowardsTheCameraScalesAboutThePrincipalPoint) {
  PlaneScene s;
  PairObjectMotion motion;
  motion.worldMotion = {glm::dmat4(1.0), translation(0.0, 0.0, -2.0)};  // depth 10 -> 8
  FlowField flow;
  groundTruthFlowWithObjects(s.intr, s.depth, s.object, glm::dmat4(1.0), glm::dmat4(1.0), motion,
                             flow);
  for (size_t k = 0; k < s.object.size(); ++k) {
    if (s.object[k] != 1) continue;
    const double x = double(k % 33) + 0.5 - 16.5, y = double(k / 33) + 0.5 - 10.5;
    EXPECT_NEAR(flow.u[k], x * (10.0 / 8.0 - 1.0), kFlowTol);
    EXPECT_NEAR(flow.v[k], y * (10.0 / 8.0 - 1.0), kFlowTol);
  }
}

TEST(ObjectFlow, FrozenObjectsAndCameraMotionGiveTheStaticTruthBitForBit) {
  PlaneScene s;
  const glm::dmat4 worldFromBase = translation(1, 2, 3);
  glm::dmat4 worldFromTarget = glm::rotate(glm::dmat4(1.0), 0.02, glm::dvec3(0, 1, 0));
  worldFromTarget[3] = glm::dvec4(1.3, 2.1, 2.5, 1.0);
  FlowField expected, got;
  groundTruthFlow(s.intr, s.depth, targetFromBase(worldFromBase, worldFromTarget), expected);
  PairObjectMotion frozen;
  frozen.worldMotion = {glm::dmat4(1.0), glm::dmat4(1.0)};
  groundTruthFlowWithObjects(s.intr, s.depth, s.object, worldFromBase, worldFromTarget, frozen,
                             got);
  EXPECT_FALSE(frozen.anyMoves());
  EXPECT_EQ(std::memcmp(got.u.data(), expected.u.data(), got.u.size() * 4), 0);
  EXPECT_EQ(std::memcmp(got.v.data(), expected.v.data(), got.v.size() * 4), 0);
  EXPECT_EQ(got.mask, expected.mask);
}

TEST(ObjectFlow, MovingCameraAndObjectMatchAnIndependentProjection) {
  PlaneScene s;
  const glm::dmat4 worldFromBase = translation(0.0, 0.0, 0.0);
  const glm::dmat4 worldFromTarget = translation(0.3, 0.0, 0.5);
  PairObjectMotion motion;
  motion.worldMotion = {glm::dmat4(1.0), translation(-0.2, 0.1, 0.4)};
  FlowField flow;
  groundTruthFlowWithObjects(s.intr, s.depth, s.object, worldFromBase, worldFromTarget, motion,
                             flow);
  FlowField staticFlow;
  groundTruthFlow(s.intr, s.depth, targetFromBase(worldFromBase, worldFromTarget), staticFlow);
  for (size_t k = 0; k < s.object.size(); ++k) {
    const double u = double(k % 33) + 0.5, v = double(k / 33) + 0.5;
    if (s.object[k] == 1) {
      // X = (x Z/f, y Z/f, Z); X' = X + m; camera k at c: P_k = X' − c.
      const double X = (u - 16.5) / 40.0 * 10.0 - 0.2 - 0.3, Y = (v - 10.5) / 40.0 * 10.0 + 0.1;
      const double Z = 10.0 + 0.4 - 0.5;
      EXPECT_NEAR(flow.u[k], 40.0 * X / Z + 16.5 - u, kFlowTol);
      EXPECT_NEAR(flow.v[k], 40.0 * Y / Z + 10.5 - v, kFlowTol);
      EXPECT_EQ(flow.mask[k], uint8_t(PixelClass::Visible));
    } else {
      EXPECT_EQ(std::memcmp(&flow.u[k], &staticFlow.u[k], 4), 0);
      EXPECT_EQ(flow.mask[k], staticFlow.mask[k]);
    }
  }
}

TEST(ObjectFlow, AnObjectMovingBehindTheCameraIsBehind) {
  PlaneScene s;
  PairObjectMotion motion;
  motion.worldMotion = {glm::dmat4(1.0), translation(0.0, 0.0, -12.0)};  // depth 10 -> -2
  FlowField flow;
  groundTruthFlowWithObjects(s.intr, s.depth, s.object, glm::dmat4(1.0), glm::dmat4(1.0), motion,
                             flow);
  for (size_t k = 0; k < s.object.size(); ++k) {
    if (s.object[k] != 1) continue;
    EXPECT_EQ(flow.mask[k], uint8_t(PixelClass::Behind));
  }
}

TEST(ObjectFlow, SceneFlowOfARotatingObjectIsRTimesRMinusR) {
  PlaneScene s;
  // Rotation by 30° about the camera's y axis through the point (0, 0, 10) (the object's
  // origin): for r = X − o, the scene flow is R r − r.
  const double a = 30.0 * kPi / 180.0;
  const glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), a, glm::dvec3(0, 1, 0));
  PairObjectMotion motion;
  motion.worldMotion = {glm::dmat4(1.0), translation(0, 0, 10) * rot * translation(0, 0, -10)};
  SceneFlow flow;
  sceneFlowOf(s.intr, s.depth, s.object, glm::dmat4(1.0), motion, flow);
  for (size_t k = 0; k < s.object.size(); ++k) {
    const double u = double(k % 33) + 0.5, v = double(k / 33) + 0.5;
    if (s.object[k] == 0xFFFFFFFFu) {
      EXPECT_TRUE(std::isnan(flow.x[k]));
      continue;
    }
    if (s.object[k] == 0) {
      EXPECT_EQ(flow.x[k], 0.0f);
      EXPECT_EQ(flow.z[k], 0.0f);
      continue;
    }
    const glm::dvec3 r((u - 16.5) / 40.0 * 10.0, (v - 10.5) / 40.0 * 10.0, 0.0);
    const glm::dvec3 expected(std::cos(a) * r.x + std::sin(a) * r.z - r.x, 0.0,
                              -std::sin(a) * r.x + std::cos(a) * r.z - r.z);
    EXPECT_NEAR(flow.x[k], expected.x, 1e-6);
    EXPECT_NEAR(flow.y[k], 0.0, 1e-6);
    EXPECT_NEAR(flow.z[k], expected.z, 1e-6);
  }
}

TEST(ObjectFlow, WrongObjectBufferSizeIsAnInputError) {
  PlaneScene s;
  PairObjectMotion motion;
  FlowField flow;
  s.object.pop_back();
  EXPECT_THROW(groundTruthFlowWithObjects(s.intr, s.depth, s.object, glm::dmat4(1.0),
                                          glm::dmat4(1.0), motion, flow),
               std::exception);
}

}  // namespace
}  // namespace warpcheck
