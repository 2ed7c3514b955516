// Camera paths (flow/camera_path.h): exact SE(3) integration of body-frame ego-motion against
// closed forms, substep convergence, the ego-motion → point-motion signs, strict validation,
// and the shipped scenes/paths files over the default terrain.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {
namespace {

using nlohmann::json;

// Products of a few hundred rigid matrices: rounding of ~1e-16 per product, times positions
// of up to a few km.
constexpr double kPoseTol = 1e-9;
constexpr double kDeg = std::numbers::pi / 180.0;

double maxAbsDiff(const glm::dmat4& a, const glm::dmat4& b) {
  double worst = 0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) worst = std::max(worst, std::abs(a[c][r] - b[c][r]));
  return worst;
}

glm::dvec3 positionOf(const glm::dmat4& pose) { return glm::dvec3(pose[3]); }

/// A minimal ego-motion path at 3D position [0, 0, 100] (no terrain needed).
json basePath() {
  return json{{"fps", 25},
              {"frames", 51},
              {"camera", {{"width", 64}, {"height", 48}, {"hfov_deg", 60}}},
              {"start", {{"position_m", {0, 0, 100}}, {"heading_deg", 30}, {"pitch_deg", 0}}},
              {"ego_velocity", {{"tz_m_s", 10}}}};
}

CameraPath parse(const json& j) { return parseCameraPath(j, "test_path.json", nullptr); }

TEST(CameraPath, ForwardFlightMovesAlongHeading) {
  const CameraPath path = parse(basePath());
  ASSERT_EQ(path.frames, 51);
  ASSERT_EQ(path.worldFromCamera.size(), 51u);
  EXPECT_EQ(path.name, "test_path");
  EXPECT_EQ(path.intrinsics.width, 64);
  // 10 m/s for 2 s along heading 30° (clockwise from north): 20 m towards (sin 30°, cos 30°).
  const glm::dvec3 expected = glm::dvec3(0, 0, 100) + 20.0 * glm::dvec3(0.5, std::sqrt(0.75), 0);
  const glm::dvec3 got = positionOf(path.worldFromCamera.back());
  EXPECT_LT(glm::length(got - expected), kPoseTol);
  EXPECT_LT(maxAbsDiff(glm::dmat4(glm::dmat3(path.worldFromCamera.back())),
                       glm::dmat4(glm::dmat3(path.worldFromCamera.front()))),
            kPoseTol);
  EXPECT_DOUBLE_EQ(path.timeOf(50), 2.0);
  // Point motion between consecutive frames: static points come 0.4 m closer (Tz < 0).
  for (int k = 0; k + 1 < path.frames; ++k) {
    const Motion p = relativeMotion(path, k, k + 1);
    EXPECT_NEAR(p.tz(), -0.4, kPoseTol);
    EXPECT_NEAR(p.tx(), 0.0, kPoseTol);
    EXPECT_NEAR(glm::length(p.rotation()), 0.0, kPoseTol);
  }
}

TEST(CameraPath, BodyRotationsMatchHeadingPitchRoll) {
  // One second at 90°/s about each body axis equals changing heading, pitch or roll by 90°
  // (camera.h: rx > 0 pitches the nose up, ry > 0 yaws right, rz > 0 rolls right side down).
  const glm::dvec3 position(5, 6, 7);
  const std::array<std::tuple<const char*, double, double, double>, 3> cases{
      {{"rx_deg_s", 0, 40, 0}, {"ry_deg_s", 90, 0, 0}, {"rz_deg_s", 0, 0, 90}}};
  for (const auto& [key, dHeading, dPitch, dRoll] : cases) {
    json j = basePath();
    j["fps"] = 10;
    j["frames"] = 11;
    j["start"] = {{"position_m", {5, 6, 7}}, {"heading_deg", 0}, {"pitch_deg", 0}};
    const double rate = std::string(key) == "rx_deg_s" ? 40 : 90;  // keep pitch within ±90
    j["ego_velocity"] = {{key, rate}};
    const CameraPath path = parse(j);
    const glm::dmat4 expected = poseFromHeadingPitchRoll(position, dHeading, dPitch, dRoll);
    EXPECT_LT(maxAbsDiff(path.worldFromCamera.back(), expected), kPoseTol) << key;
  }
}

TEST(CameraPath, EgoMotionMapsToOppositePointMotion) {
  // Small motion: each ego DOF shows up in the same point-motion parameter with the opposite
  // sign (docs/design.md §3), to first order.
  const char* keys[6] = {"tx_m_s", "ty_m_s", "tz_m_s", "rx_rad_s", "ry_rad_s", "rz_rad_s"};
  for (int d = 0; d < 6; ++d) {
    json j = basePath();
    j["frames"] = 2;
    j["ego_velocity"] = {{keys[d], 0.25}};  // 0.01 per frame at 25 fps
    const Motion p = relativeMotion(parse(j), 0, 1);
    for (int e = 0; e < 6; ++e) {
      EXPECT_NEAR(p[e], e == d ? -0.01 : 0.0, 1e-12) << keys[d] << " → " << motionParameterName(e);
    }
  }
}

