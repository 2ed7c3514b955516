// Occlusion by rtcOccluded16 over 4x4 tiles (markOcclusions) against the closest-hit segment
// trace it replaced (traceSegments: occluded when the first hit lies at t < 1 - relTol), on the
// default scene along the paper's camera paths at 320x240. The masks must be identical, pixel
// for pixel. Registered with a short ctest TIMEOUT (tests/flow/CMakeLists.txt): Embree 3.13.5's
// rtcOccluded16 never returned on this scene with a coherent context, so a regression to it
// fails as a timeout instead of hanging the suite.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/raytrace/renderer.h>
#include <warpcheck/raytrace/scene.h>

namespace warpcheck {
namespace {

/// The closest-hit reference: every Visible pixel's segment traced with rtcIntersect16.
std::vector<uint8_t> closestHitMask(const Scene& scene, const Camera& base, const Camera& target,
                                    std::span<const float> depth, FlowField flow) {
  const OcclusionOptions options;
  std::vector<size_t> pixels;
  std::vector<glm::vec3> directions;
  const int w = base.intrinsics.width;
  for (size_t k = 0; k < flow.mask.size(); ++k) {
    if (flow.mask[k] != uint8_t(PixelClass::Visible)) continue;
    const glm::dvec2 uv(double(k % size_t(w)) + 0.5, double(k / size_t(w)) + 0.5);
    const glm::dvec4 p = base.worldFromCamera * glm::dvec4(base.unproject(uv, depth[k]), 1.0);
    pixels.push_back(k);
    directions.push_back(glm::vec3(glm::dvec3(p) - target.position()));
  }
  std::vector<float> tHit(directions.size());
  traceSegments(scene, target.position(), directions, options.tNear, tHit);
  for (size_t s = 0; s < pixels.size(); ++s) {
    if (double(tHit[s]) < 1.0 - options.relTol) flow.mask[pixels[s]] = uint8_t(PixelClass::Occluded);
  }
  return flow.mask;
}

class OcclusionPackets : public ::testing::TestWithParam<const char*> {};

TEST_P(OcclusionPackets, MasksEqualTheClosestHitTraceAlongAPaperPath) {
  static const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  const CameraPath path =
      loadCameraPath(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/paths/" + GetParam() + ".json",
                     [](double x, double y) { return scene.terrainHeight(x, y); });
  int occludedSeen = 0;
  // Pairs as the paper run makes them: a base and targets up to 29 frames later.
  for (int base : {0, 40}) {
    const Camera b = path.cameraAt(base);
    const Frame frame = render(scene, b, {.depthOnly = true});
    for (int offset : {1, 12, 29}) {
      const Camera t = path.cameraAt(base + offset);
      FlowField flow;
      groundTruthFlow(b.intrinsics, frame.depth, targetFromBase(b.worldFromCamera, t.worldFromCamera),
                      flow);
      const std::vector<uint8_t> reference = closestHitMask(scene, b, t, frame.depth, flow);
      markOcclusions(scene, b, t, frame.depth, flow);
      size_t differ = 0;
      for (size_t k = 0; k < reference.size(); ++k) {
        differ += reference[k] != flow.mask[k];
        occludedSeen += flow.mask[k] == uint8_t(PixelClass::Occluded);
      }
      EXPECT_EQ(differ, 0u) << GetParam() << " base " << base << " offset " << offset;
    }
  }
  RecordProperty("occluded_pixels", occludedSeen);
}

INSTANTIATE_TEST_SUITE_P(PaperPaths, OcclusionPackets,
                         ::testing::Values("tx", "tz", "ry", "full"));

}  // namespace
}  // namespace warpcheck
