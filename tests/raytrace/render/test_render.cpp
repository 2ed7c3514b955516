// Renderer tests: closed-form depth on a flat heightmap, sky = +inf, camera orientation,
// thread-count determinism, traceSegments.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/scene/forest.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

// Embree intersects in float: t carries a relative error of a few float ulps times the
// conditioning of the ray/plane angle; 1e-4 relative is the spec's bound (docs/design.md §8).
constexpr double kDepthRelTol = 1e-4;
constexpr float kInf = std::numeric_limits<float>::infinity();

fs::path makeTempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("warpcheck_test_render_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Writes a 16-bit single-channel PNG with OpenImageIO (row 0 = north edge).
void writePng16(const fs::path& path, int width, int height, const std::vector<uint16_t>& pixels) {
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out);
  const OIIO::ImageSpec spec(width, height, 1, OIIO::TypeDesc::UINT16);
  ASSERT_TRUE(out->open(path.string(), spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, pixels.data()));
  out->close();
}

fs::path writeScene(const fs::path& dir, const nlohmann::json& scene) {
  const fs::path path = dir / "scene.json";
  std::ofstream(path) << scene.dump(2);
  return path;
}

// A flat 65 x 65 heightmap, 10 m cells (640 m square), stored value 160:
// height = 20 + 0.5 * 160 = 100 m exactly.
constexpr double kPlaneHeight = 100.0;
constexpr double kPlaneExtent = 640.0;

Scene makeFlatScene(const fs::path& dir) {
  writePng16(dir / "flat.png", 65, 65, std::vector<uint16_t>(65 * 65, 160));
  const nlohmann::json j = {{"name", "flat-heightmap"},
                            {"terrain",
                             {{"type", "heightmap"},
                              {"file", "flat.png"},
                              {"cell_m", 10.0},
                              {"height_offset_m", 20.0},
                              {"height_scale_m", 0.5}}}};
  return Scene::load(writeScene(dir, j).string());
}

TEST(Render, FlatHeightmapDepthMatchesPlaneClosedForm) {
  const fs::path dir = makeTempDir("flat");
  const Scene scene = makeFlatScene(dir);
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(64, 48, 90.0);
  // 50 m above the plane, pitched down 20 degrees: the top rows look above the horizon.
  camera.worldFromCamera = poseFromHeadingPitchRoll({320.0, 320.0, 150.0}, 30.0, -20.0, 5.0);
  const glm::dmat3 r(camera.worldFromCamera);
  const glm::dvec3 o = camera.position();

  for (const bool depthOnly : {true, false}) {
    const Frame frame = render(scene, camera, {.depthOnly = depthOnly});
    int hits = 0, sky = 0;
    for (int j = 0; j < frame.height; ++j) {
      for (int i = 0; i < frame.width; ++i) {
        const size_t index = size_t(j) * frame.width + i;
        const glm::dvec3 d = r * camera.directionAt(i + 0.5, j + 0.5);
        const float z = frame.depth[index];
        if (d.z >= 0) {  // at or above the horizon: sky
          EXPECT_EQ(z, kInf) << i << "," << j;
          EXPECT_EQ(frame.geomId[index], kNoGeometry);
          ++sky;
          continue;
        }
        const double zExpected = (kPlaneHeight - o.z) / d.z;
        const glm::dvec3 p = o + zExpected * d;
        // Skip a 1 m band at the plane's edges where float rounding decides hit or miss.
        const double margin = std::min({p.x, p.y, kPlaneExtent - p.x, kPlaneExtent - p.y});
        if (std::abs(margin) < 1.0) continue;
        if (margin < 0) {
          EXPECT_EQ(z, kInf) << i << "," << j;
          continue;
        }
        EXPECT_NEAR(z, zExpected, kDepthRelTol * zExpected) << i << "," << j;
        EXPECT_EQ(frame.geomId[index], scene.terrainGeomId());
        ++hits;
      }
    }
    EXPECT_GT(hits, 1000);
    EXPECT_GT(sky, 100);
  }
}

