// Watertight ground truth (issue 10): no ray through a grid edge, a vertex or a cell diagonal
// may miss the terrain. Cameras placed the way people place them — on grid lines, above
// vertices and edge midpoints, looking along the grid axes or straight down, with odd image
// sizes so that a pixel column lies exactly on the heading — on a sloped plane (closed-form
// depth) and on a rough heightmap seen from inside its extent (every ray must hit).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "camera.h"
#include "frame.h"
#include "heightfield.h"
#include "heightfield_tracer.h"
#include "renderer.h"
#include "scene.h"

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

}  // namespace
}  // namespace warpcheck
