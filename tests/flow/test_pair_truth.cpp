// The truth of a pair with moving objects (flow/pair_truth.h) on a real Embree scene: a cube on
// a flat terrain under a static camera, translating or turning; closed-form flow on the cube,
// the static flow on the ground, occlusion of what it covers and uncovers, scene flow, the
// forward/backward round trip, and mv = the pair's backward flow bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <numbers>

#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/pair_truth.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

#include "mesh_shapes.h"

namespace warpcheck {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kPlaneZ = 100.0;
// Flow is stored in float; the moved point is reconstructed from a float depth (relative
// error ~6e-8) at ~60 m: a few 1e-5 px at the 400 px focal length used here.
constexpr double kFlowTol = 2e-4;

SceneDesc flatWith(ObjectDesc cube) {
  const nlohmann::json j = {{"name", "flat-moving"},
                            {"terrain",
                             {{"type", "procedural"},
                              {"seed", 1},
                              {"size_m", {1000.0, 1000.0}},
                              {"cell_m", 10},
                              {"amplitude_m", 0},
                              {"base_height_m", kPlaneZ},
                              {"wavelength_m", 500},
                              {"octaves", 1}}}};
  SceneDesc desc = parseSceneDesc(j, "flat-moving.json");
  cube.jsonPath = "/objects/0";
  desc.objects = {std::move(cube)};
  return desc;
}

/// A 20 m cube standing on the terrain at (500, 500), moving as `motion` says.
Scene cubeScene(ObjectMotion motion) {
  ObjectDesc cube = test::objectDesc("cube", {500.0, 500.0, 110.0}, 10.0);
  cube.motion = std::move(motion);
  return Scene(flatWith(cube), {test::boxMesh()});
}

/// Straight down from 80 m above the terrain: the cube's top face at 60 m.
Camera nadirCamera() {
  Camera c;
  c.intrinsics = Intrinsics::fromHfov(121, 91, 60.0);  // odd sizes
  c.worldFromCamera = poseFromHeadingPitchRoll({500.0, 500.0, kPlaneZ + 80.0}, 0.0, -90.0, 0.0);
  return c;
}

struct Rendered {
  Camera camera;
  Frame frame;
  double timeS;
  TimedFrame timed() const { return {&camera, timeS, &frame}; }
};

Rendered renderAt(const Scene& scene, const Camera& camera, double t) {
  scene.setTime(t);
  return {camera, render(scene, camera, {.depthOnly = true}), t};
}

glm::dvec3 worldPointOf(const Rendered& r, size_t k) {
  const int w = r.camera.intrinsics.width;
  const glm::dvec3 p = r.camera.unproject({double(k % w) + 0.5, double(k / w) + 0.5},
                                          double(r.frame.depth[k]));
  return glm::dvec3(r.camera.worldFromCamera * glm::dvec4(p, 1.0));
}

glm::dvec2 pixelOf(const Camera& camera, const glm::dvec3& world) {
  return camera.project(glm::dvec3(glm::inverse(camera.worldFromCamera) * glm::dvec4(world, 1.0)));
}

ObjectMotion velocity(std::array<double, 3> linear, std::array<double, 3> angularDeg) {
  ObjectMotion m;
  m.kind = ObjectMotion::Kind::Velocity;
  m.linearMS = linear;
  m.angularDegS = angularDeg;
  return m;
}

TEST(PairTruth, TranslatingCubeFlowCoverAndUncover) {
  const Scene scene = cubeScene(velocity({6.0, 0.0, 0.0}, {0.0, 0.0, 0.0}));
  ASSERT_TRUE(scene.hasMovingObjects());
  const Camera camera = nadirCamera();
  const Rendered base = renderAt(scene, camera, 0.0), target = renderAt(scene, camera, 1.0);
  FlowExrContent truth;
  pairTruth(scene, base.timed(), target.timed(), truth);
  size_t cube = 0, covered = 0, uncovered = 0, ground = 0;
  for (size_t k = 0; k < truth.gt.pixelCount(); ++k) {
    const glm::dvec3 x = worldPointOf(base, k);
    if (base.frame.object[k] == 1) {
      ++cube;  // the top face (every visible cube pixel from straight above is on it)
      const glm::dvec2 expected = pixelOf(camera, x + glm::dvec3(6.0, 0.0, 0.0));
      const int w = camera.intrinsics.width;
      EXPECT_NEAR(truth.gt.u[k], expected.x - (double(k % w) + 0.5), kFlowTol) << k;
      EXPECT_NEAR(truth.gt.v[k], expected.y - (double(k / w) + 0.5), kFlowTol) << k;
      EXPECT_EQ(truth.gt.mask[k], uint8_t(PixelClass::Visible));
      // |X' − X|² = 6² m²: float storage of a 6 m vector (~4e-7 m) leaves well under 1e-4.
      EXPECT_NEAR(truth.sceneFlowX[k] * truth.sceneFlowX[k] + truth.sceneFlowY[k] * truth.sceneFlowY[k] +
                      truth.sceneFlowZ[k] * truth.sceneFlowZ[k],
                  36.0, 1e-4);
      continue;
    }
    ++ground;
    // Static world, static camera: no flow but the kernel's rounding of the pose (~1e-14 px).
    EXPECT_NEAR(truth.gt.u[k], 0.0, 1e-12);
    EXPECT_EQ(truth.sceneFlowX[k], 0.0f);
    // Ground the cube covers at t = 1 (its footprint moved to x in [496, 516]) is occluded.
    const bool underCubeAtTarget = x.x > 496.2 && x.x < 515.8 && x.y > 490.2 && x.y < 509.8;
    if (underCubeAtTarget) {
      ++covered;
      EXPECT_EQ(truth.gt.mask[k], uint8_t(PixelClass::Occluded)) << k;
    }
  }
  // Backward: target ground pixels the cube covered at t = 0 (x in [490, 496)) are occluded.
  for (size_t k = 0; k < truth.backward.pixelCount(); ++k) {
    if (target.frame.object[k] != 0) continue;
    const glm::dvec3 x = worldPointOf(target, k);
    if (x.x > 490.2 && x.x < 495.8 && x.y > 490.2 && x.y < 509.8) {
      ++uncovered;
      EXPECT_EQ(truth.backward.mask[k], uint8_t(PixelClass::Occluded)) << k;
    }
  }
  EXPECT_GT(cube, 100u);
  EXPECT_GT(covered, 20u);
  EXPECT_GT(uncovered, 20u);
  EXPECT_GT(ground, 1000u);
}

TEST(PairTruth, RotatingCubeSceneFlowAndRoundTrip) {
  const Scene scene = cubeScene(velocity({0.0, 0.0, 0.0}, {0.0, 0.0, 20.0}));
  const Camera camera = nadirCamera();
  const Rendered base = renderAt(scene, camera, 0.0), target = renderAt(scene, camera, 0.5);
  FlowExrContent truth;
  pairTruth(scene, base.timed(), target.timed(), truth);
  const double a = 20.0 * 0.5 * kPi / 180.0;
  const glm::dmat3 baseFromWorld = glm::transpose(glm::dmat3(camera.worldFromCamera));
  const int w = camera.intrinsics.width, h = camera.intrinsics.height;
  size_t checked = 0, roundTrips = 0;
  for (size_t k = 0; k < truth.gt.pixelCount(); ++k) {
    if (base.frame.object[k] != 1) continue;
    // Scene flow: R(ωΔt)·r − r about the vertical through the cube's origin, in base axes.
    const glm::dvec3 r = worldPointOf(base, k) - glm::dvec3(500.0, 500.0, 110.0);
    const glm::dvec3 moved(std::cos(a) * r.x - std::sin(a) * r.y,
                           std::sin(a) * r.x + std::cos(a) * r.y, r.z);
    const glm::dvec3 expected = baseFromWorld * (moved - r);
    // 1e-4 m: the point comes from a float depth at 60 m (~4e-6 m) and is stored in float.
    EXPECT_NEAR(truth.sceneFlowX[k], expected.x, 1e-4);
    EXPECT_NEAR(truth.sceneFlowY[k], expected.y, 1e-4);
    EXPECT_NEAR(truth.sceneFlowZ[k], expected.z, 1e-4);
    ++checked;
    // Forward then backward returns to the start where both are visible: the backward flow
    // sampled bilinearly at the landing point. Seen straight down, the turning top face moves
    // as a 2D rotation, an affine field, which bilinear sampling reproduces exactly inside it.
    if (truth.gt.mask[k] != uint8_t(PixelClass::Visible)) continue;
    const double uk = double(k % w) + 0.5 + truth.gt.u[k], vk = double(k / w) + 0.5 + truth.gt.v[k];
    const int i0 = int(std::floor(uk - 0.5)), j0 = int(std::floor(vk - 0.5));
    if (i0 < 0 || j0 < 0 || i0 + 1 >= w || j0 + 1 >= h) continue;
    bool allOnFace = true;
    double bu = 0, bv = 0;
    const double fu = uk - 0.5 - i0, fv = vk - 0.5 - j0;
    for (int dj = 0; dj < 2; ++dj) {
      for (int di = 0; di < 2; ++di) {
        const size_t t = size_t(j0 + dj) * size_t(w) + size_t(i0 + di);
        allOnFace = allOnFace && target.frame.object[t] == 1 &&
                    truth.backward.mask[t] == uint8_t(PixelClass::Visible);
        const double weight = (di ? fu : 1 - fu) * (dj ? fv : 1 - fv);
        bu += weight * truth.backward.u[t];
        bv += weight * truth.backward.v[t];
      }
    }
    if (!allOnFace) continue;
    EXPECT_NEAR(uk + bu, double(k % w) + 0.5, 1e-4) << k;
    EXPECT_NEAR(vk + bv, double(k / w) + 0.5, 1e-4) << k;
    ++roundTrips;
  }
  EXPECT_GT(checked, 100u);
  EXPECT_GT(roundTrips, 50u);
}

TEST(PairTruth, MotionVectorsEqualThePairsBackwardFlowBitForBit) {
  const Scene scene = cubeScene(velocity({3.0, -2.0, 0.0}, {0.0, 0.0, 10.0}));
  Camera moving = nadirCamera();
  const Rendered base = renderAt(scene, moving, 0.25);
  moving.worldFromCamera[3] += glm::dvec4(1.0, 0.5, 0.0, 0.0);
  const Rendered target = renderAt(scene, moving, 0.5);
  FlowExrContent truth;
  pairTruth(scene, base.timed(), target.timed(), truth);
  Frame withMv = target.frame;
  motionVectors(scene, target.timed(), base.timed(), withMv);
  ASSERT_EQ(withMv.mvU.size(), truth.backward.u.size());
  EXPECT_EQ(std::memcmp(withMv.mvU.data(), truth.backward.u.data(), withMv.mvU.size() * 4), 0);
  EXPECT_EQ(std::memcmp(withMv.mvV.data(), truth.backward.v.data(), withMv.mvV.size() * 4), 0);
}

TEST(PairTruth, FrozenObjectsGiveTheStaticGroundTruthBitForBit) {
  const Scene scene = cubeScene(ObjectMotion{});
  EXPECT_FALSE(scene.hasMovingObjects());
  Camera a = nadirCamera(), b = nadirCamera();
  b.worldFromCamera = poseFromHeadingPitchRoll({503.0, 498.0, kPlaneZ + 78.0}, 5.0, -85.0, 1.0);
  const Rendered base = renderAt(scene, a, 0.0), target = renderAt(scene, b, 1.0 / 30.0);
  FlowExrContent truth;
  pairTruth(scene, base.timed(), target.timed(), truth);
  FlowField expected;
  groundTruthWithVisibility(scene, a, b, base.frame.depth, expected);
  EXPECT_EQ(std::memcmp(truth.gt.u.data(), expected.u.data(), expected.u.size() * 4), 0);
  EXPECT_EQ(std::memcmp(truth.gt.v.data(), expected.v.data(), expected.v.size() * 4), 0);
  EXPECT_EQ(truth.gt.mask, expected.mask);
  for (size_t k = 0; k < truth.sceneFlowX.size(); ++k) {
    if (std::isnan(truth.sceneFlowX[k])) continue;  // sky
    ASSERT_EQ(truth.sceneFlowX[k], 0.0f);
  }
}

}  // namespace
}  // namespace warpcheck