// traceSegments returns t in (tNear, 1] along origin + t * direction, +inf when the segment
// ends before the surface.
TEST(Render, TraceSegmentsOnFlatPlane) {
  const fs::path dir = makeTempDir("segments");
  const Scene scene = makeFlatScene(dir);
  const glm::dvec3 origin(320.0, 320.0, 150.0);
  std::vector<glm::vec3> directions;
  std::vector<double> expected;
  for (int k = 0; k < 37; ++k) {  // not a multiple of 16: exercises the partial packet
    const glm::dvec3 target(100.0 + 11.0 * k, 500.0 - 7.0 * k, kPlaneHeight);
    const double scale = (k % 3 == 0) ? 0.8 : 2.0;  // 0.8: the segment stops 10 m above
    directions.emplace_back((target - origin) * scale);
    expected.push_back(scale < 1 ? std::numeric_limits<double>::infinity() : 1.0 / scale);
  }
  std::vector<float> t(directions.size());
  traceSegments(scene, origin, directions, 0.0f, t);
  for (size_t k = 0; k < t.size(); ++k) {
    if (std::isinf(expected[k])) {
      EXPECT_EQ(t[k], kInf) << k;
    } else {
      EXPECT_NEAR(t[k], expected[k], kDepthRelTol * expected[k]) << k;
    }
  }
}

// A flat heightmap at 0 m with one 200 m block east of the camera and a 100 m block south.
Scene makeCompassScene(const fs::path& dir) {
  constexpr int kSide = 101;  // 10 m cells, 1 km square
  std::vector<uint16_t> pixels(kSide * kSide, 0);
  for (int r = 0; r < kSide; ++r) {
    for (int c = 0; c < kSide; ++c) {
      const int iy = kSide - 1 - r;  // row 0 is north
      if (c >= 80 && c <= 90 && iy >= 45 && iy <= 55) pixels[r * kSide + c] = 200;
      if (iy >= 10 && iy <= 20 && c >= 45 && c <= 55) pixels[r * kSide + c] = 100;
    }
  }
  writePng16(dir / "compass.png", kSide, kSide, pixels);
  const nlohmann::json j = {
      {"name", "compass"},
      {"terrain", {{"type", "heightmap"}, {"file", "compass.png"}, {"cell_m", 10.0}}}};
  return Scene::load(writeScene(dir, j).string());
}

float centreDepth(const Scene& scene, double headingDeg, double pitchDeg) {
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(65, 49, 60.0);  // pixel (32, 24) is the axis
  camera.worldFromCamera = poseFromHeadingPitchRoll({500.0, 500.0, 50.0}, headingDeg, pitchDeg, 0);
  const Frame frame = render(scene, camera, {.depthOnly = true});
  return frame.depth[24 * 65 + 32];
}

TEST(Render, HeadingNinetyLooksEast) {
  const fs::path dir = makeTempDir("compass");
  const Scene scene = makeCompassScene(dir);
  // East: the block's west face rises from 0 m at x = 790 to 200 m at x = 800 along y = 500
  // (a grid line, so the cell diagonal does not matter): z = 50 m is reached at x = 792.5.
  EXPECT_NEAR(centreDepth(scene, 90.0, 0.0), 292.5, kDepthRelTol * 292.5);
  // South: the 100 m block's north face rises between y = 210 and 200: z = 50 at y = 205.
  EXPECT_NEAR(centreDepth(scene, 180.0, 0.0), 295.0, kDepthRelTol * 295.0);
  // North and west: a horizontal ray 50 m above flat ground meets nothing.
  EXPECT_EQ(centreDepth(scene, 0.0, 0.0), kInf);
  EXPECT_EQ(centreDepth(scene, 270.0, 0.0), kInf);
  // Straight down: the ground 50 m below.
  EXPECT_NEAR(centreDepth(scene, 0.0, -90.0), 50.0, kDepthRelTol * 50.0);
}

