// Camera conventions (docs/design.md §2): OpenCV axes, heading/pitch/roll, intrinsics from FOV or
// focal, and strict parsing of camera JSON.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace warpcheck {
namespace {

/// Rotations built from sin/cos of degrees carry ~1e-16 rounding per entry.
constexpr double kAxisTol = 1e-12;
/// project(unproject(p)) divides and multiplies by Z and f: a few ulps of the pixel coordinate.
constexpr double kRoundTripTolPx = 1e-9;

glm::dvec3 worldAxis(const glm::dmat4& worldFromCamera, int cameraAxis) {
  return glm::dvec3(worldFromCamera[cameraAxis]);  // column k = image of camera axis k
}

void expectVecNear(const glm::dvec3& a, const glm::dvec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

Camera cameraFromJson(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  JsonObject o(j, "cam.json");
  return parseCamera(o);
}

InputError cameraError(const std::string& text) {
  try {
    cameraFromJson(text);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return InputError("", "", "");
}

TEST(Camera, ProjectUnprojectRoundTrip) {
  Camera cam;
  cam.intrinsics = Intrinsics::fromHfov(320, 240, 60.0);
  cam.intrinsics.cx = 161.25;
  cam.intrinsics.cy = 118.5;
  for (double u : {0.5, 10.5, 160.5, 319.5}) {
    for (double v : {0.5, 77.5, 239.5}) {
      for (double z : {0.1, 1.0, 37.25, 5000.0}) {
        const glm::dvec3 p = cam.unproject({u, v}, z);
        EXPECT_DOUBLE_EQ(p.z, z);  // depth is camera-space z, not ray length
        const glm::dvec2 uv = cam.project(p);
        EXPECT_NEAR(uv.x, u, kRoundTripTolPx);
        EXPECT_NEAR(uv.y, v, kRoundTripTolPx);
      }
    }
  }
}

TEST(Camera, PrincipalPointProjectsOnAxis) {
  Camera cam;
  cam.intrinsics = Intrinsics::fromFocal(64, 48, 100.0);
  EXPECT_EQ(cam.intrinsics.cx, 32.0);
  EXPECT_EQ(cam.intrinsics.cy, 24.0);
  const glm::dvec2 uv = cam.project({0.0, 0.0, 7.0});
  EXPECT_EQ(uv.x, 32.0);
  EXPECT_EQ(uv.y, 24.0);
  // x right, y down: a point right of and below the axis lands right of and below the centre.
  const glm::dvec2 q = cam.project({1.0, 2.0, 10.0});
  EXPECT_DOUBLE_EQ(q.x, 32.0 + 10.0);
  EXPECT_DOUBLE_EQ(q.y, 24.0 + 20.0);
}

TEST(Camera, FocalFromHorizontalFov) {
  // f = (W / 2) / tan(hfov / 2): 90 degrees gives f = W / 2.
  EXPECT_NEAR(Intrinsics::fromHfov(320, 240, 90.0).fx, 160.0, 1e-12);
  EXPECT_NEAR(Intrinsics::fromHfov(320, 240, 60.0).fx, 160.0 / std::tan(M_PI / 6), 1e-12);
  EXPECT_EQ(Intrinsics::fromHfov(320, 240, 60.0).fy, Intrinsics::fromHfov(320, 240, 60.0).fx);
}

TEST(Camera, HeadingZeroLooksNorthLevel) {
  const glm::dmat4 pose = poseFromHeadingPitchRoll({1, 2, 3}, 0, 0, 0);
  expectVecNear(worldAxis(pose, 2), {0, 1, 0}, kAxisTol);   // forward = north (+y)
  expectVecNear(worldAxis(pose, 0), {1, 0, 0}, kAxisTol);   // right = east
  expectVecNear(worldAxis(pose, 1), {0, 0, -1}, kAxisTol);  // image down = world down
  expectVecNear(glm::dvec3(pose[3]), {1, 2, 3}, 0.0);
}

TEST(Camera, HeadingNinetyLooksEast) {
  // Heading is clockwise seen from above: 90 degrees turns from north to east.
  const glm::dmat4 pose = poseFromHeadingPitchRoll({0, 0, 0}, 90, 0, 0);
  expectVecNear(worldAxis(pose, 2), {1, 0, 0}, kAxisTol);
  expectVecNear(worldAxis(pose, 0), {0, -1, 0}, kAxisTol);  // right = south
  const glm::dmat4 west = poseFromHeadingPitchRoll({0, 0, 0}, -90, 0, 0);
  expectVecNear(worldAxis(west, 2), {-1, 0, 0}, kAxisTol);
}

TEST(Camera, PitchMinusNinetyLooksStraightDown) {
  const glm::dmat4 pose = poseFromHeadingPitchRoll({0, 0, 100}, 0, -90, 0);
  expectVecNear(worldAxis(pose, 2), {0, 0, -1}, kAxisTol);
  // The top of the image (camera -y) then points north, the heading direction.
  expectVecNear(-worldAxis(pose, 1), {0, 1, 0}, kAxisTol);
  const glm::dmat4 up = poseFromHeadingPitchRoll({0, 0, 0}, 0, 30, 0);
  expectVecNear(worldAxis(up, 2), {0, std::cos(M_PI / 6), std::sin(M_PI / 6)}, kAxisTol);
}

TEST(Camera, RollRightSideDownSendsCameraXDown) {
  const double roll = 30.0;
  const glm::dmat4 pose = poseFromHeadingPitchRoll({0, 0, 0}, 0, 0, roll);
  const glm::dvec3 x = worldAxis(pose, 0);
  EXPECT_NEAR(x.z, -std::sin(glm::radians(roll)), kAxisTol);  // towards -z
  EXPECT_NEAR(x.x, std::cos(glm::radians(roll)), kAxisTol);
  expectVecNear(worldAxis(pose, 2), {0, 1, 0}, kAxisTol);  // roll keeps the view direction
}

TEST(Camera, PoseIsRigid) {
  const glm::dmat4 pose = poseFromHeadingPitchRoll({5, 6, 7}, 37, -21, 13);
  const glm::dmat3 r(pose);
  const glm::dmat3 e = glm::transpose(r) * r;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(e[c][k], c == k ? 1.0 : 0.0, kAxisTol);
  EXPECT_NEAR(glm::determinant(r), 1.0, kAxisTol);
}

TEST(Camera, ParseHeadingPitchRollForm) {
  const Camera cam = cameraFromJson(
      R"({"width": 320, "height": 240, "hfov_deg": 60, "position_m": [10, 20, 30],
          "heading_deg": 90, "pitch_deg": -10, "roll_deg": 0})");
  EXPECT_EQ(cam.intrinsics.width, 320);
  EXPECT_EQ(cam.intrinsics.height, 240);
  EXPECT_NEAR(cam.intrinsics.fx, 160.0 / std::tan(M_PI / 6), 1e-12);
  expectVecNear(cam.position(), {10, 20, 30}, 0.0);
  const glm::dmat4 expected = poseFromHeadingPitchRoll({10, 20, 30}, 90, -10, 0);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_EQ(cam.worldFromCamera[c][r], expected[c][r]);
}

TEST(Camera, ParseWorldFromCameraRows) {
  // Rows of the heading-90 pose (forward = east) with translation in the last column.
  const Camera cam = cameraFromJson(
      R"({"width": 64, "height": 48, "focal_px": 50, "principal_point_px": [31.5, 24.25],
          "world_from_camera": [[0, 0, 1, 100], [-1, 0, 0, 200], [0, -1, 0, 300], [0, 0, 0, 1]]})");
  EXPECT_EQ(cam.intrinsics.fx, 50.0);
  EXPECT_EQ(cam.intrinsics.cx, 31.5);
  EXPECT_EQ(cam.intrinsics.cy, 24.25);
  expectVecNear(cam.position(), {100, 200, 300}, 0.0);
  expectVecNear(worldAxis(cam.worldFromCamera, 2), {1, 0, 0}, 0.0);
  expectVecNear(worldAxis(cam.worldFromCamera, 0), {0, -1, 0}, 0.0);
  const glm::dmat4 expected = poseFromHeadingPitchRoll({100, 200, 300}, 90, 0, 0);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(cam.worldFromCamera[c][r], expected[c][r], kAxisTol);
}

TEST(Camera, NonRotationMatricesAreRejected) {
  const char* base = R"({"width": 64, "height": 48, "focal_px": 50, "world_from_camera": )";
  for (const char* rows : {
           "[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",    // scale
           "[[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",   // reflection
           "[[1, 0.1, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",  // shear
           "[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]",    // projective row
       }) {
    const InputError e = cameraError(std::string(base) + rows + "}");
    EXPECT_EQ(e.where(), "/world_from_camera") << rows;
    EXPECT_EQ(e.file(), "cam.json");
  }
  EXPECT_EQ(cameraError(std::string(base) + "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]}").where(),
            "/world_from_camera");
  EXPECT_EQ(cameraError(std::string(base) +
                        R"([[1, 0, 0, 0], [0, 1, 0, "x"], [0, 0, 1, 0], [0, 0, 0, 1]]})")
                .where(),
            "/world_from_camera/1/3");
}

TEST(Camera, IntrinsicsRules) {
  EXPECT_EQ(
      cameraError(R"({"width": 64, "height": 48, "hfov_deg": 0, "position_m": [0, 0, 0]})").where(),
      "/hfov_deg");
  EXPECT_EQ(cameraError(R"({"width": 64, "height": 48, "hfov_deg": 180, "position_m": [0, 0, 0]})")
                .where(),
            "/hfov_deg");
  EXPECT_EQ(
      cameraError(R"({"width": 0, "height": 48, "hfov_deg": 60, "position_m": [0, 0, 0]})").where(),
      "/width");
  EXPECT_EQ(
      cameraError(R"({"width": 16385, "height": 48, "hfov_deg": 60, "position_m": [0, 0, 0]})")
          .where(),
      "/width");
  EXPECT_EQ(cameraError(R"({"width": 16384, "height": 16384, "hfov_deg": 60,
                            "position_m": [0, 0, 0]})")
                .where(),
            "/height");  // above the pixel cap
  EXPECT_EQ(cameraError(R"({"width": 64, "height": 48, "hfov_deg": 60, "focal_px": 50,
                            "position_m": [0, 0, 0]})")
                .where(),
            "/hfov_deg");  // exactly one of hfov_deg / focal_px
  // Inside (0°, 180°), but the half-angle rounds to 0: an infinite focal length (found by
  // tests/fuzz/fuzz_camera_path).
  const InputError tiny =
      cameraError(R"({"width": 64, "height": 48, "hfov_deg": 1e-320, "position_m": [0, 0, 0]})");
  EXPECT_EQ(tiny.where(), "/hfov_deg");
  EXPECT_NE(std::string(tiny.what()).find("finite"), std::string::npos) << tiny.what();
  EXPECT_EQ(cameraError(R"({"width": 64, "height": 48, "focal_px": -5, "position_m": [0, 0, 0]})")
                .where(),
            "/focal_px");
  EXPECT_EQ(cameraError(R"({"width": 64, "height": 48, "focal_px": 50,
                            "principal_point_px": [65, 10], "position_m": [0, 0, 0]})")
                .where(),
            "/principal_point_px");
}

