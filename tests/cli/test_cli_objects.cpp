// End-to-end tests of scenes with objects (issue 22): `warpcheck render`, `dataset` and `run`
// on a scene of an OBJ cube with and without a terrain — depth and the `object` channel in
// closed form, the flow EXR's `object` channel, 3D camera paths without a terrain and the
// clear error for "altitude_agl_m" there — and every glTF2/OBJ sample of assimp's test
// models (Debian package assimp-testmodels) put into a scene either renders or is refused
// with exit code 2 and a message: none crashes (rc >= 128) or hangs (timeout).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/exr_io.h>

#include "cli_runner.h"
#include "cube_obj.h"
#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;
using test::RunResult;

using test::kCubeObj;

// The cube scaled 5 at (0, 0, 0), looked at from 20 m south: its south face (y = -5) is at
// depth 15 over the image centre.
constexpr const char* kCubeScene = R"({"name": "obj-cube", "objects": [
  {"name": "cube", "file": "cube.obj", "up_axis": "z", "transform": {"scale": 5}}]})";
constexpr const char* kCubeCamera = R"({"width": 32, "height": 24, "hfov_deg": 40,
  "position_m": [0, -20, 0], "heading_deg": 0, "pitch_deg": 0, "roll_deg": 0})";

class CliObjectsTest : public test::ScratchDirTest {
 protected:
  CliObjectsTest() : ScratchDirTest("test_cli_objects") {}
  RunResult run(const std::string& args, int timeoutS = 300) const {
    return test::runWarpcheck(args, dir_, timeoutS);
  }
  void SetUp() override {
    ScratchDirTest::SetUp();
    write("cube.obj", kCubeObj);
  }
};

TEST_F(CliObjectsTest, RenderObjCubeWithoutTerrain) {
  const std::string scene = write("scene.json", kCubeScene);
  const std::string camera = write("camera.json", kCubeCamera);
  for (const std::string flags : {"", " --depth-only"}) {
    const RunResult r = run("render '" + scene + "' --camera '" + camera + "' --out '" +
                            path("out.exr") + "'" + flags);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const Frame f = readFrameExr(path("out.exr"));
    ASSERT_EQ(f.object.size(), 32u * 24u);
    const size_t centre = 12 * 32 + 16;
    EXPECT_NEAR(f.depth[centre], 15.0, 15.0 * 1e-5);
    EXPECT_EQ(f.object[centre], 1u);
    EXPECT_EQ(f.object[0], 0xFFFFFFFFu);  // corner: sky (the cube spans +-14 deg of +-20)
    EXPECT_TRUE(std::isinf(f.depth[0]));
  }
}

// On a flat terrain at z = 0 the cube (resting on it) is object 1, the ground 0, the sky
// 0xFFFFFFFF; the ground's depth is the ray/plane closed form.
TEST_F(CliObjectsTest, RenderObjCubeOnFlatTerrain) {
  const std::string scene = write("scene.json", R"({"name": "cube-on-flat",
    "terrain": {"type": "procedural", "seed": 1, "size_m": [200, 200], "cell_m": 10,
                "amplitude_m": 0, "base_height_m": 0, "wavelength_m": 100, "octaves": 1},
    "objects": [{"name": "cube", "file": "cube.obj", "up_axis": "z",
                 "transform": {"translation_m": [100, 100, 5], "scale": 5}}]})");
  const std::string camera = write("camera.json", R"({"width": 64, "height": 48, "hfov_deg": 60,
    "position_m": [100, 70, 8], "heading_deg": 0, "pitch_deg": -5, "roll_deg": 0})");
  const RunResult r =
      run("render '" + scene + "' --camera '" + camera + "' --out '" + path("out.exr") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  FrameMetadata meta;
  const Frame f = readFrameExr(path("out.exr"), &meta);
  size_t counts[3] = {0, 0, 0};
  const glm::dmat3 rot(meta.camera.worldFromCamera);
  for (int j = 0; j < f.height; ++j) {
    for (int i = 0; i < f.width; ++i) {
      const size_t k = size_t(j) * f.width + i;
      const uint32_t o = f.object[k];
      ASSERT_TRUE(o == 0u || o == 1u || o == 0xFFFFFFFFu) << o;
      counts[o == 0xFFFFFFFFu ? 2 : o]++;
      if (o != 0u) continue;
      const glm::dvec3 d = rot * meta.camera.directionAt(i + 0.5, j + 0.5);
      EXPECT_NEAR(f.depth[k], -8.0 / d.z, 1e-4 * (-8.0 / d.z)) << i << "," << j;
    }
  }
  EXPECT_GT(counts[0], 100u);
  EXPECT_GT(counts[1], 100u);
  EXPECT_GT(counts[2], 100u);
}

