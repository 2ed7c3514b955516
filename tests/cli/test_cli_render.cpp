// End-to-end tests of `warpcheck render` (docs/design.md §6, §8): a table of broken scene and
// camera files must each exit with code 2, name the file and the key on stderr and leave no output
// file; good renders produce frame EXRs that readFrameExr accepts.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

using test::RunResult;

class CliRenderTest : public test::ScratchDirTest {
 protected:
  CliRenderTest() : ScratchDirTest("test_cli_render") {}

  static std::string readText(const std::string& file) { return test::readText(file); }

  /// Runs `warpcheck <args>` (arguments already shell-quoted where needed).
  RunResult run(const std::string& args) const { return test::runWarpcheck(args, dir_); }

  /// Names of files in the test directory that an interrupted or failed render could have left:
  /// the outputs and any hidden temporary (".out.tmp-...").
  std::vector<std::string> leftoverOutputs() const {
    std::vector<std::string> found;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("out", 0) == 0 || name.rfind(".out", 0) == 0) found.push_back(name);
    }
    return found;
  }

  std::string renderArgs(const std::string& scene, const std::string& camera) const {
    return "render '" + scene + "' --camera '" + camera + "' --out '" + path("out.exr") +
           "' --preview '" + path("out.png") + "'";
  }
};

const char* kGoodCamera =
    R"({"width": 64, "height": 48, "hfov_deg": 60, "position_m": [3000, 3000, 285],
        "heading_deg": 0, "pitch_deg": -10, "roll_deg": 0})";

/// A small heightmap terrain over a 33 x 33 16-bit PNG (4 m cells), camera above its centre.
std::string heightmapScene(const std::string& file) {
  return R"({"name": "hm", "terrain": {"type": "heightmap", "file": ")" + file +
         R"(", "cell_m": 4, "height_offset_m": 10, "height_scale_m": 0.001}})";
}
const char* kHeightmapCamera =
    R"({"width": 32, "height": 24, "hfov_deg": 60, "position_m": [64, 64, 120],
        "heading_deg": 30, "pitch_deg": -60, "roll_deg": 0})";

struct BadCase {
  const char* name;
  std::string scene;   ///< scene JSON text ("" = scenes/hills.json)
  std::string camera;  ///< camera JSON text
  bool errorInScene;   ///< which file stderr must name
  const char* where;   ///< the JSON path stderr must name
};

/// The last non-empty line of `text`.
std::string lastLine(const std::string& text) {
  std::string trimmed = text;
  while (!trimmed.empty() && trimmed.back() == '\n') trimmed.pop_back();
  const size_t at = trimmed.rfind('\n');
  return at == std::string::npos ? trimmed : trimmed.substr(at + 1);
}

std::string cameraWith(const std::string& replaceFrom, const std::string& replaceTo) {
  std::string text = kGoodCamera;
  const size_t at = text.find(replaceFrom);
  EXPECT_NE(at, std::string::npos) << replaceFrom;
  return text.replace(at, replaceFrom.size(), replaceTo);
}