TEST(Camera, PoseRulesAndUnknownKeys) {
  EXPECT_EQ(cameraError(R"({"width": 64, "height": 48, "hfov_deg": 60, "position_m": [0, 0, 0],
                            "pitch_deg": 91})")
                .where(),
            "/pitch_deg");
  EXPECT_EQ(
      cameraError(R"({"width": 64, "height": 48, "hfov_deg": 60, "position_m": [0, 0]})").where(),
      "/position_m");
  EXPECT_EQ(cameraError(R"({"width": 64, "height": 48, "hfov_deg": 60})").where(), "/position_m");
  const InputError e = cameraError(
      R"({"width": 64, "height": 48, "hfov_deg": 60, "position_m": [0, 0, 0], "yaw_deg": 3})");
  EXPECT_EQ(e.where(), "/yaw_deg");
  EXPECT_EQ(e.whatPart(), "unknown key");
}

}  // namespace
}  // namespace warpcheck

namespace warpcheck {
namespace {

TEST(Camera, FieldOfViewIsWithinZeroTo179Degrees) {
  // docs/input-checks.md: focal_px 1e-20 (a 180° view) hit an Embree assertion.
  const InputError tiny =
      cameraError(R"({"width": 64, "height": 48, "focal_px": 1e-20, "position_m": [0, 0, 0]})");
  EXPECT_EQ(tiny.where(), "/focal_px");
  EXPECT_NE(tiny.whatPart().find("outside (0°, 179°]"), std::string::npos) << tiny.whatPart();
  // The smallest accepted focal length gives exactly 179°.
  const double f = minFocalPx(64);
  EXPECT_NEAR(2 * glm::degrees(std::atan(32.0 / f)), kMaxHfovDeg, 1e-9);
  EXPECT_EQ(cameraFromJson(fmt::format(R"({{"width": 64, "height": 48, "focal_px": {},
                                           "position_m": [0, 0, 0]}})",
                                       f))
                .intrinsics.fx,
            f);
  EXPECT_EQ(
      cameraError(R"({"width": 64, "height": 48, "hfov_deg": 179.5, "position_m": [0, 0, 0]})")
          .where(),
      "/hfov_deg");
  EXPECT_EQ(
      cameraFromJson(R"({"width": 64, "height": 48, "hfov_deg": 179, "position_m": [0, 0, 0]})")
          .intrinsics.width,
      64);
}

TEST(Camera, PositionsAreWithinTheCoordinateCap) {
  EXPECT_EQ(cameraFromJson(R"({"width": 64, "height": 48, "hfov_deg": 60,
                               "position_m": [-1e7, 1e7, 0]})")
                .position(),
            glm::dvec3(-1e7, 1e7, 0));
  const InputError far =
      cameraError(R"({"width": 64, "height": 48, "hfov_deg": 60, "position_m": [0, 2e18, 0]})");
  EXPECT_EQ(far.where(), "/position_m");
  EXPECT_NE(far.whatPart().find("|y| = 2e+18 is above the cap of 1e+07 m"), std::string::npos)
      << far.whatPart();
  const InputError pose = cameraError(R"({"width": 64, "height": 48, "hfov_deg": 60,
      "world_from_camera": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 1e200], [0, 0, 0, 1]]})");
  EXPECT_EQ(pose.where(), "/world_from_camera");
  EXPECT_NE(pose.whatPart().find("|z| = 1e+200"), std::string::npos) << pose.whatPart();
}

}  // namespace
}  // namespace warpcheck