TEST(Render, ShadedFlatPlaneHasUpNormalsAndSkyAbove) {
  const fs::path dir = makeTempDir("normals");
  const Scene scene = makeFlatScene(dir);
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(32, 24, 90.0);
  camera.worldFromCamera = poseFromHeadingPitchRoll({320.0, 320.0, 150.0}, 0.0, -10.0, 0.0);
  const Frame frame = render(scene, camera);
  constexpr float kNormalTol = 1e-6f;  // a float cross product of axis-aligned edges
  for (size_t p = 0; p < frame.pixelCount(); ++p) {
    if (std::isinf(frame.depth[p])) {
      EXPECT_EQ(frame.normal[3 * p + 2], 0.0f);
      // Sky: bluer than red.
      EXPECT_GT(frame.rgb[3 * p + 2], frame.rgb[3 * p]);
    } else {
      EXPECT_NEAR(frame.normal[3 * p + 0], 0.0f, kNormalTol);
      EXPECT_NEAR(frame.normal[3 * p + 1], 0.0f, kNormalTol);
      EXPECT_NEAR(frame.normal[3 * p + 2], 1.0f, kNormalTol);
    }
    for (int a = 0; a < 3; ++a) EXPECT_TRUE(std::isfinite(frame.rgb[3 * p + a]));
  }
}

// ---- The default scene ----------------------------------------------------------------------

class HillsRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = std::make_unique<Scene>(
        Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json"));
  }
  static void TearDownTestSuite() { scene_.reset(); }

  // A helicopter view 60 m above the ground, pitched down 10 degrees, looking over a forest
  // edge (the place was picked from a rendered overview).
  static Camera helicopter(int width, int height, double headingDeg) {
    Camera camera;
    camera.intrinsics = Intrinsics::fromHfov(width, height, 60.0);
    const double x = 3000, y = 3000;
    camera.worldFromCamera = poseFromHeadingPitchRoll({x, y, scene_->terrainHeight(x, y) + 60.0},
                                                      headingDeg, -10.0, 0.0);
    return camera;
  }

  static std::unique_ptr<Scene> scene_;
};
std::unique_ptr<Scene> HillsRender::scene_;

template <typename T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  // memcmp on an empty vector would pass a null pointer (undefined behaviour).
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

TEST_F(HillsRender, OneAndTwoThreadsGiveIdenticalFrames) {
  for (const bool depthOnly : {false, true}) {
    const Camera camera = helicopter(203, 117, 40.0);  // odd sizes: partial packets and tiles
    Frame one, two;
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
      one = render(*scene_, camera, {.depthOnly = depthOnly});
    }
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
      two = render(*scene_, camera, {.depthOnly = depthOnly});
    }
    EXPECT_TRUE(sameBytes(one.depth, two.depth));
    EXPECT_TRUE(sameBytes(one.geomId, two.geomId));
    EXPECT_TRUE(sameBytes(one.rgb, two.rgb));
    EXPECT_TRUE(sameBytes(one.normal, two.normal));
    EXPECT_EQ(one.rgb.empty(), depthOnly);
  }
}

// renderInto overwrites every pixel: a frame reused from a view looking down (all ground) and
// then rendered from a view with sky ends up bit-identical to a fresh render.
TEST_F(HillsRender, RenderIntoAReusedFrameEqualsAFreshRender) {
  for (const bool depthOnly : {false, true}) {
    const Camera camera = helicopter(203, 117, 40.0);
    Camera down = camera;
    down.worldFromCamera = poseFromHeadingPitchRoll(camera.position(), 40.0, -60.0, 0.0);
    Frame reused;
    renderInto(*scene_, down, {.depthOnly = depthOnly}, reused);
    ASSERT_EQ(std::count(reused.geomId.begin(), reused.geomId.end(), kNoGeometry), 0);
    renderInto(*scene_, camera, {.depthOnly = depthOnly}, reused);
    const Frame fresh = render(*scene_, camera, {.depthOnly = depthOnly});
    EXPECT_TRUE(sameBytes(reused.depth, fresh.depth));
    EXPECT_TRUE(sameBytes(reused.geomId, fresh.geomId));
    EXPECT_TRUE(sameBytes(reused.rgb, fresh.rgb));
    EXPECT_TRUE(sameBytes(reused.normal, fresh.normal));
  }
}

