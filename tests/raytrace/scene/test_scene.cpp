// Scene tests: the default scene, terrainHeight against the traced surface for every terrain
// geometry, heightmap orientation and raw integer values, seeds, and bad scene inputs.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include <warpcheck/raytrace/scene/forest.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kHills = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json";

fs::path makeTempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("warpcheck_test_scene_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path writeText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

template <typename T>
void writeImage(const fs::path& path, int width, int height, OIIO::TypeDesc type,
                const std::vector<T>& pixels) {
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(path.string(), OIIO::ImageSpec(width, height, 1, type)));
  ASSERT_TRUE(out->write_image(type, pixels.data()));
  out->close();
}

json heightmapScene(const std::string& file, double cell) {
  return {{"name", "hm"}, {"terrain", {{"type", "heightmap"}, {"file", file}, {"cell_m", cell}}}};
}

// A small, very bumpy procedural terrain: 5 m cells with 40 m of relief over 60 m features,
// so a wrong cell diagonal in terrainHeight would be off by metres.
json bumpyScene(const std::string& geometry) {
  return {{"name", "bumpy"},
          {"terrain",
           {{"type", "procedural"},
            {"seed", 5},
            {"size_m", {200, 150}},
            {"cell_m", 5.0},
            {"amplitude_m", 40.0},
            {"wavelength_m", 60.0},
            {"octaves", 3},
            {"geometry", geometry}}}};
}

json forestScene(uint64_t seed) {
  return {{"name", "woods"},
          {"terrain",
           {{"type", "procedural"},
            {"seed", seed},
            {"size_m", {800, 800}},
            {"cell_m", 4.0},
            {"amplitude_m", 30.0},
            {"wavelength_m", 400.0},
            {"octaves", 4}}},
          {"forest", {{"coverage", 0.5}, {"mask_wavelength_m", 200.0}, {"spacing_m", 10.0}}}};
}

// Height of the first hit of a vertical ray down through (x, y).
double tracedHeight(const Scene& scene, double x, double y) {
  const double top = scene.heightfield().maxHeight() + 10.0;
  const double drop = top - scene.heightfield().minHeight() + 20.0;
  const glm::vec3 down(0.0f, 0.0f, float(-drop));
  float t = 0;
  traceSegments(scene, {x, y, top}, std::span(&down, 1), 0.0f, std::span(&t, 1));
  return top - double(t) * drop;
}

TEST(Scene, DefaultHillsSceneBuilds) {
  const Scene scene = Scene::load(kHills);
  EXPECT_EQ(scene.name(), "hills");
  const Heightfield& hf = scene.heightfield();
  EXPECT_EQ(hf.cols(), 1501);
  EXPECT_EQ(hf.rows(), 1501);
  EXPECT_DOUBLE_EQ(hf.extentXM(), 6000.0);
  EXPECT_EQ(scene.terrainTriangleCount(), 2u * 1500 * 1500);
  // Hills: a relief of well over 100 m, and tens of thousands of trees.
  EXPECT_GT(hf.maxHeight() - hf.minHeight(), 100.0f);
  EXPECT_GT(scene.trees().size(), 20000u);
  EXPECT_TRUE(scene.isTree(scene.firstTreeGeomId()));
  EXPECT_FALSE(scene.isTree(scene.terrainGeomId()));
  RecordProperty("build_seconds", std::to_string(scene.buildSeconds()));
  RecordProperty("generate_seconds", std::to_string(scene.generateSeconds()));
  RecordProperty("trees", std::to_string(scene.trees().size()));
}

