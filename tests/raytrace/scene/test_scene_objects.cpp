// Scene files with objects (raytrace/scene/scene_desc.h, issue 22): the "objects" keys, the
// terrain made optional by them, and every rule as an InputError naming the file, the JSON
// path and the culprit. Parsing only checks the JSON; the mesh files are read by loadMesh
// (test_mesh_loader.cpp). Then the shipped scenes/town.json and scenes/hills-objects.json:
// every mesh loads, and every object stands on the ground.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/scene/mesh_loader.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {
namespace {

using nlohmann::json;

json truck() {
  return {
      {"name", "truck"},
      {"file", "assets/truck.glb"},
      {"up_axis", "y"},
      {"transform",
       {{"translation_m", {3000, 3040, 52.5}}, {"rotation_xyzw", {0, 0, 0, 1}}, {"scale", 1.0}}}};
}

json terrain() {
  return {{"type", "procedural"}, {"seed", 1},          {"size_m", {100, 100}},
          {"cell_m", 10.0},       {"amplitude_m", 5.0}, {"wavelength_m", 50.0},
          {"octaves", 2}};
}

json town() { return {{"name", "town"}, {"objects", {truck()}}}; }

void expectError(const json& j, const std::string& path, const std::string& detail) {
  try {
    parseSceneDesc(j, "dir/bad_scene.json");
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.file(), "dir/bad_scene.json") << message;
    EXPECT_EQ(e.where(), path) << message;
    EXPECT_NE(message.find(detail), std::string::npos) << message;
  }
}

TEST(SceneObjects, TheIssueExampleParses) {
  const SceneDesc d = parseSceneDesc(town(), "scenes/town.json");
  EXPECT_FALSE(d.hasTerrain);
  EXPECT_FALSE(d.forest.has_value());
  ASSERT_EQ(d.objects.size(), 1u);
  const ObjectDesc& o = d.objects[0];
  EXPECT_EQ(o.name, "truck");
  EXPECT_EQ(o.file, "assets/truck.glb");
  EXPECT_EQ(o.resolvedPath, "scenes/assets/truck.glb");  // relative to the scene file
  EXPECT_EQ(o.upAxis, UpAxis::Y);
  EXPECT_EQ(o.jsonPath, "/objects/0");
  EXPECT_EQ(o.transform.translationM, (std::array<double, 3>{3000, 3040, 52.5}));
  EXPECT_EQ(o.transform.rotationXyzw, (std::array<double, 4>{0, 0, 0, 1}));
  EXPECT_EQ(o.transform.scale, 1.0);
  EXPECT_EQ(d.seed(), 0u);
}

TEST(SceneObjects, DefaultsAndTerrainBesideObjects) {
  json j = {
      {"name", "both"},
      {"terrain", terrain()},
      {"objects",
       {{{"name", "a"}, {"file", "/abs/a.obj"}},
        {{"name", "b"}, {"file", "b.gltf"}, {"up_axis", "z"}, {"transform", json::object()}}}}};
  const SceneDesc d = parseSceneDesc(j, "x/both.json");
  EXPECT_TRUE(d.hasTerrain);
  EXPECT_EQ(d.seed(), 1u);
  ASSERT_EQ(d.objects.size(), 2u);
  EXPECT_EQ(d.objects[0].resolvedPath, "/abs/a.obj");  // absolute paths as written
  EXPECT_EQ(d.objects[0].upAxis, UpAxis::Y);           // y up by default (glTF's rule)
  EXPECT_EQ(d.objects[0].transform.scale, 1.0);
  EXPECT_EQ(d.objects[0].transform.rotationXyzw, (std::array<double, 4>{0, 0, 0, 1}));
  EXPECT_EQ(d.objects[1].resolvedPath, "x/b.gltf");
  EXPECT_EQ(d.objects[1].upAxis, UpAxis::Z);
  EXPECT_EQ(d.objects[1].jsonPath, "/objects/1");
  // A scene without objects is a terrain scene as before; an empty list is no objects.
  j.erase("objects");
  EXPECT_TRUE(parseSceneDesc(j, "t.json").objects.empty());
  j["objects"] = json::array();
  EXPECT_TRUE(parseSceneDesc(j, "t.json").hasTerrain);
}

TEST(SceneObjects, RotationWithinTheToleranceIsNormalised) {
  json j = town();
  const double s = std::sqrt(0.5);
  j["objects"][0]["transform"]["rotation_xyzw"] = {0, 0, s * (1 + 5e-7), s * (1 + 5e-7)};
  const auto q = parseSceneDesc(j, "t.json").objects[0].transform.rotationXyzw;
  EXPECT_NEAR(std::sqrt(q[2] * q[2] + q[3] * q[3]), 1.0, 1e-15);
}