// The frames must be textured (warps are judged on them): neighbouring terrain pixels differ,
// trees are seen, and trees are green.
TEST_F(HillsRender, FramesAreTexturedWithTreesAndSky) {
  const Frame frame = render(*scene_, helicopter(320, 240, 40.0));
  int terrain = 0, trees = 0, sky = 0;
  double sumDiff = 0, sumLum = 0;
  double treeGreen = 0, treeRed = 0;
  for (int j = 0; j < frame.height; ++j) {
    for (int i = 0; i + 1 < frame.width; ++i) {
      const size_t p = size_t(j) * frame.width + i;
      const float* c = &frame.rgb[3 * p];
      const double lum = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
      if (frame.geomId[p] == kNoGeometry) {
        ++sky;
        EXPECT_EQ(frame.depth[p], kInf);
      } else if (scene_->isTree(frame.geomId[p])) {
        ++trees;
        treeGreen += c[1];
        treeRed += c[0];
      } else if (frame.geomId[p + 1] == frame.geomId[p]) {
        const float* n = &frame.rgb[3 * (p + 1)];
        const double lumNext = 0.2126 * n[0] + 0.7152 * n[1] + 0.0722 * n[2];
        sumDiff += std::abs(lumNext - lum);
        sumLum += lum;
        ++terrain;
      }
    }
  }
  ASSERT_GT(terrain, 1000);
  EXPECT_GT(trees, 1000);
  EXPECT_GT(sky, 1000);
  // Mean neighbour contrast above 2 % of the mean luminance: a flat-shaded or untextured
  // terrain gives well under 1 %.
  EXPECT_GT(sumDiff / sumLum, 0.02);
  EXPECT_GT(treeGreen, treeRed);
}

// Mean luminance contrast between terrain pixels `step` apart in a row, relative to the mean
// luminance: the texture the image metrics judge warps on at that scale.
double terrainContrast(const Frame& frame, const Scene& scene, int step) {
  double sumDiff = 0, sumLum = 0;
  auto luminance = [&](size_t p) {
    const float* c = &frame.rgb[3 * p];
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
  };
  for (int j = 0; j < frame.height; ++j) {
    for (int i = 0; i + step < frame.width; ++i) {
      const size_t p = size_t(j) * frame.width + i;
      if (frame.geomId[p] != scene.terrainGeomId() || frame.geomId[p + step] != frame.geomId[p])
        continue;
      sumDiff += std::abs(luminance(p + step) - luminance(p));
      sumLum += luminance(p);
    }
  }
  return sumDiff / sumLum;
}