// terrainHeight must be the traced surface (altitude above ground is judged by it): vertical
// rays at points inside cells, on edges and on vertices, for every terrain geometry type.
TEST(Scene, TerrainHeightMatchesTracedSurfaceForEveryGeometry) {
  // Float vertices and a float ray over ~100 m: a few 1e-5 m; 1e-3 m leaves margin while a
  // wrong diagonal would be off by metres on this terrain.
  constexpr double kHeightTol = 1e-3;
  for (const char* geometry : {"grid", "triangles", "quads"}) {
    const Scene scene(parseSceneDesc(bumpyScene(geometry), "bumpy.json"));
    EXPECT_EQ(scene.terrainTriangleCount(), 2u * 40 * 30);
    double worstDiagonalGap = 0;
    for (int k = 0; k < 400; ++k) {
      // Points on a 1/8 m lattice (exact in float) across the terrain.
      const double x = 0.125 * ((k * 977) % 1597), y = 0.125 * ((k * 631) % 1193);
      EXPECT_NEAR(tracedHeight(scene, x, y), scene.terrainHeight(x, y), kHeightTol)
          << geometry << " at " << x << "," << y;
      // The other diagonal would give the bilinear-ish alternative: make sure the test has
      // teeth by checking the two splits differ somewhere.
      const Heightfield& hf = scene.heightfield();
      const int ix = int(x / 5), iy = int(y / 5);
      if (ix < hf.cols() - 1 && iy < hf.rows() - 1) {
        const double u = x / 5 - ix, v = y / 5 - iy;
        const double h0 = hf.at(ix, iy), h1 = hf.at(ix + 1, iy), h2 = hf.at(ix + 1, iy + 1),
                     h3 = hf.at(ix, iy + 1);
        const double other =
            u >= v ? h0 + u * (h1 - h0) + v * (h2 - h1) : h0 + v * (h3 - h0) + u * (h2 - h3);
        worstDiagonalGap = std::max(worstDiagonalGap, std::abs(other - scene.terrainHeight(x, y)));
      }
    }
    EXPECT_GT(worstDiagonalGap, 0.5) << geometry;
    // Exact on grid vertices.
    for (int iy = 0; iy < scene.heightfield().rows(); iy += 7)
      for (int ix = 0; ix < scene.heightfield().cols(); ix += 5)
        EXPECT_EQ(scene.terrainHeight(ix * 5.0, iy * 5.0), double(scene.heightfield().at(ix, iy)));
  }
}

// Row 0 of the image is the north edge, column i is x = i * cell, origin at the south-west.
TEST(Scene, HeightmapRowZeroIsNorth) {
  const fs::path dir = makeTempDir("orientation");
  constexpr int kCols = 5, kRows = 4;
  constexpr double kCell = 10.0;
  std::vector<uint16_t> pixels(kCols * kRows, 100);
  pixels[0 * kCols + (kCols - 1)] = 900;  // row 0, last column: the north-east corner
  pixels[2 * kCols + 1] = 500;            // row 2, column 1
  writeImage(dir / "corner.png", kCols, kRows, OIIO::TypeDesc::UINT16, pixels);
  const fs::path scenePath =
      writeText(dir / "scene.json", heightmapScene("corner.png", kCell).dump());
  const Scene scene = Scene::load(scenePath.string());
  const Heightfield& hf = scene.heightfield();
  ASSERT_EQ(hf.cols(), kCols);
  ASSERT_EQ(hf.rows(), kRows);
  // North-east corner: x = 4 * 10 = 40, y = (4 - 1 - 0) * 10 = 30.
  EXPECT_EQ(scene.terrainHeight(40.0, 30.0), 900.0);
  EXPECT_EQ(hf.at(kCols - 1, kRows - 1), 900.0f);
  // Row 2, column 1: x = 10, y = (4 - 1 - 2) * 10 = 10.
  EXPECT_EQ(scene.terrainHeight(10.0, 10.0), 500.0);
  // The other three corners stay at the base height.
  EXPECT_EQ(scene.terrainHeight(0.0, 0.0), 100.0);
  EXPECT_EQ(scene.terrainHeight(40.0, 0.0), 100.0);
  EXPECT_EQ(scene.terrainHeight(0.0, 30.0), 100.0);
  // The traced surface agrees: a vertical ray onto the raised corner finds it.
  EXPECT_NEAR(tracedHeight(scene, 39.875, 29.875), scene.terrainHeight(39.875, 29.875), 1e-3);
  EXPECT_GT(tracedHeight(scene, 39.875, 29.875), 850.0);
}