TEST(CameraPath, UnitVariantsAgree) {
  json a = basePath(), b = basePath();
  a["ego_velocity"] = {{"tx_kmh", 36}, {"ry_deg_s", 3}};
  b["ego_velocity"] = {{"tx_m_s", 10}, {"ry_rad_s", 3 * kDeg}};
  const CameraPath pa = parse(a), pb = parse(b);
  EXPECT_LT(maxAbsDiff(pa.worldFromCamera.back(), pb.worldFromCamera.back()), kPoseTol);
}

TEST(CameraPath, SubstepsAgreeForConstantTwist) {
  // exp(ξ)ⁿ = exp(nξ): substeps change nothing but rounding for a constant twist.
  json j = basePath();
  j["ego_velocity"] = {{"tx_kmh", 20},   {"ty_kmh", -10},  {"tz_kmh", 150},
                       {"rx_deg_s", 2},  {"ry_deg_s", 5},  {"rz_deg_s", -7}};
  const CameraPath one = parse(j);
  j["substeps"] = 10;
  const CameraPath ten = parse(j);
  EXPECT_EQ(ten.substeps, 10);
  for (size_t k = 0; k < one.worldFromCamera.size(); ++k) {
    EXPECT_LT(maxAbsDiff(one.worldFromCamera[k], ten.worldFromCamera[k]), kPoseTol) << k;
  }
}

TEST(CameraPath, TranslationRampIsExactWithMidpointTwist) {
  // Without rotation the midpoint rule integrates a linear velocity ramp exactly: distance
  // (v0 + v1)/2 · T, for any substep count.
  json j = basePath();
  j["start"]["heading_deg"] = 0;
  j["ego_velocity"] = {{"tz_m_s", {10, 30}}};
  for (int substeps : {1, 3}) {
    j["substeps"] = substeps;
    const CameraPath path = parse(j);
    for (int k : {10, 50}) {
      // v(t) = 10 + 20 t/2 for T = 2 s: s(t) = 10 t + 5 t².
      const double t = path.timeOf(k), s = 10 * t + 5 * t * t;
      EXPECT_NEAR(positionOf(path.worldFromCamera[size_t(k)]).y, s, kPoseTol) << k;
    }
  }
}

TEST(CameraPath, RampedTwistConvergesWithSubsteps) {
  // Ramps with rotation: the midpoint rule is second order, so the pose error against a fine
  // reference falls ~4x per doubling of substeps. Table 2's ramp (the full path) with a tight
  // turn makes the error visible.
  json j = basePath();
  j["frames"] = 61;
  j["ego_velocity"] = {{"tz_kmh", {100, 150}}, {"ty_kmh", {0, 40}}, {"ry_deg_s", 30}};
  j["ego_velocity"]["rz_deg_s"] = {10, -10};
  auto poseWith = [&](int substeps) {
    j["substeps"] = substeps;
    return parse(j).worldFromCamera.back();
  };
  const glm::dmat4 reference = poseWith(256);
  const double e1 = maxAbsDiff(poseWith(1), reference);
  const double e2 = maxAbsDiff(poseWith(2), reference);
  const double e10 = maxAbsDiff(poseWith(10), reference);
  std::printf("pose error vs 256 substeps: 1 substep %.3g, 2: %.3g, 10: %.3g\n", e1, e2, e10);
  EXPECT_NEAR(e1 / e2, 4.0, 0.2);
  // Stated tolerance (docs/flow-notes.md): 1 substep is within 1.5 mm of the converged pose
  // (measured 0.97 mm) after 2.4 s and 67 m of this deliberately aggressive path.
  EXPECT_LT(e1, 1.5e-3);
  EXPECT_LT(e10, e1 / 50);
}

TEST(CameraPath, ExplicitPosesRoundTripThroughAFile) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "warpcheck_test_camera_path";
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "explicit.json").string();
  json poses = json::array();
  std::vector<glm::dmat4> expected;
  for (int k = 0; k < 3; ++k) {
    const glm::dmat4 m = poseFromHeadingPitchRoll({k * 10.0, 2, 3}, 10.0 * k, -5, 1);
    expected.push_back(m);
    json rows = json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m[0][r], m[1][r], m[2][r], m[3][r]});
    poses.push_back(rows);
  }
  const json j = {{"fps", 30},
                  {"frames", 3},
                  {"description", "three explicit poses"},
                  {"camera", {{"width", 32}, {"height", 24}, {"focal_px", 20}}},
                  {"poses", poses}};
  std::ofstream(file) << j.dump(2);
  const CameraPath path = loadCameraPath(file, nullptr);
  EXPECT_EQ(path.file, file);
  EXPECT_EQ(path.description, "three explicit poses");
  EXPECT_FALSE(path.ego.has_value());
  ASSERT_EQ(path.worldFromCamera.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_LT(maxAbsDiff(path.worldFromCamera[k], expected[k]), 1e-15);
  }
  std::filesystem::remove_all(dir);
}