// `dataset` over the cube without a terrain: a 3D path works, frames and flows carry
// `object`; the same path with "altitude_agl_m" is refused, saying why.
TEST_F(CliObjectsTest, DatasetWithoutTerrain) {
  const std::string scene = write("scene.json", kCubeScene);
  const std::string good = write("path.json", R"({"name": "sideways", "fps": 30, "frames": 3,
    "camera": {"width": 32, "height": 24, "hfov_deg": 40},
    "start": {"position_m": [0, -20, 0], "heading_deg": 0, "pitch_deg": 0, "roll_deg": 0},
    "ego_velocity": {"tx_kmh": 36}})");
  RunResult r = run("dataset '" + scene + "' '" + good + "' --out '" + path("ds") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Frame f = readFrameExr(path("ds/frames/000000.exr"));
  EXPECT_EQ(f.object[12 * 32 + 16], 1u);
  const FlowExrContent flow = readFlowExr(path("ds/flow/000000-000001.exr"));
  ASSERT_EQ(flow.object.size(), f.object.size());
  EXPECT_EQ(flow.object, f.object);  // the base pixel's object

  const std::string agl = write("agl.json", R"({"name": "agl", "fps": 30, "frames": 3,
    "camera": {"width": 32, "height": 24, "hfov_deg": 40},
    "start": {"position_m": [0, -20], "altitude_agl_m": 10, "heading_deg": 0},
    "ego_velocity": {"tx_kmh": 36}})");
  r = run("dataset '" + scene + "' '" + agl + "' --out '" + path("ds2") + "'");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("agl.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("altitude_agl_m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no terrain"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("ds2/dataset.json")));
}

// A dataset is self-contained for meshes too: an OBJ with its .mtl and a texture in a
// subfolder is copied with its layout into DATASET/scene/objects/0/, and the copied scene
// renders the same frame after the originals are gone.
TEST_F(CliObjectsTest, DatasetCopiesMeshCompanionsAndTextures) {
  fs::create_directories(path("assets/tex"));
  std::string obj = "mtllib cube.mtl\nusemtl painted\n";
  obj += std::string(kCubeObj).substr(std::string(kCubeObj).find('v'));
  write("assets/cube.obj", obj);
  write("assets/cube.mtl", "newmtl painted\nKd 1 1 1\nmap_Kd tex/paint.png\n");
  const unsigned char texels[4 * 3] = {200, 30, 30, 30, 200, 30, 30, 30, 200, 200, 200, 30};
  {
    auto out = OIIO::ImageOutput::create(path("assets/tex/paint.png"));
    ASSERT_TRUE(out && out->open(path("assets/tex/paint.png"), OIIO::ImageSpec(2, 2, 3, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, texels));
    out->close();
  }
  const std::string scene = write("scene.json", R"({"name": "painted", "objects": [
    {"name": "cube", "file": "assets/cube.obj", "up_axis": "z", "transform": {"scale": 5}}]})");
  const std::string pathFile = write("path.json", R"({"name": "still", "fps": 30, "frames": 2,
    "camera": {"width": 32, "height": 24, "hfov_deg": 40},
    "start": {"position_m": [0, -20, 0], "heading_deg": 0, "pitch_deg": 0, "roll_deg": 0},
    "ego_velocity": {"tx_kmh": 3.6}})");
  RunResult r = run("dataset '" + scene + "' '" + pathFile + "' --out '" + path("ds") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (const char* copied : {"cube.obj", "cube.mtl", "tex/paint.png"})
    EXPECT_TRUE(fs::exists(path("ds/scene/objects/0/") + copied)) << copied;
  fs::remove_all(path("assets"));
  const std::string camera = write("camera.json", kCubeCamera);
  r = run("render '" + path("ds/scene/scene.json") + "' --camera '" + camera + "' --out '" +
          path("copy.exr") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Frame copy = readFrameExr(path("copy.exr"));
  const Frame original = readFrameExr(path("ds/frames/000000.exr"));
  // The same camera as frame 0 and the same (copied) texture: the same colours bit for bit.
  ASSERT_EQ(copy.rgb.size(), original.rgb.size());
  EXPECT_EQ(copy.rgb, original.rgb);
  EXPECT_EQ(copy.object, original.object);
}

// `run` (an experiment: ground truth with occlusion, every model, metrics, report) on the
// cube without a terrain.
TEST_F(CliObjectsTest, RunExperimentWithoutTerrain) {
  write("scene.json", kCubeScene);
  write("path.json", R"({"name": "sideways", "fps": 30, "frames": 5,
    "camera": {"width": 32, "height": 24, "hfov_deg": 40},
    "start": {"position_m": [0, -20, 0], "heading_deg": 0, "pitch_deg": 0, "roll_deg": 0},
    "ego_velocity": {"tx_kmh": 36, "rz_deg_s": 10}})");
  const std::string experiment = write("exp.json", R"({"name": "cube-run", "scene": "scene.json",
    "occlusion": true, "sequences": [{"name": "side", "path": "path.json",
    "refresh": {"policy": "open", "interval": 4}}]})");
  const RunResult r = run("run '" + experiment + "' --out '" + path("out") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(fs::exists(path("out/results.json")));
  EXPECT_TRUE(fs::exists(path("out/frames.csv")));
}