TEST_F(CliRenderTest, BrokenInputsExitTwoNameFileAndKeyAndLeaveNoOutput) {
  // A valid 16-bit heightmap and a corrupt one (a PNG signature followed by garbage).
  std::vector<uint16_t> heights(33 * 33);
  for (size_t k = 0; k < heights.size(); ++k) heights[k] = uint16_t(1000 + 37 * k);
  writeImage16(path("good_hm.png"), 33, 33, 1, heights.data());
  std::string corrupt = readText(path("good_hm.png"));
  corrupt.resize(corrupt.size() / 2);
  write("truncated_hm.png", corrupt);
  write("garbage_hm.png", std::string("\x89PNG\r\n\x1a\n", 8) + std::string(300, '\x5a'));

  const std::vector<BadCase> cases = {
      {"camera unknown key", "", cameraWith("\"roll_deg\"", "\"rol_deg\""), false, "/rol_deg"},
      {"camera wrong type", "", cameraWith("\"width\": 64", "\"width\": \"64\""), false, "/width"},
      {"camera hfov 0", "", cameraWith("\"hfov_deg\": 60", "\"hfov_deg\": 0"), false, "/hfov_deg"},
      {"camera hfov 180", "", cameraWith("\"hfov_deg\": 60", "\"hfov_deg\": 180"), false,
       "/hfov_deg"},
      {"camera width 0", "", cameraWith("\"width\": 64", "\"width\": 0"), false, "/width"},
      {"camera huge number", "", cameraWith("\"hfov_deg\": 60", "\"hfov_deg\": 1e400"), false, ""},
      {"camera not rigid", "",
       R"({"width": 64, "height": 48, "hfov_deg": 60, "world_from_camera":
           [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]})",
       false, "/world_from_camera"},
      {"scene unknown key",
       R"({"name": "x", "terrain": {"type": "procedural", "seed": 1, "size_m": [100, 100],
           "cell_m": 10, "amplitude_m": 0, "wavelength_m": 50, "octaves": 1, "sead": 2}})",
       kGoodCamera, true, "/terrain/sead"},
      {"scene wrong type",
       R"({"name": "x", "terrain": {"type": "procedural", "seed": 1, "size_m": [100, 100],
           "cell_m": "10", "amplitude_m": 0, "wavelength_m": 50, "octaves": 1}})",
       kGoodCamera, true, "/terrain/cell_m"},
      {"scene bad terrain type", R"({"name": "x", "terrain": {"type": "fractal"}})", kGoodCamera,
       true, "/terrain/type"},
      {"missing heightmap file", heightmapScene("no_such_heightmap.png"), kHeightmapCamera, true,
       "/terrain/file"},
      {"truncated heightmap", heightmapScene("truncated_hm.png"), kHeightmapCamera, true,
       "/terrain/file"},
      {"garbage heightmap", heightmapScene("garbage_hm.png"), kHeightmapCamera, true,
       "/terrain/file"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string scene = c.scene.empty()
                                  ? std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json"
                                  : write("scene.json", c.scene);
    const std::string camera = write("camera.json", c.camera);
    const RunResult r = run(renderArgs(scene, camera));
    EXPECT_EQ(r.exitCode, 2) << r.err;
    const std::string file = c.errorInScene ? scene : camera;
    // libpng prints its own diagnostics to stderr before warpcheck's message; warpcheck's is the
    // last line and exactly one line.
    const std::string line = lastLine(r.err);
    EXPECT_EQ(line.rfind("warpcheck: error: " + file + ": ", 0), 0u) << r.err;
    EXPECT_NE(line.find(std::string(": ") + c.where), std::string::npos) << r.err;
    EXPECT_TRUE(leftoverOutputs().empty()) << leftoverOutputs().front();
  }
}