// Texture at every scale down to a pixel, near and far (docs/raytrace-notes.md "Shading"): on
// the default view (terrain 60 m to km away) and looking down steeply from 30 m (ground
// 30-60 m away, a pixel 10-20 cm wide, so the 2 m fine detail spans ~15 pixels), the contrast
// between terrain pixels 1, 2, 4 and 8 apart grows with the distance, and between neighbours
// it is above a bound that the same scene without detail texture (detail_strength 0: only
// the palette and the slope shading) stays well below: measured 0.053 vs 0.0095 on the
// default view, 0.010 vs 0.00075 on the steep one.
TEST_F(HillsRender, TerrainIsTexturedAtEveryScaleNearAndFar) {
  Camera steep = helicopter(320, 240, 40.0);
  const glm::dvec3 above(3000, 3000, scene_->terrainHeight(3000, 3000) + 30.0);
  steep.worldFromCamera = poseFromHeadingPitchRoll(above, 40.0, -60.0, 0.0);
  const Camera views[] = {helicopter(320, 240, 40.0), steep};
  const double minNeighbourContrast[] = {0.03, 0.005};
  for (int v = 0; v < 2; ++v) {
    const Frame frame = render(*scene_, views[v]);
    double previous = 0;
    for (const int step : {1, 2, 4, 8}) {
      const double contrast = terrainContrast(frame, *scene_, step);
      RecordProperty("contrast_view" + std::to_string(v) + "_step" + std::to_string(step),
                     std::to_string(contrast));
      EXPECT_GT(contrast, step == 1 ? minNeighbourContrast[v] : previous) << v << ", " << step;
      previous = contrast;
    }
  }
}

// Depth-only and full renders trace the same primary rays.
TEST_F(HillsRender, DepthOnlyMatchesFullRenderDepth) {
  const Camera camera = helicopter(96, 64, 200.0);
  const Frame full = render(*scene_, camera);
  const Frame depth = render(*scene_, camera, {.depthOnly = true});
  EXPECT_TRUE(sameBytes(full.depth, depth.depth));
  EXPECT_TRUE(sameBytes(full.geomId, depth.geomId));
  EXPECT_TRUE(depth.rgb.empty());
  EXPECT_TRUE(depth.normal.empty());
}

// The depth of a terrain pixel puts its point on the terrain: terrainHeight at the hit's x, y
// equals the hit's z (altitude above ground is judged by terrainHeight).
TEST_F(HillsRender, TerrainHitsLieOnTerrainHeight) {
  const Camera camera = helicopter(64, 48, 300.0);
  const Frame frame = render(*scene_, camera, {.depthOnly = true});
  const glm::dmat3 r(camera.worldFromCamera);
  int checked = 0;
  for (int j = 0; j < frame.height; ++j) {
    for (int i = 0; i < frame.width; ++i) {
      const size_t p = size_t(j) * frame.width + i;
      if (frame.geomId[p] != scene_->terrainGeomId()) continue;
      const glm::dvec3 hit =
          camera.position() + double(frame.depth[p]) * (r * camera.directionAt(i + 0.5, j + 0.5));
      // Float t over up to a few km: 1e-6 relative of the distance plus 1 mm.
      EXPECT_NEAR(hit.z, scene_->terrainHeight(hit.x, hit.y), 1e-3 + 1e-6 * frame.depth[p]);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

// Many helicopter views over the default scene (positions, headings, pitches and altitudes
// from a fixed list): every render finishes and gives a positive depth or +inf, finite colour.
// Guards the coherent-packet path on instanced trees (see docs/raytrace-notes.md).
TEST_F(HillsRender, ManyHelicopterViewsGiveValidFrames) {
  for (int v = 0; v < 24; ++v) {
    const double x = 300.0 + 237.0 * v, y = 5700.0 - 229.0 * v;
    const double altitude = 30.0 + 3.0 * v, heading = 15.0 * v, pitch = -1.25 * v;
    Camera camera;
    camera.intrinsics = Intrinsics::fromHfov(48, 32, 60.0);
    camera.worldFromCamera = poseFromHeadingPitchRoll(
        {x, y, scene_->terrainHeight(x, y) + altitude}, heading, pitch, 0.0);
    const Frame frame = render(*scene_, camera);
    for (size_t p = 0; p < frame.pixelCount(); ++p) {
      EXPECT_TRUE(frame.depth[p] > 0.0f) << v;
      EXPECT_EQ(std::isinf(frame.depth[p]), frame.geomId[p] == kNoGeometry) << v;
      for (int a = 0; a < 3; ++a) EXPECT_TRUE(std::isfinite(frame.rgb[3 * p + a])) << v;
    }
  }
}

}  // namespace
}  // namespace warpcheck