TEST(SceneObjects, TerrainIsOptionalOnlyWithObjects) {
  expectError({{"name", "nothing"}}, "/terrain", "missing required key");
  expectError({{"name", "nothing"}, {"objects", json::array()}}, "/terrain",
              "a scene needs a terrain, objects, or both");
  json j = town();
  j["forest"] = {{"coverage", 0.3}};
  expectError(j, "/forest", "needs a terrain");
  j["terrain"] = terrain();
  EXPECT_TRUE(parseSceneDesc(j, "t.json").forest.has_value());
}

TEST(SceneObjects, UnknownKeysAndWrongTypesAreRejected) {
  json j = town();
  j["objects"][0]["colour"] = "red";
  expectError(j, "/objects/0/colour", "unknown key");
  // "motion" is parsed strictly like every other key (raytrace/scene/object_motion.h).
  j = town();
  j["objects"][0]["motion"] = {{"linear_m_s", {1, 0, 0}}, {"spin", 1}};
  expectError(j, "/objects/0/motion/spin", "unknown key");
  j = town();
  j["objects"][0]["transform"]["shear"] = 1;
  expectError(j, "/objects/0/transform/shear", "unknown key");
  j = town();
  j["objects"] = json::array({5});
  expectError(j, "/objects/0", "expected an object");
  j = town();
  j["objects"] = truck();
  expectError(j, "/objects", "expected an array");
  j = town();
  j["objects"][0]["file"] = 7;
  expectError(j, "/objects/0/file", "expected a string");
  j = town();
  j["objects"][0]["transform"] = {1, 0, 0};
  expectError(j, "/objects/0/transform", "expected an object");
  j = town();
  j["objects"][0]["transform"]["scale"] = "1";
  expectError(j, "/objects/0/transform/scale", "expected a number");
  j = town();
  j["objects"][0]["up_axis"] = "x";
  expectError(j, "/objects/0/up_axis", "not one of: y, z");
}

TEST(SceneObjects, NamesAndFilesAreRequiredAndNamesUnique) {
  json j = town();
  j["objects"][0].erase("name");
  expectError(j, "/objects/0/name", "missing required key");
  j = town();
  j["objects"][0]["name"] = "";
  expectError(j, "/objects/0/name", "must not be empty");
  j = town();
  j["objects"][0].erase("file");
  expectError(j, "/objects/0/file", "missing required key");
  j = town();
  j["objects"][0]["file"] = "";
  expectError(j, "/objects/0/file", "must not be empty");
  j = town();
  j["objects"].push_back({{"name", "car"}, {"file", "car.obj"}});
  j["objects"].push_back({{"name", "truck"}, {"file", "other.obj"}});
  expectError(j, "/objects/2/name", "\"truck\" is already the name of /objects/0");
}

TEST(SceneObjects, TransformValuesAreChecked) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  json j = town();
  j["objects"][0]["transform"]["translation_m"][1] = nan;
  expectError(j, "/objects/0/transform/translation_m/1", "not finite");
  j = town();
  j["objects"][0]["transform"]["translation_m"][2] = inf;
  expectError(j, "/objects/0/transform/translation_m/2", "not finite");
  j = town();
  j["objects"][0]["transform"]["translation_m"][0] = 2e7;  // beyond kMaxCoordinateM
  expectError(j, "/objects/0/transform/translation_m/0", "outside");
  j = town();
  j["objects"][0]["transform"]["translation_m"] = {1, 2};
  expectError(j, "/objects/0/transform/translation_m", "expected an array of 3 numbers");
  j = town();
  j["objects"][0]["transform"]["rotation_xyzw"] = {0, 0, 0, 2};
  expectError(j, "/objects/0/transform/rotation_xyzw", "must be a unit quaternion");
  j = town();
  j["objects"][0]["transform"]["rotation_xyzw"] = {0, 0, 0, 1 + 2e-6};
  expectError(j, "/objects/0/transform/rotation_xyzw", "within 1e-06 of 1");
  j = town();
  j["objects"][0]["transform"]["rotation_xyzw"] = {0, 0, 0, 0};
  expectError(j, "/objects/0/transform/rotation_xyzw", "|q| = 0");
  j = town();
  j["objects"][0]["transform"]["rotation_xyzw"] = {0, 0, 1};
  expectError(j, "/objects/0/transform/rotation_xyzw", "expected an array of 4 numbers");
  j = town();
  j["objects"][0]["transform"]["rotation_xyzw"][3] = nan;
  expectError(j, "/objects/0/transform/rotation_xyzw/3", "not finite");
  for (const double scale : {0.0, -1.0}) {
    j = town();
    j["objects"][0]["transform"]["scale"] = scale;
    expectError(j, "/objects/0/transform/scale", "outside (0, 1000000]");
  }
  j = town();
  j["objects"][0]["transform"]["scale"] = inf;
  expectError(j, "/objects/0/transform/scale", "not finite");
}

// ---- The shipped scenes ------------------------------------------------------------------------

const std::string kScenes = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/";