// Integer formats give their raw integer value; float EXR gives the stored float.
TEST(Scene, HeightmapValuesAreRawIntegersOrFloats) {
  const fs::path dir = makeTempDir("values");
  writeImage(dir / "h16.png", 2, 2, OIIO::TypeDesc::UINT16,
             std::vector<uint16_t>{40000, 0, 65535, 1});
  writeImage(dir / "hf.exr", 2, 2, OIIO::TypeDesc::FLOAT,
             std::vector<float>{-12.5f, 0.25f, 1000.0f, 3.0f});
  json j = heightmapScene("h16.png", 1.0);
  j["terrain"]["height_offset_m"] = -100.0;
  j["terrain"]["height_scale_m"] = 0.25;
  const Scene png = Scene::load(writeText(dir / "png.json", j.dump()).string());
  // Row 0 (north, y = 1): 40000, 0; row 1 (south, y = 0): 65535, 1.
  EXPECT_EQ(png.terrainHeight(0, 1), -100.0 + 0.25 * 40000);
  EXPECT_EQ(png.terrainHeight(1, 1), -100.0);
  EXPECT_EQ(png.terrainHeight(0, 0), -100.0 + 0.25 * 65535);
  EXPECT_EQ(png.terrainHeight(1, 0), -100.0 + 0.25);
  const Scene exr =
      Scene::load(writeText(dir / "exr.json", heightmapScene("hf.exr", 1.0).dump()).string());
  EXPECT_EQ(exr.terrainHeight(0, 1), -12.5);
  EXPECT_EQ(exr.terrainHeight(1, 1), 0.25);
  EXPECT_EQ(exr.terrainHeight(0, 0), 1000.0);
}

TEST(Scene, SameSeedSameSceneDifferentSeedDiffers) {
  const Scene a(parseSceneDesc(forestScene(42), "a.json"));
  const Scene b(parseSceneDesc(forestScene(42), "b.json"));
  const Scene c(parseSceneDesc(forestScene(43), "c.json"));
  ASSERT_EQ(a.heightfield().vertexCount(), b.heightfield().vertexCount());
  EXPECT_EQ(0, std::memcmp(a.heightfield().heights().data(), b.heightfield().heights().data(),
                           a.heightfield().vertexCount() * sizeof(float)));
  ASSERT_GT(a.trees().size(), 100u);
  ASSERT_EQ(a.trees().size(), b.trees().size());
  for (size_t k = 0; k < a.trees().size(); ++k) {
    const TreeInstance &ta = a.trees()[k], &tb = b.trees()[k];
    EXPECT_EQ(ta.base, tb.base);
    EXPECT_EQ(ta.heightM, tb.heightM);
    EXPECT_EQ(ta.yawRad, tb.yawRad);
    // The precomputed rotation is the yaw's (instance transform and shading normals use it).
    EXPECT_EQ(ta.cosYaw, std::cos(ta.yawRad));
    EXPECT_EQ(ta.sinYaw, std::sin(ta.yawRad));
    EXPECT_EQ(ta.prototype, tb.prototype);
  }
  EXPECT_NE(0, std::memcmp(a.heightfield().heights().data(), c.heightfield().heights().data(),
                           a.heightfield().vertexCount() * sizeof(float)));
  EXPECT_TRUE(c.trees().size() != a.trees().size() || c.trees()[0].base != a.trees()[0].base);
  EXPECT_EQ(a.seed(), 42u);
}

// The forest covers about `coverage` of the area: the fraction of candidate cells planted is
// coverage x density up to the slope rule and sampling noise.
TEST(Scene, ForestCoverageFollowsTheMaskQuantile) {
  json j = forestScene(7);
  j["terrain"]["amplitude_m"] = 0.0;  // flat: no slope rejections
  j["forest"]["density"] = 1.0;
  for (const double coverage : {0.0, 0.25, 0.6, 1.0}) {
    j["forest"]["coverage"] = coverage;
    const Scene scene(parseSceneDesc(j, "cov.json"));
    const double candidates = 80.0 * 80.0;  // 800 m / 10 m per side
    // The zones are a few hundred metres across, so an 800 m terrain holds few of them: 0.1.
    EXPECT_NEAR(scene.trees().size() / candidates, coverage, 0.1) << coverage;
  }
}