/// Expects an InputError naming the test file and exactly `where`.
void expectError(const json& j, const std::string& where, const TerrainHeightFn& h = nullptr) {
  try {
    parseCameraPath(j, "bad.json", h);
    ADD_FAILURE() << "no error for " << where;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.json");
    EXPECT_EQ(e.where(), where) << e.what();
  }
}

TEST(CameraPath, StrictValidation) {
  json j = basePath();
  j["speed"] = 3;
  expectError(j, "/speed");

  j = basePath();
  j["camera"]["fov"] = 60;
  expectError(j, "/camera/fov");

  j = basePath();
  j["start"]["yaw_deg"] = 1;
  expectError(j, "/start/yaw_deg");

  j = basePath();
  j["ego_velocity"]["vz_kmh"] = 1;
  expectError(j, "/ego_velocity/vz_kmh");

  j = basePath();
  j["ego_velocity"] = {{"tz_kmh", 100}, {"tz_m_s", 20}};
  expectError(j, "/ego_velocity/tz_m_s");

  j = basePath();
  j["ego_velocity"] = {{"rz_deg_s", {1, 2, 3}}};
  expectError(j, "/ego_velocity/rz_deg_s");

  j = basePath();
  j["ego_velocity"] = {{"rz_deg_s", {1, "2"}}};
  expectError(j, "/ego_velocity/rz_deg_s/1");

  j = basePath();
  j["fps"] = 0;
  expectError(j, "/fps");

  j = basePath();
  j["fps"] = "30";
  expectError(j, "/fps");

  j = basePath();
  j["frames"] = 0;
  expectError(j, "/frames");

  j = basePath();
  j["frames"] = 2.5;
  expectError(j, "/frames");

  j = basePath();
  j["substeps"] = 0;
  expectError(j, "/substeps");

  j = basePath();
  j["ego_velocity"] = {{"tz_kmh", 1e9}};
  expectError(j, "/ego_velocity/tz_kmh");

  j = basePath();
  j["start"]["position_m"] = {1, 2};
  expectError(j, "/start/altitude_agl_m");  // 2D position needs an altitude

  j["start"]["altitude_agl_m"] = 50;
  expectError(j, "/start/altitude_agl_m");  // ... and a terrain to resolve it

  j = basePath();
  j["start"]["altitude_agl_m"] = 50;
  expectError(j, "/start/altitude_agl_m");  // not with a 3D position

  j = basePath();
  j["start"]["pitch_deg"] = 95;
  expectError(j, "/start/pitch_deg");

  j = basePath();
  j.erase("ego_velocity");
  expectError(j, "/ego_velocity");

  const glm::dmat4 I(1.0);
  auto rows = [](const glm::dmat4& m) {
    json r = json::array();
    for (int i = 0; i < 4; ++i) r.push_back({m[0][i], m[1][i], m[2][i], m[3][i]});
    return r;
  };
  j = basePath();
  j.erase("start");
  j.erase("ego_velocity");
  j["frames"] = 3;
  j["poses"] = {rows(I), rows(I)};
  expectError(j, "/poses");  // count mismatch

  glm::dmat4 sheared(1.0);
  sheared[1][0] = 0.5;
  j["poses"] = {rows(I), rows(sheared), rows(I)};
  expectError(j, "/poses/1");  // not a rotation

  j["poses"] = {rows(I), rows(I), json::array({1, 2})};
  expectError(j, "/poses/2");

  j["poses"] = {rows(I), rows(I), rows(I)};
  j["start"] = basePath()["start"];
  expectError(j, "/start");  // poses and ego-motion are exclusive

  // Each value in range, but h = 1/(fps · substeps) so long that the integrated pose
  // overflows: a NaN rotation (θ² = inf in exp) and an infinite translation.
  j = basePath();
  j["fps"] = 1e-200;
  j["ego_velocity"] = {{"rx_rad_s", 1}};
  expectError(j, "/fps");
  j = basePath();
  j["fps"] = 1e-306;
  j["ego_velocity"] = {{"tz_m_s", 1000}};
  expectError(j, "/fps");

  // The message names file, path, value and rule.
  j = basePath();
  j["fps"] = -2;
  try {
    parseCameraPath(j, "bad.json", nullptr);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: /fps: -2 is outside (0, 1000]"),
              std::string::npos)
        << e.what();
  }
}