/// An object's mesh in world space: translation + R(q) · (scale · p).
std::vector<glm::dvec3> worldVertices(const ObjectDesc& o, const Mesh& mesh) {
  const auto& q = o.transform.rotationXyzw;
  const glm::dvec3 u(q[0], q[1], q[2]);
  const double w = q[3];
  const glm::dvec3 t(o.transform.translationM[0], o.transform.translationM[1],
                     o.transform.translationM[2]);
  std::vector<glm::dvec3> out;
  for (const MeshPart& part : mesh.parts) {
    for (const glm::vec3& p : part.positions) {
      const glm::dvec3 v = o.transform.scale * glm::dvec3(p);
      const glm::dvec3 c = glm::cross(u, v);
      out.push_back(t + v + 2.0 * w * c + 2.0 * glm::cross(u, c));
    }
  }
  return out;
}

struct Box2 {
  double x0 = 1e30, y0 = 1e30, z0 = 1e30, x1 = -1e30, y1 = -1e30, z1 = -1e30;
  void add(const glm::dvec3& p) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), z0 = std::min(z0, p.z);
    x1 = std::max(x1, p.x), y1 = std::max(y1, p.y), z1 = std::max(z1, p.z);
  }
  bool overlapsInPlan(const Box2& b) const {
    return x0 < b.x1 && b.x0 < x1 && y0 < b.y1 && b.y0 < y1;
  }
};

TEST(ShippedObjectScenes, TownStandsOnItsGroundPlaneWithoutOverlaps) {
  const SceneDesc d = loadSceneDesc(kScenes + "town.json");
  EXPECT_FALSE(d.hasTerrain);
  ASSERT_GE(d.objects.size(), 20u);
  ASSERT_EQ(d.objects[0].name, "ground");
  EXPECT_EQ(d.objects[0].upAxis, UpAxis::Z);
  const Mesh ground = loadMesh(d.objects[0], d.file);
  Box2 plane;
  for (const glm::dvec3& p : worldVertices(d.objects[0], ground)) {
    plane.add(p);
    EXPECT_EQ(p.z, 0.0);
  }
  std::vector<std::pair<std::string, Box2>> boxes;
  size_t triangles = ground.triangleCount();
  for (size_t k = 1; k < d.objects.size(); ++k) {
    const ObjectDesc& o = d.objects[k];
    SCOPED_TRACE(o.name);
    const Mesh m = loadMesh(o, d.file);
    triangles += m.triangleCount();
    Box2 b;
    for (const glm::dvec3& p : worldVertices(o, m)) b.add(p);
    EXPECT_NEAR(b.z0, 0.0, 1e-4);  // standing on the plane, neither sunk nor floating
    EXPECT_GE(b.x0, plane.x0);
    EXPECT_LE(b.x1, plane.x1);
    EXPECT_GE(b.y0, plane.y0);
    EXPECT_LE(b.y1, plane.y1);
    for (const auto& [other, ob] : boxes) EXPECT_FALSE(b.overlapsInPlan(ob)) << other;
    boxes.emplace_back(o.name, b);
  }
  RecordProperty("triangles", std::to_string(triangles));
}

TEST(ShippedObjectScenes, HillsObjectsStandOnTheTerrain) {
  const SceneDesc d = loadSceneDesc(kScenes + "hills-objects.json");
  const SceneDesc hills = loadSceneDesc(kScenes + "hills.json");
  ASSERT_TRUE(d.hasTerrain);
  // The same terrain and forest as hills.json.
  EXPECT_EQ(d.terrain.procedural.seed, hills.terrain.procedural.seed);
  EXPECT_EQ(d.terrain.procedural.sizeXM, hills.terrain.procedural.sizeXM);
  ASSERT_TRUE(d.forest.has_value());
  EXPECT_EQ(d.forest->seed, hills.forest->seed);
  const Heightfield terrain = makeHeightfield(d.terrain, d.file);
  ASSERT_GE(d.objects.size(), 6u);
  for (const ObjectDesc& o : d.objects) {
    SCOPED_TRACE(o.name);
    const std::vector<glm::dvec3> world = worldVertices(o, loadMesh(o, d.file));
    double bottom = 1e30;
    for (const glm::dvec3& p : world) bottom = std::min(bottom, p.z);
    // The object's lowest vertices (footprint corners, wheel bottoms) touch or sink into the
    // ground: none floats above it (1 mm of rounding), none is buried deeper than 0.5 m.
    int touching = 0;
    for (const glm::dvec3& p : world) {
      if (p.z > bottom + 0.02) continue;
      const double h = terrain.heightAt(p.x, p.y);
      EXPECT_LE(p.z, h + 1e-3) << p.x << ", " << p.y;
      EXPECT_LE(h - p.z, 0.5) << p.x << ", " << p.y;
      ++touching;
    }
    EXPECT_GE(touching, 3);
  }
}

}  // namespace
}  // namespace warpcheck