TEST(Scene, TreesStandOnTheGround) {
  const Scene scene(parseSceneDesc(forestScene(9), "woods.json"));
  for (const TreeInstance& t : scene.trees()) {
    const double ground = scene.terrainHeight(t.base.x, t.base.y);
    EXPECT_LE(t.base.z, ground);
    EXPECT_GT(t.base.z, ground - 2.0);
    EXPECT_GE(t.heightM, 8.0);
    EXPECT_LE(t.heightM, 22.0);
  }
}

// ---- Bad scene inputs: InputError naming the file and the JSON path --------------------------

json validProcedural() {
  return {{"name", "ok"},
          {"terrain",
           {{"type", "procedural"},
            {"seed", 1},
            {"size_m", {100, 100}},
            {"cell_m", 10.0},
            {"amplitude_m", 5.0},
            {"wavelength_m", 50.0},
            {"octaves", 2}}}};
}

void expectInputError(const json& j, const std::string& path, const std::string& detail) {
  try {
    parseSceneDesc(j, "bad_scene.json");
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("bad_scene.json"), std::string::npos) << message;
    EXPECT_EQ(e.where(), path) << message;
    EXPECT_NE(message.find(detail), std::string::npos) << message;
  }
}

TEST(SceneInput, ValidProceduralParses) {
  const SceneDesc d = parseSceneDesc(validProcedural(), "ok.json");
  EXPECT_EQ(d.name, "ok");
  EXPECT_EQ(d.terrain.procedural.octaves, 2);
  EXPECT_FALSE(d.forest.has_value());
  EXPECT_EQ(d.terrain.geometry, TerrainGeometry::Grid);
}

TEST(SceneInput, NameDefaultsToTheFileStem) {
  json j = validProcedural();
  j.erase("name");
  EXPECT_EQ(parseSceneDesc(j, "some/dir/rolling-hills.json").name, "rolling-hills");
  // Without a file there is no stem to fall back on.
  try {
    parseSceneDesc(j, "");
    ADD_FAILURE() << "accepted a nameless in-memory scene";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "/name");
  }
}

TEST(SceneInput, UnknownKeysAreRejected) {
  json j = validProcedural();
  j["colour"] = "red";
  expectInputError(j, "/colour", "unknown key");
  j = validProcedural();
  j["terrain"]["file"] = "x.png";  // a heightmap key in a procedural terrain
  expectInputError(j, "/terrain/file", "unknown key");
  j = validProcedural();
  j["forest"] = {{"coverage", 0.3}, {"trees", 5}};
  expectInputError(j, "/forest/trees", "unknown key");
  j = validProcedural();
  j["shading"] = {{"sun_elevation", 30}};
  expectInputError(j, "/shading/sun_elevation", "unknown key");
}

TEST(SceneInput, WrongTypesAreRejected) {
  json j = validProcedural();
  j["name"] = 5;
  expectInputError(j, "/name", "expected a string");
  j = validProcedural();
  j["terrain"]["cell_m"] = "4";
  expectInputError(j, "/terrain/cell_m", "expected a number");
  j = validProcedural();
  j["terrain"]["octaves"] = 2.5;
  expectInputError(j, "/terrain/octaves", "expected an integer");
  j = validProcedural();
  j["terrain"]["size_m"] = 100;
  expectInputError(j, "/terrain/size_m", "expected an array of 2 numbers");
  j = validProcedural();
  j["terrain"] = "hills";
  expectInputError(j, "/terrain", "expected an object");
  j = validProcedural();
  j["terrain"]["type"] = "fractal";
  expectInputError(j, "/terrain/type", "not one of");
}