TEST_F(CliRenderTest, UsageErrorsExitTwo) {
  const std::string camera = write("camera.json", kGoodCamera);
  const std::string hills = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json";
  struct Usage {
    const char* name;
    std::string args;
    const char* mention;
  };
  const std::vector<Usage> usages = {
      {"no subcommand", "", "subcommand"},
      {"unknown subcommand", "frobnicate", "subcommand"},
      {"unknown flag", renderArgs(hills, camera) + " --bogus", "--bogus"},
      {"missing --camera", "render '" + hills + "' --out '" + path("out.exr") + "'", "--camera"},
      {"missing scene", "render --camera '" + camera + "' --out '" + path("out.exr") + "'",
       "scene"},
      {"bad --threads", "--threads -3 " + renderArgs(hills, camera), "--threads"},
      {"output directory missing",
       "render '" + hills + "' --camera '" + camera + "' --out '" + path("nodir/out.exr") + "'",
       "--out"},
      {"output not .exr",
       "render '" + hills + "' --camera '" + camera + "' --out '" + path("out.png") + "'", "--out"},
      {"preview not .png",
       "render '" + hills + "' --camera '" + camera + "' --out '" + path("out.exr") +
           "' --preview '" + path("out.jpg") + "'",
       "--preview"},
      {"missing camera file",
       "render '" + hills + "' --camera '" + path("none.json") + "' --out '" + path("out.exr") +
           "'",
       "none.json"},
      {"missing scene file",
       "render '" + path("none_scene.json") + "' --camera '" + camera + "' --out '" +
           path("out.exr") + "'",
       "none_scene.json"},
  };
  for (const Usage& u : usages) {
    SCOPED_TRACE(u.name);
    const RunResult r = run(u.args);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.err.rfind("warpcheck: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(u.mention), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_TRUE(leftoverOutputs().empty());
  }
}

TEST_F(CliRenderTest, HelpAndVersionExitZero) {
  const RunResult help = run("render --help");
  EXPECT_EQ(help.exitCode, 0);
  EXPECT_NE(help.out.find("--depth-only"), std::string::npos) << help.out;
  const RunResult top = run("--help");
  EXPECT_EQ(top.exitCode, 0);
  EXPECT_NE(top.out.find("--threads INT:INT in [0 - 4096]=0"), std::string::npos)
      << "defaults shown: " << top.out;
  const RunResult version = run("--version");
  EXPECT_EQ(version.exitCode, 0);
  EXPECT_NE(version.out.find(WARPCHECK_VERSION), std::string::npos);
}

TEST_F(CliRenderTest, RendersHillsToAReadableFrameExr) {
  const std::string camera = write("camera.json", kGoodCamera);
  const RunResult r =
      run(renderArgs(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json", camera));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find(path("out.exr")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(path("out.png")), std::string::npos) << r.out;
  EXPECT_EQ(leftoverOutputs().size(), 2u);  // the two outputs, no temporary files

  FrameMetadata meta;
  const Frame f = readFrameExr(path("out.exr"), &meta);
  EXPECT_EQ(f.width, 64);
  EXPECT_EQ(f.height, 48);
  EXPECT_EQ(f.rgb.size(), 3u * 64 * 48);
  EXPECT_EQ(f.normal.size(), 3u * 64 * 48);
  EXPECT_EQ(meta.sceneName, "hills");
  EXPECT_EQ(meta.sceneSeed, 20240601u);
  EXPECT_EQ(meta.camera.worldFromCamera[3][0], 3000.0);
  EXPECT_EQ(meta.camera.worldFromCamera[3][2], 285.0);
  // f = (W/2) / tan(30 deg), written and read as doubles.
  EXPECT_EQ(meta.camera.intrinsics.fx, 32.0 / std::tan(M_PI / 6));
  // Pitched 10 degrees down: the bottom row sees the ground, the top row the sky.
  EXPECT_TRUE(std::isfinite(f.depth[size_t(47) * 64 + 32]));
  EXPECT_TRUE(std::isinf(f.depth[32]));

  const ImageFloat preview = readImageFloat(path("out.png"));
  EXPECT_EQ(preview.width, 64);
  EXPECT_EQ(preview.height, 48);
  EXPECT_EQ(preview.channels, 3);
}

TEST_F(CliRenderTest, DepthOnlyRenderAndThreadCountGiveIdenticalDepth) {
  const std::string camera = write("camera.json", kGoodCamera);
  const std::string hills = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json";
  const std::string base = "render '" + hills + "' --camera '" + camera + "' --depth-only --out '";
  ASSERT_EQ(run("--threads 1 " + base + path("out1.exr") + "'").exitCode, 0);
  ASSERT_EQ(run(base + path("out2.exr") + "'").exitCode, 0);
  const Frame a = readFrameExr(path("out1.exr"));
  const Frame b = readFrameExr(path("out2.exr"));
  EXPECT_TRUE(a.rgb.empty());
  EXPECT_TRUE(a.normal.empty());
  EXPECT_EQ(a.depth, b.depth);  // bit-identical across thread counts (docs/design.md §8)
  EXPECT_EQ(a.geomId, b.geomId);
}

TEST_F(CliRenderTest, RendersAHeightmapScene) {
  std::vector<uint16_t> heights(33 * 33);
  for (int r = 0; r < 33; ++r)
    for (int c = 0; c < 33; ++c) heights[size_t(r) * 33 + c] = uint16_t(20000 + 300 * (c + r));
  writeImage16(path("hm.png"), 33, 33, 1, heights.data());
  const std::string scene = write("scene.json", heightmapScene("hm.png"));
  const std::string camera = write("camera.json", kHeightmapCamera);
  const RunResult r = run(renderArgs(scene, camera));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Frame f = readFrameExr(path("out.exr"));
  EXPECT_EQ(f.width, 32);
  // Looking 60 degrees down from 120 m over terrain at most 10 + 0.001 * 39200 = 49.2 m high,
  // the centre pixel hits the ground.
  EXPECT_TRUE(std::isfinite(f.depth[size_t(12) * 32 + 16]));
}

}  // namespace
}  // namespace warpcheck
