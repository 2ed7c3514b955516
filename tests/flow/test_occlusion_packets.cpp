// Occlusion by coherent segment packets over 4x4 tiles (markOcclusions) against the closest-hit
// segment trace it replaced (traceSegments: occluded when the first hit lies at t < 1 - relTol),
// on the default scene along the paper's camera paths at 320x240. The masks must be identical,
// pixel for pixel. Registered with a short ctest TIMEOUT (tests/flow/CMakeLists.txt): Embree
// 3.13.5's rtcOccluded16 never returned on this scene with a coherent context, so a regression
// to it fails as a timeout instead of hanging the suite. Also: the fan side test of the exact
// fallback decides like the plain one, and the buffers markOcclusions keeps between calls
// change no mask.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/scene/heightfield_tracer.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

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

// A rough 9 x 7 heightfield on a 2 m grid, heights in [0, 20) m: slopes up to 10.
Heightfield roughField() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> height(0.0f, 20.0f);
  std::vector<float> heights(9 * 7);
  for (float& h : heights) h = height(rng);
  return Heightfield(9, 7, 2.0, std::move(heights));
}

TEST(FanSideTest, DecidesLikeThePlainSideTestForEveryOriginAndSegment) {
  const Heightfield field = roughField();
  const HeightfieldTracer tracer(field);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  // Origins well above, just above, on a vertex, on a grid line, just below, below, outside the
  // extent and above everything.
  const double h11 = field.at(1, 1), hLine = tracer.surfaceHeight(6.0, 5.3);
  const std::vector<glm::dvec3> origins = {
      {5.1, 4.2, 60.0},         {5.1, 4.2, tracer.surfaceHeight(5.1, 4.2) + 1e-7},
      {2.0, 2.0, h11},          {6.0, 5.3, hLine + 1e-3},
      {7.7, 3.3, tracer.surfaceHeight(7.7, 3.3) - 1e-6}, {3.0, 9.0, -5.0},
      {-4.0, 30.0, 10.0},       {8.0, 6.0, 25.0}};
  int decided = 0, changed = 0;
  for (const glm::dvec3& o : origins) {
    const HeightfieldTracer::Fan fan = tracer.fanFrom(o);
    for (int n = 0; n < 4000; ++n) {
      // Segments to points spread over and around the field, some along the grid axes.
      glm::dvec3 to(8.0 + 10.0 * unit(rng), 6.0 + 8.0 * unit(rng), 10.0 + 15.0 * unit(rng));
      if (n % 7 == 0) to.x = o.x;
      if (n % 11 == 0) to.y = o.y;
      const glm::dvec3 d = to - o;
      for (double tNear : {0.0, 1e-6, 0.3}) {
        for (double tFar : {1.0 - 1e-3, 1.0, double(INFINITY)}) {
          const bool plain = tracer.mayChangeSide(o, d, tNear, tFar);
          ASSERT_EQ(tracer.mayChangeSide(fan, d, tNear, tFar), plain)
              << "origin (" << o.x << ", " << o.y << ", " << o.z << ") to (" << to.x << ", "
              << to.y << ", " << to.z << ") over (" << tNear << ", " << tFar << "]";
          ++decided;
          changed += plain;
        }
      }
    }
  }
  // Both answers occur, so the comparison covered segments that cross and that do not.
  EXPECT_GT(changed, decided / 20);
  EXPECT_LT(changed, decided - decided / 20);
}

// The same field on cells of `cellM`: 2 m is a power of two (surfaceHeight multiplies by the
// exact inverse), 0.3 m is not (it divides, and float vertex lines are unevenly spaced);
// heights times `heightScale` (a small scale makes a gentle field, whose slope bound lets the
// fan prove a segment's start side far from the origin).
Heightfield roughFieldOnCells(double cellM, float heightScale = 1.0f) {
  const Heightfield f = roughField();
  std::vector<float> heights(f.heights().begin(), f.heights().end());
  for (float& h : heights) h *= heightScale;
  return Heightfield(f.cols(), f.rows(), cellM, std::move(heights));
}

bool sameBits(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) ||
         std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

TEST(SurfaceHeightsTest, BatchGivesTheSingleLookUpsBitsEverywhere) {
  for (double cellM : {2.0, 0.3}) {
    const Heightfield field = roughFieldOnCells(cellM);
    const HeightfieldTracer tracer(field);
    const double extentX = (field.cols() - 1) * cellM, extentY = (field.rows() - 1) * cellM;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> unit(-0.2, 1.2);
    constexpr int kLanes = HeightfieldTracer::kLanes;
    for (int batch = 0; batch < 2000; ++batch) {
      double x[kLanes], y[kLanes], out[kLanes];
      for (int k = 0; k < kLanes; ++k) {
        x[k] = unit(rng) * extentX;
        y[k] = unit(rng) * extentY;
        // Vertices, grid lines, diagonals, the borders, far outside, and NaN.
        const int i = k % field.cols(), j = (k + batch) % field.rows();
        if (batch % 5 == 1) x[k] = float(i * cellM);
        if (batch % 5 == 2) y[k] = float(j * cellM);
        if (batch % 5 == 3) y[k] = float(j * cellM) + (float((i + 1) * cellM) - x[k]);
        if (batch == 4 && k < 4) x[k] = (k % 2 ? 1e300 : -1e300);
        if (batch == 9 && k == 3) y[k] = NAN;
      }
      tracer.surfaceHeights(x, y, out);
      for (int k = 0; k < kLanes; ++k) {
        ASSERT_TRUE(sameBits(out[k], tracer.surfaceHeight(x[k], y[k])))
            << "cell " << cellM << " at (" << x[k] << ", " << y[k] << "): " << out[k] << " vs "
            << tracer.surfaceHeight(x[k], y[k]);
      }
    }
  }
}