TEST(CameraPath, AltitudeAboveGroundUsesTerrain) {
  json j = basePath();
  j["start"]["position_m"] = {100, 200};
  j["start"]["altitude_agl_m"] = 60;
  const CameraPath path = parseCameraPath(j, "t.json", [](double x, double y) {
    return 0.01 * x + 0.1 * y;  // 21 m at (100, 200)
  });
  EXPECT_NEAR(positionOf(path.worldFromCamera[0]).z, 81.0, 1e-12);
}

// The shipped paths over the default scene: load, shape, clearance above the terrain and a
// view that is mostly terrain (rays marched over the heightfield, trees ignored).
TEST(CameraPath, ShippedPathsOverDefaultScene) {
  const std::string root = WARPCHECK_SOURCE_DIR;
  const SceneDesc scene = loadSceneDesc(root + "/scenes/hills.json");
  const Heightfield terrain = makeHeightfield(scene.terrain, scene.file);
  const TerrainHeightFn height = [&](double x, double y) { return terrain.heightAt(x, y); };
  constexpr double kMinClearanceM = 30;  // tallest trees are 24 m
  constexpr double kMinTerrainFraction = 0.5;
  for (const char* name : {"tx", "ty", "tz", "rx", "ry", "rz", "full"}) {
    const CameraPath path = loadCameraPath(root + "/scenes/paths/" + name + ".json", height);
    EXPECT_EQ(path.name, name);
    EXPECT_EQ(path.fps, 30.0);
    EXPECT_EQ(path.frames, std::string(name) == "full" ? 200 : 120);
    EXPECT_EQ(path.intrinsics.width, 320);
    EXPECT_NEAR(path.intrinsics.fx, 160.0 / std::tan(30 * kDeg), 1e-9);
    double clearance = 1e9;
    for (const glm::dmat4& pose : path.worldFromCamera) {
      const glm::dvec3 p = positionOf(pose);
      clearance = std::min(clearance, p.z - terrain.heightAt(p.x, p.y));
    }
    EXPECT_GT(clearance, kMinClearanceM) << name;
    for (int k : {0, path.frames - 1}) {
      const Camera cam = path.cameraAt(k);
      int hits = 0, rays = 0;
      for (int j = 0; j < 12; ++j) {
        for (int i = 0; i < 16; ++i, ++rays) {
          const glm::dvec3 d = glm::normalize(glm::dmat3(cam.worldFromCamera) *
                                              cam.directionAt((i + 0.5) * 20, (j + 0.5) * 20));
          for (double s = 1; s < 4000; s += 2.0) {
            const glm::dvec3 q = cam.position() + s * d;
            if (q.z < terrain.heightAt(q.x, q.y)) {
              ++hits;
              break;
            }
          }
        }
      }
      const double fraction = double(hits) / rays;
      EXPECT_GT(fraction, kMinTerrainFraction) << name << " frame " << k;
      EXPECT_LT(fraction, 1.0) << name << " frame " << k << " shows no sky";
      std::printf("%s: min clearance %.1f m; frame %d: terrain %.2f of view\n", name, clearance,
                  k, fraction);
    }
  }
}

TEST(CameraPath, FlightBeyondTheCoordinateCapIsRejectedNamingTheFrame) {
  // 1000 m/s for 1e4 s per frame (fps 1e-4): frame 1 is 1e7 m away, frame 2 beyond the cap.
  json j = basePath();
  j["fps"] = 1e-4;
  j["frames"] = 3;
  j["start"]["position_m"] = {0, 0, 0};
  j["start"]["heading_deg"] = 0;
  j["ego_velocity"] = {{"tz_m_s", 999.9999}};
  try {
    parse(j);
    FAIL() << "accepted a path beyond the coordinate cap";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "/ego_velocity");
    EXPECT_NE(e.whatPart().find("leaves the bounds at frame 2 (t = 20000 s)"), std::string::npos)
        << e.what();
  }
  j["frames"] = 2;
  EXPECT_EQ(parse(j).worldFromCamera.size(), 2u);
}

TEST(CameraPath, StartAndPosesBeyondTheCoordinateCapAreRejected) {
  json start = basePath();
  start["start"]["position_m"] = {0, 0, 1e30};
  EXPECT_THROW(parse(start), InputError);
  json poses = {{"fps", 25},
                {"frames", 1},
                {"camera", {{"width", 64}, {"height", 48}, {"hfov_deg", 60}}},
                {"poses", {{{1, 0, 0, 1e200}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}}};
  try {
    parse(poses);
    FAIL() << "accepted a pose at 1e200 m";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "/poses/0");
  }
}

}  // namespace
}  // namespace warpcheck