// Every glTF2 and OBJ sample (and the deliberately broken files in "invalid") as the one
// object of a scene without terrain: exit 0, or exit 2 with a message naming the scene file
// and the object's JSON path — never a crash or a hang (60 s each).
TEST_F(CliObjectsTest, EveryAssimpSampleRendersOrIsRefusedCleanly) {
  const fs::path root = "/usr/share/assimp/models";
  if (!fs::is_directory(root)) GTEST_SKIP() << "assimp-testmodels not installed";
  std::vector<fs::path> files;
  for (const char* dir : {"glTF2", "OBJ", "invalid"}) {
    if (!fs::is_directory(root / dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root / dir)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file() && (ext == ".gltf" || ext == ".glb" || ext == ".obj"))
        files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  ASSERT_GT(files.size(), 30u);
  const std::string camera = write("camera.json", R"({"width": 32, "height": 24,
    "hfov_deg": 60, "position_m": [0, -10, 2], "heading_deg": 0, "pitch_deg": -5,
    "roll_deg": 0})");
  int rendered = 0, refused = 0;
  for (const fs::path& file : files) {
    const std::string scene = write("scene.json", R"({"name": "sample", "objects": [
      {"name": "m", "file": ")" + file.string() + R"(", "up_axis": "y"}]})");
    const RunResult r = run("render '" + scene + "' --camera '" + camera + "' --out '" +
                                path("out.exr") + "' --depth-only",
                            60);
    EXPECT_TRUE(r.exitCode == 0 || r.exitCode == 2)
        << file << ": exit " << r.exitCode << (r.exitCode == 124 ? " (hang)" : "") << "\n"
        << r.err;
    if (r.exitCode == 2) {
      ++refused;
      EXPECT_NE(r.err.find("warpcheck: error: "), std::string::npos) << file << ": " << r.err;
      EXPECT_NE(r.err.find("/objects/0"), std::string::npos) << file << ": " << r.err;
      EXPECT_FALSE(fs::exists(path("out.exr"))) << file << ": output left after exit 2";
    } else if (r.exitCode == 0) {
      ++rendered;
      fs::remove(path("out.exr"));
    }
  }
  RecordProperty("samples", int(files.size()));
  RecordProperty("rendered", rendered);
  RecordProperty("refused", refused);
  EXPECT_GT(rendered, 20);
}

}  // namespace
}  // namespace warpcheck