TEST(FanSideTest, LanesDecideLikeOneSegmentAtATime) {
  for (const auto& [cellM, heightScale] : {std::pair(2.0, 1.0f), {0.3, 1.0f}, {2.0, 0.01f}}) {
    const Heightfield field = roughFieldOnCells(cellM, heightScale);
    const HeightfieldTracer tracer(field);
    const double s = cellM / 2.0;  // the scale of roughField's coordinates
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const std::vector<glm::dvec3> origins = {
        {5.1 * s, 4.2 * s, 60.0},
        {5.1 * s, 4.2 * s, tracer.surfaceHeight(5.1 * s, 4.2 * s) + 1e-7},
        {2.0 * s, 2.0 * s, field.at(1, 1)},
        {7.7 * s, 3.3 * s, tracer.surfaceHeight(7.7 * s, 3.3 * s) - 1e-6},
        {-4.0 * s, 30.0 * s, 10.0},
        {8.0 * s, 6.0 * s, 25.0}};
    constexpr int kLanes = HeightfieldTracer::kLanes;
    int decided = 0, changed = 0;
    for (const glm::dvec3& origin : origins) {
      const glm::vec3 o(origin);  // the renderer's float origin and its fan
      const HeightfieldTracer::Fan fan = tracer.fanFrom(glm::dvec3(o));
      for (int packet = 0; packet < 600; ++packet) {
        float dx[kLanes], dy[kLanes], dz[kLanes], tNear[kLanes];
        for (int k = 0; k < kLanes; ++k) {
          // Segments to points over, on and around the surface (the occlusion test's ends).
          glm::dvec3 to(s * (8.0 + 10.0 * unit(rng)), s * (6.0 + 8.0 * unit(rng)), 0.0);
          to.z = k % 3 == 0 ? tracer.surfaceHeight(to.x, to.y) + 0.01 * unit(rng)
                            : 10.0 + 15.0 * unit(rng);
          if (k % 7 == 0) to.x = o.x;
          const glm::vec3 d(to - glm::dvec3(o));
          dx[k] = d.x, dy[k] = d.y, dz[k] = d.z;
          // Starts at the origin, along the way, the occlusion test's tNear, and past every tFar.
          tNear[k] = k % 5 == 0 ? 0.0f : k % 5 == 1 ? 0.3f : k % 5 == 4 ? 1.5f : 1e-6f;
        }
        const uint32_t mask = uint32_t(rng()) & 0xFFFFu;
        for (double tFar :
             {double(std::nextafter(float(1.0 - 1e-3), 0.0f)), 1.0, double(INFINITY)}) {
          const uint32_t lanes = tracer.mayChangeSideLanes(fan, {dx, dy, dz, tNear, tFar, mask});
          for (int k = 0; k < kLanes; ++k) {
            const bool one = (mask >> k) & 1u
                                 ? tracer.mayChangeSide(fan, {dx[k], dy[k], dz[k]}, tNear[k], tFar)
                                 : false;
            ASSERT_EQ(((lanes >> k) & 1u) != 0, one) << "cell " << cellM << " lane " << k;
            decided += (mask >> k) & 1u;
            changed += one;
          }
        }
      }
    }
    // Both answers occur, so the comparison covered segments that cross and that do not.
    EXPECT_GT(changed, decided / 20);
    EXPECT_LT(changed, decided - decided / 20);
  }
}

TEST(OcclusionBuffers, CallsOfOtherSizesAndOnOtherThreadsChangeNoMask) {
  static const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  const CameraPath path =
      loadCameraPath(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/paths/full.json",
                     [](double x, double y) { return scene.terrainHeight(x, y); });
  auto resized = [](Camera c, int w, int h) {
    c.intrinsics = Intrinsics::fromHfov(w, h, 60.0);
    return c;
  };
  auto mask = [&](const Camera& b, const Camera& t) {
    const Frame frame = render(scene, b, {.depthOnly = true});
    FlowField flow;
    groundTruthFlow(b.intrinsics, frame.depth,
                    targetFromBase(b.worldFromCamera, t.worldFromCamera), flow);
    markOcclusions(scene, b, t, frame.depth, flow);
    return flow.mask;
  };
  const Camera b = resized(path.cameraAt(0), 161, 97), t = resized(path.cameraAt(20), 161, 97);
  const std::vector<uint8_t> first = mask(b, t);
  size_t occluded = 0;
  for (uint8_t m : first) occluded += m == uint8_t(PixelClass::Occluded);
  ASSERT_GT(occluded, 0u);
  // A larger and a smaller call in between leave the buffers at other sizes.
  mask(resized(path.cameraAt(3), 250, 141), resized(path.cameraAt(9), 250, 141));
  mask(resized(path.cameraAt(5), 17, 11), resized(path.cameraAt(6), 17, 11));
  EXPECT_EQ(mask(b, t), first);
  std::vector<uint8_t> fromThreads[2];
  std::thread a([&] { fromThreads[0] = mask(b, t); });
  std::thread c([&] { fromThreads[1] = mask(b, t); });
  a.join();
  c.join();
  EXPECT_EQ(fromThreads[0], first);
  EXPECT_EQ(fromThreads[1], first);
}

}  // namespace
}  // namespace warpcheck
