// End-to-end tests of moving objects (issue 23): `warpcheck dataset` over an OBJ cube driving
// across a flat terrain under a static camera writes the contract's channels (frame EXR mv.u/.v,
// flow EXR scene_flow.x/.y/.z and backward.u/.v/.mask), the cube's closed-form scene flow, the
// per-frame object poses in dataset.json, and refuses bad motion keys with exit 2 naming the
// scene file and JSON path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/exr_io.h>

#include "cli_runner.h"
#include "cube_obj.h"
#include "test_files.h"

namespace warpcheck {
namespace {

using test::RunResult;

using test::kCubeObj;

std::string sceneWithMotion(const std::string& motion) {
  return R"({"name": "moving-cube",
    "terrain": {"type": "procedural", "seed": 1, "size_m": [200, 200], "cell_m": 10,
                "amplitude_m": 0, "base_height_m": 0, "wavelength_m": 100, "octaves": 1},
    "objects": [{"name": "cube", "file": "cube.obj", "up_axis": "z",
                 "transform": {"translation_m": [100, 100, 5], "scale": 5},
                 "motion": )" + motion + "}]}";
}

// Straight down from 40 m, 10 fps, 3 frames, no motion of its own.
constexpr const char* kStaticPath = R"({"name": "still", "fps": 10, "frames": 3,
  "camera": {"width": 65, "height": 49, "hfov_deg": 60},
  "start": {"position_m": [100, 100, 40], "heading_deg": 0, "pitch_deg": -90, "roll_deg": 0},
  "ego_velocity": {}})";

class CliMovingObjectsTest : public test::ScratchDirTest {
 protected:
  CliMovingObjectsTest() : ScratchDirTest("test_cli_moving_objects") {}
  RunResult run(const std::string& args) const { return test::runWarpcheck(args, dir_, 300); }
  void SetUp() override {
    ScratchDirTest::SetUp();
    write("cube.obj", kCubeObj);
  }
};

TEST_F(CliMovingObjectsTest, DatasetCarriesMotionVectorsSceneFlowAndBackwardFlow) {
  const std::string scene = write("scene.json", sceneWithMotion(R"({"linear_m_s": [20, 0, 0]})"));
  const std::string pathFile = write("path.json", kStaticPath);
  const RunResult r =
      run("dataset '" + scene + "' '" + pathFile + "' --out '" + path("ds") + "' --refresh 2");
  ASSERT_EQ(r.exitCode, 0) << r.err;

  const Frame f0 = readFrameExr(path("ds/frames/000000.exr"));
  ASSERT_EQ(f0.mvU.size(), f0.pixelCount());
  EXPECT_TRUE(std::isnan(f0.mvU[0]) && std::isnan(f0.mvV[f0.pixelCount() - 1]));  // frame 0
  const Frame f1 = readFrameExr(path("ds/frames/000001.exr"));
  ASSERT_EQ(f1.mvU.size(), f1.pixelCount());

  const FlowExrContent pair = readFlowExr(path("ds/flow/000000-000001.exr"));
  ASSERT_EQ(pair.sceneFlowX.size(), pair.gt.pixelCount());
  ASSERT_EQ(pair.backward.mask.size(), pair.gt.pixelCount());
  size_t cube = 0;
  for (size_t k = 0; k < pair.gt.pixelCount(); ++k) {
    // mv of frame 1 = the backward flow of the pair (0, 1), bit for bit.
    ASSERT_TRUE(std::memcmp(&f1.mvU[k], &pair.backward.u[k], 4) == 0) << k;
    ASSERT_TRUE(std::memcmp(&f1.mvV[k], &pair.backward.v[k], 4) == 0) << k;
    if (pair.object[k] != 1) {
      ASSERT_EQ(pair.sceneFlowX[k], 0.0f) << k;  // the static ground does not move
      continue;
    }
    ++cube;
    // 20 m/s for 0.1 s east: seen straight down (heading 0: image x = east), scene flow
    // (2, 0, 0) m in world axes is (2, 0, 0) in the camera's (x right = east).
    EXPECT_NEAR(pair.sceneFlowX[k], 2.0, 1e-5);
    EXPECT_NEAR(pair.sceneFlowY[k], 0.0, 1e-5);
    EXPECT_NEAR(pair.sceneFlowZ[k], 0.0, 1e-5);
  }
  EXPECT_GT(cube, 50u);

  const nlohmann::json index = nlohmann::json::parse(test::readText(path("ds/dataset.json")));
  ASSERT_EQ(index["objects"].size(), 1u);
  EXPECT_EQ(index["objects"][0]["name"], "cube");
  EXPECT_EQ(index["objects"][0]["moves"], true);
  // Frame 2 at t = 0.2 s: the cube's origin at x = 104.
  const auto& pose = index["frames"][2]["objects"][0]["world_from_object"];
  EXPECT_NEAR(pose[0][3].get<double>(), 104.0, 1e-12);
  EXPECT_NEAR(pose[0][0].get<double>(), 5.0, 1e-12);  // scale 5
}

TEST_F(CliMovingObjectsTest, BadMotionIsExitTwoNamingTheSceneAndPath) {
  const std::string pathFile = write("path.json", kStaticPath);
  const struct {
    const char* motion;
    const char* where;
  } cases[] = {
      {R"({"keyframes": [{"time_s": 1}, {"time_s": 0.5}]})", "/objects/0/motion/keyframes/1/time_s"},
      {R"({"keyframes": [{"time_s": 0, "rotation_xyzw": [0, 0, 0, 3]}]})",
       "/objects/0/motion/keyframes/0/rotation_xyzw"},
      {R"({"linear_m_s": [1, 2]})", "/objects/0/motion/linear_m_s"},
      {R"({"angular_deg_s": [0, 0, "fast"]})", "/objects/0/motion/angular_deg_s"},
      {R"({"wobble": 1})", "/objects/0/motion"},
  };
  for (const auto& c : cases) {
    const std::string scene = write("bad.json", sceneWithMotion(c.motion));
    const RunResult r =
        run("dataset '" + scene + "' '" + pathFile + "' --out '" + path("bad-ds") + "'");
    EXPECT_EQ(r.exitCode, 2) << c.motion << "\n" << r.err;
    EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.where), std::string::npos) << c.motion << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(path("bad-ds"))) << "partial output for " << c.motion;
  }
}

}  // namespace
}  // namespace warpcheck
