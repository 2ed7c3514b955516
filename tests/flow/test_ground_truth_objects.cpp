// Ground truth on scenes with objects (issue 22): a cube on a flat terrain hides, from a
// target camera moved sideways, terrain the base camera sees — the occlusion mask must say
// so exactly where the segment from the target camera to the base pixel's point enters the
// cube (closed form: ray/box slab test in double). The same on a scene without terrain, and
// the depth-image warp and linearized flow run on mesh depth as on terrain depth.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

#include "mesh_shapes.h"

namespace warpcheck {
namespace {

using test::boxMesh;
using test::intersectBox;

SceneDesc flatWithCube(bool terrain) {
  SceneDesc desc;
  if (terrain) {
    const nlohmann::json j = {{"name", "flat-cube"},
                              {"terrain",
                               {{"type", "procedural"},
                                {"seed", 1},
                                {"size_m", {1000, 1000}},
                                {"cell_m", 10},
                                {"amplitude_m", 0},
                                {"base_height_m", 100},
                                {"wavelength_m", 500},
                                {"octaves", 1}}}};
    desc = parseSceneDesc(j, "flat-cube.json");
  } else {
    desc.name = "cube-only";
    desc.hasTerrain = false;
  }
  ObjectDesc cube = test::objectDesc("cube", {500.0, 500.0, 110.0}, 10.0);
  cube.jsonPath = "/objects/0";
  desc.objects.push_back(cube);
  return desc;
}

Camera camera(glm::dvec3 position, double heading = 0.0) {
  Camera c;
  c.intrinsics = Intrinsics::fromHfov(96, 72, 60.0);
  c.worldFromCamera = poseFromHeadingPitchRoll(position, heading, -12.0, 0.0);
  return c;
}

struct Tally {
  int occluded = 0, visible = 0, ambiguous = 0, terrainOccluded = 0;
};

// Compares the mask of every Visible/Occluded pixel with the closed form: the segment from the
// target camera to the base pixel's world point P (from its rendered depth, as the ground
// truth reconstructs it) enters the cube [lo, hi] before t = 1 - relTol. A flat terrain
// occludes nothing (every segment from above reaches the plane only at its end); pixels whose
// segment passes within 1 mm of the cube's silhouette, or enters it within 1e-4 of the
// threshold, are left to float rounding and counted as ambiguous.
Tally checkOcclusion(const Scene& scene, const Camera& base, const Camera& target) {
  const Frame frame = render(scene, base, {.depthOnly = true});
  FlowField gt;
  groundTruthWithVisibility(scene, base, target, frame.depth, gt);
  const glm::dvec3 lo(490.0, 490.0, 100.0), hi(510.0, 510.0, 120.0), pad(1e-3);
  const double threshold = 1.0 - OcclusionOptions{}.relTol;
  const glm::dvec3 o = target.position();
  Tally tally;
  for (int j = 0; j < frame.height; ++j) {
    for (int i = 0; i < frame.width; ++i) {
      const size_t k = size_t(j) * frame.width + i;
      const auto cls = PixelClass(gt.mask[k]);
      if (cls != PixelClass::Visible && cls != PixelClass::Occluded) continue;
      const glm::dvec3 p = glm::dvec3(base.worldFromCamera *
                                      glm::dvec4(base.unproject({i + 0.5, j + 0.5}, frame.depth[k]), 1.0));
      const glm::dvec3 d = p - o;
      const auto inner = intersectBox(o, d, lo + pad, hi - pad);
      const auto outer = intersectBox(o, d, lo - pad, hi + pad);
      const auto exact = intersectBox(o, d, lo, hi);
      const bool occluded = exact && exact->tEnter > 0 && exact->tEnter < threshold;
      if (bool(inner) != bool(outer) || (exact && std::abs(exact->tEnter - threshold) < 1e-4)) {
        ++tally.ambiguous;
        continue;
      }
      EXPECT_EQ(cls == PixelClass::Occluded, occluded) << i << "," << j;
      if (occluded) {
        ++tally.occluded;
        if (frame.object[k] == kTerrainObject) ++tally.terrainOccluded;
      } else {
        ++tally.visible;
      }
    }
  }
  return tally;
}

TEST(GroundTruthObjects, CubeOccludesTerrainFromTheTargetView) {
  const Scene scene(flatWithCube(true), std::vector<Mesh>{boxMesh()});
  // Base south of the cube; target 14 m east: terrain north-west of the cube goes behind it.
  const Tally t =
      checkOcclusion(scene, camera({500.0, 440.0, 128.0}), camera({514.0, 440.0, 128.0}));
  EXPECT_GT(t.terrainOccluded, 100);
  EXPECT_GT(t.visible, 2000);
  EXPECT_LT(t.ambiguous, 100);
  RecordProperty("occluded", t.occluded);
  RecordProperty("ambiguous", t.ambiguous);
}

// No terrain: the cube's own faces occlude each other (the target sees the base's west face
// from the east side: hidden), the sky stays sky.
TEST(GroundTruthObjects, CubeWithoutTerrainOccludesItsOwnFaces) {
  const Scene scene(flatWithCube(false), std::vector<Mesh>{boxMesh()});
  // Both aimed at the cube's centre (30 m aside, 50 m ahead: heading atan(30/50) = 31 deg).
  const Camera base = camera({470.0, 450.0, 128.0}, 31.0);
  const Camera target = camera({530.0, 450.0, 128.0}, -31.0);
  const Tally t = checkOcclusion(scene, base, target);
  EXPECT_GT(t.occluded, 50);  // the west face, seen from the base only
  EXPECT_GT(t.visible, 200);
  const Frame frame = render(scene, base, {.depthOnly = true});
  FlowField gt;
  groundTruthWithVisibility(scene, base, target, frame.depth, gt);
  size_t sky = 0;
  for (size_t k = 0; k < gt.mask.size(); ++k) {
    if (frame.object[k] == kSkyObject) {
      EXPECT_EQ(gt.mask[k], uint8_t(PixelClass::Sky));
      ++sky;
    }
  }
  EXPECT_GT(sky, 1000u);
}

// The depth-image warp and the linearized flow take mesh depth like terrain depth: for a
// pure sideways translation (Tx only, exact for the DI warp: docs/design.md §3) the DI flow
// equals the ground truth on every finite-depth pixel, cube and terrain alike.
TEST(GroundTruthObjects, DepthImageWarpOnMeshDepthEqualsTruthForTx) {
  const Scene scene(flatWithCube(true), std::vector<Mesh>{boxMesh()});
  const Camera base = camera({500.0, 440.0, 128.0});
  const Camera target = camera({502.0, 440.0, 128.0});
  const Frame frame = render(scene, base, {.depthOnly = true});
  const glm::dmat4 targetFromBase = glm::inverse(target.worldFromCamera) * base.worldFromCamera;
  const Motion p = motionFromTransform(targetFromBase);
  FlowField gt, di, lf;
  groundTruthFlow(base.intrinsics, frame.depth, targetFromBase, gt);
  depthImageWarp(base.intrinsics, frame.depth, p, di);
  evaluate(linearize(base.intrinsics, frame.depth, p), p, lf);
  size_t cube = 0;
  for (size_t k = 0; k < gt.pixelCount(); ++k) {
    if (!std::isfinite(frame.depth[k])) continue;
    EXPECT_NEAR(di.u[k], gt.u[k], 1e-3) << k;
    EXPECT_NEAR(di.v[k], gt.v[k], 1e-3) << k;
    // Linearized at p itself: the first-order model reproduces the DI warp there.
    EXPECT_NEAR(lf.u[k], di.u[k], 1e-3) << k;
    cube += frame.object[k] == 1u;
  }
  EXPECT_GT(cube, 500u);
}

}  // namespace
}  // namespace warpcheck
