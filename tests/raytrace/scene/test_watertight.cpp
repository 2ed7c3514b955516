// Watertight ground truth: no ray through a grid edge, a vertex or a cell diagonal
// may miss the terrain. Cameras placed the way people place them — on grid lines, above
// vertices and edge midpoints, looking along the grid axes or straight down, with odd image
// sizes so that a pixel column lies exactly on the heading — on a sloped plane (closed-form
// depth) and on a rough heightmap seen from inside its extent (every ray must hit).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/scene/heightfield_tracer.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

// Embree intersects in float; the closed form is double (issue 10: 1e-4 relative).
constexpr double kDepthRelTol = 1e-4;

fs::path makeTempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("warpcheck_test_watertight_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Writes `raw` (row 0 = north edge) as a 16-bit PNG heightmap and a scene file for it.
std::string writeHeightmapScene(const fs::path& dir, int side, const std::vector<uint16_t>& raw,
                                double cellM, double scaleM) {
  const std::string png = (dir / "terrain.png").string();
  auto out = OIIO::ImageOutput::create(png);
  EXPECT_TRUE(out);
  const OIIO::ImageSpec spec(side, side, 1, OIIO::TypeDesc::UINT16);
  EXPECT_TRUE(out->open(png, spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, raw.data()));
  out->close();
  const nlohmann::json scene = {{"name", "watertight"},
                                {"terrain",
                                 {{"type", "heightmap"},
                                  {"file", "terrain.png"},
                                  {"cell_m", cellM},
                                  {"height_scale_m", scaleM}}}};
  const fs::path path = dir / "scene.json";
  std::ofstream(path) << scene.dump(2);
  return path.string();
}

// The sloped plane: 81 x 81 vertices of 50 m (4 km square), z = 0.1 x + 0.05 y exactly
// (stored value 2 ix + iy, scale 2.5 m: every height is an exact float).
constexpr int kPlaneSide = 81;
constexpr double kPlaneCell = 50.0;
constexpr double kPlaneExtent = (kPlaneSide - 1) * kPlaneCell;
constexpr double kSlopeX = 0.1, kSlopeY = 0.05;

std::string writeSlopedPlane(const fs::path& dir) {
  std::vector<uint16_t> raw(size_t(kPlaneSide) * kPlaneSide);
  for (int r = 0; r < kPlaneSide; ++r) {
    const int iy = kPlaneSide - 1 - r;
    for (int ix = 0; ix < kPlaneSide; ++ix)
      raw[size_t(r) * kPlaneSide + ix] = uint16_t(2 * ix + iy);
  }
  return writeHeightmapScene(dir, kPlaneSide, raw, kPlaneCell, 2.5);
}

double planeHeight(double x, double y) { return kSlopeX * x + kSlopeY * y; }

// The rough heightmap: 201 x 201 vertices of 5 m, independent random heights in [0, 20] m
// per vertex (every cell is a different pair of tilted triangles).
constexpr int kRoughSide = 201;
constexpr double kRoughCell = 5.0;

std::string writeRoughHeightmap(const fs::path& dir) {
  std::mt19937 rng(10);
  std::uniform_int_distribution<int> value(0, 4000);
  std::vector<uint16_t> raw(size_t(kRoughSide) * kRoughSide);
  for (auto& v : raw) v = uint16_t(value(rng));
  return writeHeightmapScene(dir, kRoughSide, raw, kRoughCell, 0.005);
}

struct View {
  int width, height;
  glm::dvec3 position;
  double headingDeg, pitchDeg;
};

Camera cameraFor(const View& v) {
  Camera c;
  c.intrinsics = Intrinsics::fromHfov(v.width, v.height, 60.0);
  c.worldFromCamera = poseFromHeadingPitchRoll(v.position, v.headingDeg, v.pitchDeg, 0.0);
  return c;
}

std::string describe(const View& v) {
  char text[160];
  std::snprintf(text, sizeof text, "%dx%d at (%.1f, %.1f, %.1f) heading %.0f pitch %.0f", v.width,
                v.height, v.position.x, v.position.y, v.position.z, v.headingDeg, v.pitchDeg);
  return text;
}

// Horizontal positions the issue names, in units of cells: above a vertex, on a grid row
// between vertices (edge midpoint), on a grid column, and at a cell centre on the diagonal.
const std::vector<glm::dvec2> kGridSpots = {{40.0, 40.0}, {40.5, 40.0}, {40.0, 40.5},
                                            {40.5, 40.5}, {20.0, 60.0}, {60.5, 20.0}};

std::vector<View> slopedPlaneViews() {
  std::vector<View> views;
  for (auto [w, h] : {std::pair{161, 121}, {101, 75}}) {
    for (const glm::dvec2& spot : kGridSpots) {
      const double x = spot.x * kPlaneCell, y = spot.y * kPlaneCell;
      for (double heading : {0.0, 90.0, 180.0, 270.0, 45.0}) {
        for (double pitch : {-25.0, -60.0, -90.0}) {
          views.push_back({w, h, {x, y, planeHeight(x, y) + 50.0}, heading, pitch});
        }
      }
    }
  }
  return views;
}

// Closed-form hit parameter of origin + t dir on the plane, or +inf if it misses the plane
// or lands outside the terrain (with a one-cell margin so that border rays are not judged).
double planeHit(const glm::dvec3& o, const glm::dvec3& d) {
  const double t = (planeHeight(o.x, o.y) - o.z) / (d.z - kSlopeX * d.x - kSlopeY * d.y);
  if (!(t > 0) || !std::isfinite(t)) return INFINITY;
  const glm::dvec3 p = o + t * d;
  const double margin = kPlaneCell;
  const bool inside =
      p.x > margin && p.y > margin && p.x < kPlaneExtent - margin && p.y < kPlaneExtent - margin;
  return inside ? t : INFINITY;
}

struct Tally {
  long long mustHit = 0, missed = 0, offClosedForm = 0, fallbackHits = 0;
  void operator+=(const Tally& t) {
    mustHit += t.mustHit;
    missed += t.missed;
    offClosedForm += t.offClosedForm;
    fallbackHits += t.fallbackHits;
  }
};

// The three ways to build a scene: Embree as before issue 10, with its robust mode only, and
// the watertight default (robust mode and the exact terrain fallback).
struct Mode {
  const char* name;
  SceneBuildOptions options;
};
const Mode kPlain{"plain Embree", {.robust = false, .exactTerrainFallback = false}};
const Mode kRobustOnly{"robust only", {.robust = true, .exactTerrainFallback = false}};
const Mode kWatertight{"watertight", {}};

Tally checkSlopedPlaneView(const Scene& scene, const View& view) {
  const Camera camera = cameraFor(view);
  const Frame frame = render(scene, camera, {.depthOnly = true});
  const glm::dmat3 rotation(camera.worldFromCamera);
  Tally tally;
  tally.fallbackHits = (long long)frame.fallback.hits;
  for (int j = 0; j < view.height; ++j) {
    for (int i = 0; i < view.width; ++i) {
      const glm::dvec3 d = rotation * camera.directionAt(i + 0.5, j + 0.5);
      const double expected = planeHit(camera.position(), d);
      if (!std::isfinite(expected)) continue;
      ++tally.mustHit;
      const double depth = frame.depth[size_t(j) * view.width + i];
      if (!std::isfinite(depth)) {
        ++tally.missed;
      } else if (std::abs(depth - expected) > kDepthRelTol * expected) {
        ++tally.offClosedForm;
      }
    }
  }
  return tally;
}

Tally checkSlopedPlane(const std::string& sceneFile, const Mode& mode) {
  const Scene scene = Scene::load(sceneFile, mode.options);
  Tally total;
  for (const View& view : slopedPlaneViews()) {
    const Tally t = checkSlopedPlaneView(scene, view);
    if (mode.options.exactTerrainFallback && (t.missed || t.offClosedForm)) {
      std::printf("  %s: %lld of %lld missed, %lld off the closed form\n", describe(view).c_str(),
                  t.missed, t.mustHit, t.offClosedForm);
    }
    total += t;
  }
  std::printf(
      "sloped plane, %s: %lld of %lld rays that must hit missed, %lld off the closed form, "
      "%lld found by the exact fallback\n",
      mode.name, total.missed, total.mustHit, total.offClosedForm, total.fallbackHits);
  return total;
}

TEST(Watertight, SlopedPlaneNoRayMissesAndDepthMatchesClosedForm) {
  const fs::path dir = makeTempDir("plane");
  const std::string sceneFile = writeSlopedPlane(dir);
  // Plain and robust-only Embree are traced for the record (issue 10 measured 654 and 32
  // misses over its own views); only the watertight default must not miss.
  checkSlopedPlane(sceneFile, kPlain);
  checkSlopedPlane(sceneFile, kRobustOnly);
  const Tally total = checkSlopedPlane(sceneFile, kWatertight);
  EXPECT_GT(total.mustHit, 500000);
  EXPECT_EQ(total.missed, 0);
  EXPECT_EQ(total.offClosedForm, 0);
  fs::remove_all(dir);
}

std::vector<View> roughViews(const Scene& scene) {
  std::vector<View> views;
  const double centre = 0.5 * (kRoughSide - 1);
  for (auto [w, h] : {std::pair{161, 121}, {101, 75}}) {
    for (const glm::dvec2& offset : {glm::dvec2(0, 0), {0.5, 0}, {0, 0.5}, {0.5, 0.5}}) {
      const double x = (centre + offset.x) * kRoughCell, y = (centre + offset.y) * kRoughCell;
      for (double above : {30.0, 80.0}) {
        for (double heading : {0.0, 90.0, 180.0, 270.0, 45.0}) {
          for (double pitch : {-60.0, -90.0}) {
            views.push_back(
                {w, h, {x, y, scene.terrainHeight(x, y) + 20.0 + above}, heading, pitch});
          }
        }
      }
    }
  }
  return views;
}

long long roughMisses(const std::string& sceneFile, const Mode& mode) {
  const Scene scene = Scene::load(sceneFile, mode.options);
  long long rays = 0, missed = 0, fallbackHits = 0;
  for (const View& view : roughViews(scene)) {
    // Every ray points down (pitch <= -60 deg, half the vertical field of view < 24 deg) from
    // at most 100 m above the highest point: it lands within 140 m, well inside the 1 km.
    const Frame frame = render(scene, cameraFor(view), {.depthOnly = true});
    long long viewMissed = 0;
    for (float depth : frame.depth) viewMissed += std::isfinite(depth) ? 0 : 1;
    if (viewMissed && mode.options.exactTerrainFallback)
      std::printf("  %s: %lld missed\n", describe(view).c_str(), viewMissed);
    rays += (long long)frame.depth.size();
    missed += viewMissed;
    fallbackHits += (long long)frame.fallback.hits;
  }
  std::printf("rough heightmap, %s: %lld of %lld rays missed, %lld found by the exact fallback\n",
              mode.name, missed, rays, fallbackHits);
  return missed;
}

TEST(Watertight, RoughHeightmapFromInsideItsExtentEveryRayHits) {
  const fs::path dir = makeTempDir("rough");
  const std::string sceneFile = writeRoughHeightmap(dir);
  roughMisses(sceneFile, kPlain);
  roughMisses(sceneFile, kRobustOnly);
  EXPECT_EQ(roughMisses(sceneFile, kWatertight), 0);
  fs::remove_all(dir);
}

// The float ray the renderer traces for pixel (i, j): float origin, float direction.
struct FloatRay {
  glm::dvec3 origin, direction;
};
FloatRay pixelRay(const Camera& camera, int i, int j) {
  const glm::dvec3 d = glm::dmat3(camera.worldFromCamera) * camera.directionAt(i + 0.5, j + 0.5);
  return {glm::dvec3(glm::vec3(camera.position())), glm::dvec3(glm::vec3(d))};
}

// Embree's float ray/triangle test is accurate to a few float ulps of the coordinates
// involved (origin, hit point, heights), not of t, and t is that error over the sine of the
// angle between ray and triangle: the bound is 4 ulps of the coordinates' size, expressed
// in t by dividing by |direction| and by that sine (the triangle's normal from the hit).
double floatPrecisionOfT(const FloatRay& ray, const TerrainHit& reference) {
  const double t = reference.t;
  const glm::vec3 n = glm::normalize(reference.normal), d = glm::normalize(ray.direction);
  const double sine = std::abs(glm::dot(n, d));
  const glm::dvec3 hit = ray.origin + t * ray.direction;
  const double size =
      std::max({std::abs(ray.origin.x), std::abs(ray.origin.y), std::abs(ray.origin.z),
                std::abs(hit.x), std::abs(hit.y), std::abs(hit.z)});
  return 4.0 * 0x1p-24 * size / glm::length(ray.direction) / sine;
}

struct Agreement {
  long long bothHit = 0, embreeOnly = 0, apart = 0;
  double worstRatio = 0;  // max |t_embree - t_reference| / floatPrecisionOfT
};

// Embree alone (robust mode, no fallback) against the reference tracer on every pixel.
void compareWithReference(const Scene& embreeOnly, const HeightfieldTracer& reference,
                          const View& view, Agreement& a) {
  const Camera camera = cameraFor(view);
  const Frame frame = render(embreeOnly, camera, {.depthOnly = true});
  for (int j = 0; j < view.height; ++j) {
    for (int i = 0; i < view.width; ++i) {
      const double embree = frame.depth[size_t(j) * view.width + i];
      if (!std::isfinite(embree)) continue;
      const FloatRay ray = pixelRay(camera, i, j);
      const TerrainHit hit = reference.intersect(ray.origin, ray.direction, 0.0, INFINITY);
      if (!hit.hit()) {
        ++a.embreeOnly;
        continue;
      }
      ++a.bothHit;
      const double ratio = std::abs(embree - hit.t) / floatPrecisionOfT(ray, hit);
      a.worstRatio = std::max(a.worstRatio, ratio);
      if (ratio > 1.0) ++a.apart;
    }
  }
}

void expectAgreement(const Agreement& a, const char* what) {
  std::printf(
      "%s: %lld rays both hit, worst |dt| = %.3f x its float precision, %lld apart, %lld hit "
      "by Embree only\n",
      what, a.bothHit, a.worstRatio, a.apart, a.embreeOnly);
  EXPECT_GT(a.bothHit, 100000) << what;
  EXPECT_EQ(a.apart, 0) << what;
  EXPECT_EQ(a.embreeOnly, 0) << what;
}

TEST(Watertight, ReferenceTracerAgreesWithEmbreeDepthWhereBothHit) {
  const fs::path dir = makeTempDir("reference");
  {
    const Scene plane = Scene::load(writeSlopedPlane(dir), kRobustOnly.options);
    const HeightfieldTracer reference(plane.heightfield());
    Agreement a;
    for (const View& view : slopedPlaneViews()) compareWithReference(plane, reference, view, a);
    expectAgreement(a, "sloped plane");
  }
  {
    const Scene rough = Scene::load(writeRoughHeightmap(dir), kRobustOnly.options);
    const HeightfieldTracer reference(rough.heightfield());
    Agreement a;
    for (const View& view : roughViews(rough)) compareWithReference(rough, reference, view, a);
    expectAgreement(a, "rough heightmap");
  }
  fs::remove_all(dir);
}

// The ridge: 41 x 41 vertices of 10 m, flat at 0 except column ix = 20 (x = 200 m), raised to
// 32 m. Segments cross the crest exactly through one of its vertices: in exact arithmetic they
// touch the terrain there (t = 0.5), so the terrain occludes them. Every coordinate is a small
// integer and every direction's components are in power-of-two ratios, so the float segment
// passes exactly through the vertex and Woop's shear (Sx, Sy) is exact too: the touch is
// decided exactly. (For other directions the shear's rounding, one ulp, decides a tangent
// touch either way: both answers are within float precision of the geometry.)
std::string writeRidge(const fs::path& dir) {
  constexpr int kSide = 41;
  std::vector<uint16_t> raw(size_t(kSide) * kSide, 0);
  for (int r = 0; r < kSide; ++r) raw[size_t(r) * kSide + 20] = 32;
  return writeHeightmapScene(dir, kSide, raw, 10.0, 1.0);
}

struct Segment {
  glm::dvec3 origin;
  glm::vec3 direction;
  bool occluded;  // in exact arithmetic
};

// Through every crest vertex from the west, down to the flat ground east of the ridge (ends
// on vertices, edges and diagonals); also 1 cm above (visible) and 1 cm below (occluded).
std::vector<Segment> ridgeSegments() {
  std::vector<Segment> segments;
  for (int iy = 13; iy <= 27; ++iy) {
    const glm::dvec3 crest(200.0, 10.0 * iy, 32.0);
    for (const glm::dvec2 east :
         {glm::dvec2(64, 0), {64, 32}, {64, -64}, {32, 16}, {64, 128}, {128, 64}}) {
      const glm::dvec3 end(crest.x + east.x, crest.y + east.y, 0.0);
      for (double lift : {0.0, 0.01, -0.01}) {
        // The origin mirrors the end through the crest (plus the lift): t = 0.5 at the crest.
        const glm::dvec3 origin = 2.0 * crest - end + glm::dvec3(0, 0, 2.0 * lift);
        segments.push_back({origin, glm::vec3(end - origin), lift <= 0.0});
      }
    }
  }
  return segments;
}

TEST(Watertight, SegmentsGrazingARidgeVertexClassifyLikeTheReferenceTracer) {
  const fs::path dir = makeTempDir("ridge");
  const std::string sceneFile = writeRidge(dir);
  constexpr double kRelTol = 1e-3;  // flow's OcclusionOptions default: hit before 1 - relTol
  const std::vector<Segment> segments = ridgeSegments();
  for (const Mode& mode : {kPlain, kRobustOnly, kWatertight}) {
    const Scene scene = Scene::load(sceneFile, mode.options);
    const HeightfieldTracer reference(scene.heightfield());
    long long mismatches = 0, referenceWrong = 0;
    uint64_t fallbackHits = 0;
    for (const Segment& s : segments) {
      const glm::dvec3 o(glm::vec3(s.origin));
      float t = 0;
      fallbackHits +=
          traceSegments(scene, o, std::span(&s.direction, 1), 0.0f, std::span(&t, 1)).hits;
      const TerrainHit ref = reference.intersect(o, glm::dvec3(s.direction), 0.0, 1.0);
      const bool refOccluded = ref.t < 1.0 - kRelTol;
      referenceWrong += refOccluded != s.occluded;
      mismatches += (double(t) < 1.0 - kRelTol) != refOccluded;
    }
    std::printf(
        "ridge vertices, %s: %lld of %zu segments classified unlike the reference "
        "(%lld by the reference unlike exact arithmetic), %llu found by the exact "
        "fallback\n",
        mode.name, mismatches, segments.size(), referenceWrong, (unsigned long long)fallbackHits);
    EXPECT_EQ(referenceWrong, 0);
    if (mode.options.exactTerrainFallback) {
      EXPECT_EQ(mismatches, 0);
    }
  }
  fs::remove_all(dir);
}

// The default scene (procedural hills, trees): nadir and -60 degree views 30-80 m above a grid
// vertex and an edge midpoint; every ray must hit the terrain or a tree.
TEST(Watertight, DefaultSceneNadirViewsAboveVerticesEveryRayHits) {
  const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  long long rays = 0, missed = 0;
  uint64_t fallbackHits = 0;
  for (const glm::dvec2 spot : {glm::dvec2(3000, 3000), {1204, 4800}, {2402, 1000}}) {
    for (double above : {30.0, 80.0}) {
      for (double heading : {0.0, 90.0, 180.0, 270.0, 45.0}) {
        for (double pitch : {-60.0, -90.0}) {
          const View view{161,
                          121,
                          {spot.x, spot.y, scene.terrainHeight(spot.x, spot.y) + above},
                          heading,
                          pitch};
          const Frame frame = render(scene, cameraFor(view), {.depthOnly = true});
          for (float depth : frame.depth) missed += std::isfinite(depth) ? 0 : 1;
          rays += (long long)frame.depth.size();
          fallbackHits += frame.fallback.hits;
        }
      }
    }
  }
  std::printf("default scene: %lld of %lld rays missed, %llu found by the exact fallback\n", missed,
              rays, (unsigned long long)fallbackHits);
  EXPECT_EQ(missed, 0);
}

TEST(Watertight, FallbackPixelsAreBitIdenticalForOneAndTwoThreads) {
  const fs::path dir = makeTempDir("threads");
  const Scene scene = Scene::load(writeRoughHeightmap(dir));
  uint64_t fallbackHits = 0;
  for (const View& view : roughViews(scene)) {
    Frame one, two;
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
      one = render(scene, cameraFor(view));
    }
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      two = render(scene, cameraFor(view));
    }
    ASSERT_EQ(one.depth, two.depth) << describe(view);
    ASSERT_EQ(one.rgb, two.rgb) << describe(view);
    ASSERT_EQ(one.fallback.hits, two.fallback.hits) << describe(view);
    fallbackHits += one.fallback.hits;
  }
  EXPECT_GT(fallbackHits, 0u);  // the fallback pixels were exercised, shading included
  fs::remove_all(dir);
}

}  // namespace
}  // namespace warpcheck