TEST(SceneInput, NonFiniteNumbersAreRejected) {
  json j = validProcedural();
  j["terrain"]["amplitude_m"] = std::numeric_limits<double>::quiet_NaN();
  expectInputError(j, "/terrain/amplitude_m", "not finite");
  j = validProcedural();
  j["terrain"]["size_m"][1] = std::numeric_limits<double>::infinity();
  expectInputError(j, "/terrain/size_m/1", "not finite");
  j = validProcedural();
  j["shading"] = {{"sun_rgb", {1.0, -std::numeric_limits<double>::infinity(), 1.0}}};
  expectInputError(j, "/shading/sun_rgb/1", "not finite");
}

TEST(SceneInput, OutOfRangeValuesAreRejected) {
  json j = validProcedural();
  j["terrain"]["cell_m"] = 0.0;
  expectInputError(j, "/terrain/cell_m", "outside");
  j = validProcedural();
  j["terrain"]["octaves"] = 40;
  expectInputError(j, "/terrain/octaves", "outside");
  j = validProcedural();
  j["terrain"]["seed"] = -3;
  expectInputError(j, "/terrain/seed", "non-negative integer seed");
  j = validProcedural();
  j["forest"] = {{"coverage", 1.5}};
  expectInputError(j, "/forest/coverage", "outside");
  j = validProcedural();
  j["forest"] = {{"height_m", {20, 10}}};
  expectInputError(j, "/forest/height_m", "max must not be below min");
  j = validProcedural();
  j["shading"] = {{"sun_elevation_deg", 0.0}};
  expectInputError(j, "/shading/sun_elevation_deg", "outside");
  // A grid above the vertex cap is refused before anything is allocated.
  j = validProcedural();
  j["terrain"]["size_m"] = {100000, 100000};
  j["terrain"]["cell_m"] = 1.0;
  expectInputError(j, "/terrain/cell_m", "above the cap");
  j = validProcedural();
  j.erase("terrain");
  expectInputError(j, "/terrain", "missing required key");
}

void expectHeightmapError(const fs::path& scenePath, const std::string& detail) {
  try {
    Scene::load(scenePath.string());
    ADD_FAILURE() << "no error for " << scenePath;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.file(), scenePath.string()) << message;
    EXPECT_EQ(e.where(), "/terrain/file") << message;
    EXPECT_NE(message.find(detail), std::string::npos) << message;
  }
}

TEST(SceneInput, MissingHeightmapNamesSceneFileAndKey) {
  const fs::path dir = makeTempDir("missing");
  const fs::path scene = writeText(dir / "scene.json", heightmapScene("nowhere.png", 1.0).dump());
  expectHeightmapError(scene, "nowhere.png");
}

TEST(SceneInput, CorruptHeightmapNamesSceneFileAndKey) {
  const fs::path dir = makeTempDir("corrupt");
  writeText(dir / "garbage.png", std::string("this is not a PNG file at all \x01\x02\x03", 33));
  expectHeightmapError(writeText(dir / "scene.json", heightmapScene("garbage.png", 1.0).dump()),
                       "garbage.png");
  // A real PNG header followed by garbage (truncated file).
  writeImage(dir / "good.png", 64, 64, OIIO::TypeDesc::UINT16, std::vector<uint16_t>(64 * 64, 7));
  std::ifstream in(dir / "good.png", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  writeText(dir / "truncated.png", bytes.substr(0, 60) + std::string(40, '\x55'));
  expectHeightmapError(writeText(dir / "scene2.json", heightmapScene("truncated.png", 1.0).dump()),
                       "truncated.png");
}

TEST(SceneInput, TooSmallHeightmapIsRejected) {
  const fs::path dir = makeTempDir("tiny");
  writeImage(dir / "tiny.png", 1, 1, OIIO::TypeDesc::UINT16, std::vector<uint16_t>{1});
  expectHeightmapError(writeText(dir / "scene.json", heightmapScene("tiny.png", 1.0).dump()),
                       "need 2..");
}

TEST(SceneInput, BadJsonSyntaxNamesTheFile) {
  const fs::path dir = makeTempDir("syntax");
  const fs::path path = writeText(dir / "broken.json", "{\"name\": \"x\",");
  try {
    loadSceneDesc(path.string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
  }
}

}  // namespace
}  // namespace warpcheck
