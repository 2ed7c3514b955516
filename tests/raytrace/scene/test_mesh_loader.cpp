// Mesh loader tests (raytrace/scene/mesh_loader.h): closed forms first — the same box written
// as OBJ (+ .mtl), as .gltf with a base64 data: buffer and as .glb gives the same positions,
// UVs and colours bit for bit; up_axis z and a correspondingly rotated y-up file agree; node
// transforms are multiplied down the hierarchy; textures (external PNG, embedded in a .glb) are
// sRGB decoded and sampled at the right texel. Then every bad input (InputError naming the
// scene file, the JSON path and the culprit) and the assimp-testmodels sweep.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/types.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/mesh.h>
#include <warpcheck/raytrace/scene/mesh_loader.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- The test box: exactly representable (dyadic) coordinates, so every parser's decimal or
// binary input gives the same float bits ------------------------------------------------------

struct Box {
  std::vector<std::array<float, 3>> positions;  // file axes
  std::vector<std::array<float, 2>> uvs;        // glTF convention: v = 0 at the top
  std::vector<std::array<uint16_t, 3>> triangles;
};

// Corners i = x bit 0, y bit 1, z bit 2 of an off-centre box (every axis distinct, so a wrong
// axis swap or sign shows).
Box makeBox(bool yUpOfZUp = false) {
  Box b;
  for (int i = 0; i < 8; ++i) {
    const float x = (i & 1) ? 1.5f : -0.5f;
    const float y = (i & 2) ? 2.0f : -1.25f;
    const float z = (i & 4) ? 3.5f : 0.25f;
    // The y-up file of a z-up point (x, y, z) holds (x, z, -y): loading it with up_axis y
    // places it at (x, -(-y), z).
    b.positions.push_back(yUpOfZUp ? std::array<float, 3>{x, z, -y}
                                   : std::array<float, 3>{x, y, z});
    b.uvs.push_back({(i & 1) ? 0.75f : 0.25f, (i & 2) ? 0.625f : 0.125f});
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    b.triangles.push_back({uint16_t(q[0]), uint16_t(q[1]), uint16_t(q[2])});
    b.triangles.push_back({uint16_t(q[0]), uint16_t(q[2]), uint16_t(q[3])});
  }
  return b;
}

std::string fmtFloat(float v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.9g", double(v));
  return buffer;
}

// OBJ text: vt holds OBJ's v (0 at the bottom) = 1 - glTF's v.
std::string objText(const Box& b, const std::string& mtllib, const std::string& material) {
  std::string s = "# test box\n";
  if (!mtllib.empty()) s += "mtllib " + mtllib + "\n";
  for (const auto& p : b.positions) {
    s += "v " + fmtFloat(p[0]) + " " + fmtFloat(p[1]) + " " + fmtFloat(p[2]) + "\n";
  }
  for (const auto& t : b.uvs) s += "vt " + fmtFloat(t[0]) + " " + fmtFloat(1.0f - t[1]) + "\n";
  if (!material.empty()) s += "usemtl " + material + "\n";
  for (const auto& t : b.triangles) {
    s += "f";
    for (uint16_t i : t) {
      const std::string k = std::to_string(i + 1);
      s.append(" ").append(k).append("/").append(k);  // (operator+ trips GCC 12's -Wrestrict)
    }
    s += "\n";
  }
  return s;
}

template <typename T>
void append(std::string& bytes, const T& value) {
  bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
}

// The binary buffer: positions (VEC3 float), UVs (VEC2 float), indices (uint16), 4-aligned.
std::string boxBuffer(const Box& b) {
  std::string bytes;
  for (const auto& p : b.positions)
    for (float c : p) append(bytes, c);
  for (const auto& t : b.uvs)
    for (float c : t) append(bytes, c);
  for (const auto& t : b.triangles)
    for (uint16_t i : t) append(bytes, i);
  while (bytes.size() % 4) bytes.push_back('\0');
  return bytes;
}

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t n = uint32_t(uint8_t(bytes[i])) << 16 | uint32_t(uint8_t(bytes[i + 1])) << 8 |
                       uint32_t(uint8_t(bytes[i + 2]));
    for (int k = 3; k >= 0; --k) out += table[(n >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t n = uint32_t(uint8_t(bytes[i])) << 16;
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t n = uint32_t(uint8_t(bytes[i])) << 16 | uint32_t(uint8_t(bytes[i + 1])) << 8;
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += table[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

struct GltfOptions {
  json material = json::object();  // the one material, or null for none
  json nodes;                      // default: one node holding mesh 0
  std::string externalImage;       // an image URI for texture 0
  std::string embeddedPng;         // PNG bytes for texture 0, in the buffer (.glb)
};

// The glTF document of the box; `buffer` is the binary buffer (the caller appends any image
// after the geometry), `uri` its data: URI or empty for a .glb.
json gltfJson(const Box& b, const GltfOptions& options, size_t bufferBytes, const std::string& uri,
              size_t imageOffset) {
  const size_t positionBytes = b.positions.size() * 12, uvBytes = b.uvs.size() * 8;
  const size_t indexBytes = b.triangles.size() * 6;
  std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
  for (const auto& p : b.positions) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  json buffer = {{"byteLength", bufferBytes}};
  if (!uri.empty()) buffer["uri"] = uri;
  json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", options.nodes.is_null() ? json{{{"mesh", 0}}} : options.nodes},
      {"buffers", {buffer}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", positionBytes}},
        {{"buffer", 0}, {"byteOffset", positionBytes}, {"byteLength", uvBytes}},
        {{"buffer", 0}, {"byteOffset", positionBytes + uvBytes}, {"byteLength", indexBytes}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", b.positions.size()},
         {"type", "VEC3"},
         {"min", lo},
         {"max", hi}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", b.uvs.size()}, {"type", "VEC2"}},
        {{"bufferView", 2},
         {"componentType", 5123},
         {"count", b.triangles.size() * 3},
         {"type", "SCALAR"}}}}};
  json primitive = {{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}}, {"indices", 2}};
  if (!options.material.is_null()) {
    json material = options.material;
    if (!options.externalImage.empty() || !options.embeddedPng.empty()) {
      material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
      doc["textures"] = {{{"source", 0}}};
      if (!options.externalImage.empty()) {
        doc["images"] = {{{"uri", options.externalImage}}};
      } else {
        doc["bufferViews"].push_back({{"buffer", 0},
                                      {"byteOffset", imageOffset},
                                      {"byteLength", options.embeddedPng.size()}});
        doc["images"] = {{{"bufferView", 3}, {"mimeType", "image/png"}}};
      }
    }
    doc["materials"] = {material};
    primitive["material"] = 0;
  }
  doc["meshes"] = {{{"name", "box"}, {"primitives", {primitive}}}};
  return doc;
}

std::string gltfText(const Box& b, const GltfOptions& options = {}) {
  const std::string buffer = boxBuffer(b);
  return gltfJson(b, options, buffer.size(),
                  "data:application/octet-stream;base64," + base64(buffer), 0)
      .dump(1);
}

std::string glbBytes(const Box& b, const GltfOptions& options = {}) {
  std::string buffer = boxBuffer(b);
  const size_t imageOffset = buffer.size();
  buffer += options.embeddedPng;
  while (buffer.size() % 4) buffer.push_back('\0');
  std::string text = gltfJson(b, options, buffer.size(), "", imageOffset).dump();
  while (text.size() % 4) text.push_back(' ');
  std::string glb;
  append(glb, uint32_t(0x46546C67));  // "glTF"
  append(glb, uint32_t(2));
  append(glb, uint32_t(12 + 8 + text.size() + 8 + buffer.size()));
  append(glb, uint32_t(text.size()));
  append(glb, uint32_t(0x4E4F534A));  // "JSON"
  glb += text;
  append(glb, uint32_t(buffer.size()));
  append(glb, uint32_t(0x004E4942));  // "BIN\0"
  glb += buffer;
  return glb;
}

// A 2x2 8-bit RGB PNG, row 0 (the top row, v = 0) first: red, green / blue, grey 128.
const std::array<uint8_t, 12> kTexels = {255, 0, 0, 0, 255, 0, 0, 0, 255, 128, 128, 128};

void writePng(const std::string& path) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(path, OIIO::ImageSpec(2, 2, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, kTexels.data()));
  out->close();
}

ObjectDesc objectFor(const std::string& file, UpAxis up = UpAxis::Y) {
  ObjectDesc o;
  o.name = "thing";
  o.file = fs::path(file).filename().string();
  o.resolvedPath = file;
  o.upAxis = up;
  o.jsonPath = "/objects/0";
  return o;
}

// Every triangle corner's position, in part and triangle order.
std::vector<glm::vec3> corners(const Mesh& mesh) {
  std::vector<glm::vec3> out;
  for (const MeshPart& part : mesh.parts) {
    for (const glm::uvec3& t : part.triangles) {
      for (int c = 0; c < 3; ++c) out.push_back(part.positions[t[c]]);
    }
  }
  return out;
}

std::vector<glm::vec2> cornerUvs(const Mesh& mesh) {
  std::vector<glm::vec2> out;
  for (const MeshPart& part : mesh.parts) {
    for (const glm::uvec3& t : part.triangles) {
      for (int c = 0; c < 3; ++c) out.push_back(part.uvs.at(t[c]));
    }
  }
  return out;
}

bool sameBits(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof a[0]) == 0;
}

// The box's corners after the y-up conversion (x, y, z) -> (x, -z, y).
std::vector<glm::vec3> expectedCorners(const Box& b, UpAxis up) {
  std::vector<glm::vec3> out;
  for (const auto& t : b.triangles) {
    for (uint16_t i : t) {
      const auto& p = b.positions[i];
      out.push_back(up == UpAxis::Y ? glm::vec3(p[0], -p[2], p[1]) : glm::vec3(p[0], p[1], p[2]));
    }
  }
  return out;
}

class MeshLoader : public test::ScratchDirTest {
 protected:
  MeshLoader() : ScratchDirTest("mesh_loader") {}

  // Writes the box as OBJ (+ .mtl with Kd), .gltf (data: URI) and .glb.
  void writeBoxes(const std::string& mapKd = "", const std::string& externalImage = "",
                  const std::string& embeddedPng = "") {
    const Box b = makeBox();
    std::string mtl = "newmtl paint\nKd 0.25 0.5 0.75\n";
    if (!mapKd.empty()) mtl += "map_Kd " + mapKd + "\n";
    write("box.mtl", mtl);
    write("box.obj", objText(b, "box.mtl", "paint"));
    GltfOptions options;
    options.material = {{"name", "paint"},
                        {"pbrMetallicRoughness", {{"baseColorFactor", {0.25, 0.5, 0.75, 1.0}}}}};
    options.externalImage = externalImage;
    write("box.gltf", gltfText(b, options));
    options.externalImage.clear();
    options.embeddedPng = embeddedPng;
    write("box.glb", glbBytes(b, options));
  }
};

// ---- Closed forms ----------------------------------------------------------------------------

TEST_F(MeshLoader, ObjGltfAndGlbOfOneBoxAgreeBitForBit) {
  writeBoxes();
  const Box b = makeBox();
  const Mesh obj = loadMesh(objectFor(path("box.obj")), "scene.json");
  const Mesh gltf = loadMesh(objectFor(path("box.gltf")), "scene.json");
  const Mesh glb = loadMesh(objectFor(path("box.glb")), "scene.json");
  for (const Mesh* m : {&obj, &gltf, &glb}) {
    SCOPED_TRACE(m->file);
    EXPECT_EQ(m->triangleCount(), 12u);
    ASSERT_EQ(m->parts.size(), 1u);
    EXPECT_TRUE(sameBits(corners(*m), expectedCorners(b, UpAxis::Y)));
    // UVs: glTF's convention (v = 0 at the top) whichever the file's.
    const std::vector<glm::vec2> uvs = cornerUvs(*m);
    size_t k = 0;
    for (const auto& t : b.triangles) {
      for (uint16_t i : t) {
        EXPECT_EQ(uvs[k].x, b.uvs[i][0]);
        EXPECT_EQ(uvs[k].y, b.uvs[i][1]);
        ++k;
      }
    }
    const MeshMaterial& mat = m->materials.at(m->parts[0].material);
    EXPECT_EQ(mat.name, "paint");
    EXPECT_EQ(mat.baseColor, glm::vec3(0.25f, 0.5f, 0.75f));
    EXPECT_EQ(mat.texture, -1);
    EXPECT_TRUE(m->textures.empty());
  }
  EXPECT_TRUE(sameBits(corners(obj), corners(gltf)));
  EXPECT_TRUE(sameBits(corners(obj), corners(glb)));
  EXPECT_EQ(obj.file, path("box.obj"));
}

TEST_F(MeshLoader, UpAxisZAndTheRotatedYUpFileAgree) {
  const Box zUp = makeBox(false), yUp = makeBox(true);
  write("z.obj", objText(zUp, "", ""));
  write("y.obj", objText(yUp, "", ""));
  write("z.gltf", gltfText(zUp));
  write("y.glb", glbBytes(yUp));
  const Mesh zObj = loadMesh(objectFor(path("z.obj"), UpAxis::Z), "s.json");
  const Mesh yObj = loadMesh(objectFor(path("y.obj"), UpAxis::Y), "s.json");
  const Mesh zGltf = loadMesh(objectFor(path("z.gltf"), UpAxis::Z), "s.json");
  const Mesh yGlb = loadMesh(objectFor(path("y.glb"), UpAxis::Y), "s.json");
  const std::vector<glm::vec3> expected = expectedCorners(zUp, UpAxis::Z);
  EXPECT_TRUE(sameBits(corners(zObj), expected));
  EXPECT_TRUE(sameBits(corners(yObj), expected));
  EXPECT_TRUE(sameBits(corners(zGltf), expected));
  EXPECT_TRUE(sameBits(corners(yGlb), expected));
  // The default is y up: the z-up file read as y-up is turned over.
  ObjectDesc asY = objectFor(path("z.obj"));
  EXPECT_TRUE(sameBits(corners(loadMesh(asY, "s.json")), expectedCorners(zUp, UpAxis::Y)));
}

TEST_F(MeshLoader, NodeTransformsAreMultipliedDownTheHierarchy) {
  const Box b = makeBox();
  GltfOptions options;
  options.material = nullptr;  // no material: the default grey
  // Root translated by (10, 20, 30); child 1 scales the mesh by 2; child 2 moves it by -100 in
  // z and turns it 90 degrees about z (quaternion (0, 0, s, s), s = sqrt(1/2)).
  const double s = std::sqrt(0.5);
  options.nodes = {
      {{"name", "root"}, {"translation", {10, 20, 30}}, {"children", {1, 2}}},
      {{"name", "big"}, {"mesh", 0}, {"scale", {2, 2, 2}}},
      {{"name", "turned"}, {"mesh", 0}, {"translation", {0, 0, -100}}, {"rotation", {0, 0, s, s}}}};
  write("tree.gltf", gltfText(b, options));
  const Mesh m = loadMesh(objectFor(path("tree.gltf"), UpAxis::Z), "s.json");
  ASSERT_EQ(m.triangleCount(), 24u);  // the mesh once per node instance
  ASSERT_EQ(m.parts.size(), 1u);      // one material: one part
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].baseColor, glm::vec3(0.8f));
  const std::vector<glm::vec3> c = corners(m);
  size_t k = 0;
  for (int instance = 0; instance < 2; ++instance) {
    for (const auto& t : b.triangles) {
      for (uint16_t i : t) {
        const auto& p = b.positions[i];
        // Node "big": (10, 20, 30) + 2p, exact; node "turned": (10 - y, 20 + x, z - 70) up to
        // the rounding of s·s.
        const glm::dvec3 want = instance == 0
                                    ? glm::dvec3(10 + 2.0 * p[0], 20 + 2.0 * p[1], 30 + 2.0 * p[2])
                                    : glm::dvec3(10 - p[1], 20 + p[0], p[2] - 70);
        const glm::vec3 got = c[k++];
        if (instance == 0) {
          EXPECT_EQ(got, glm::vec3(want)) << k;
        } else {
          EXPECT_NEAR(got.x, want.x, 1e-5) << k;
          EXPECT_NEAR(got.y, want.y, 1e-5) << k;
          EXPECT_NEAR(got.z, want.z, 1e-5) << k;
        }
      }
    }
  }
}

TEST_F(MeshLoader, TexturesAreSrgbDecodedAndSampledAtTheHitUv) {
  writePng(path("tex.png"));
  writeBoxes("tex.png", "tex.png", test::readText(path("tex.png")));
  const float grey = srgbToLinear(128.0 / 255.0);
  EXPECT_NEAR(grey, 0.2158605, 1e-6);  // the sRGB EOTF of code 128
  for (const char* name : {"box.obj", "box.gltf", "box.glb"}) {
    SCOPED_TRACE(name);
    const Mesh m = loadMesh(objectFor(path(name)), "scene.json");
    ASSERT_EQ(m.parts.size(), 1u);
    const MeshMaterial& mat = m.materials.at(m.parts[0].material);
    EXPECT_EQ(mat.baseColor, glm::vec3(0.25f, 0.5f, 0.75f));
    ASSERT_EQ(mat.texture, 0);
    ASSERT_EQ(m.textures.size(), 1u);
    const MeshTexture& t = m.textures[0];
    EXPECT_EQ(t.file, std::string(name) == "box.glb" ? "embedded #0" : "tex.png");
    ASSERT_EQ(t.width, 2);
    ASSERT_EQ(t.height, 2);
    // Row 0 (v = 0) is the image's top row.
    EXPECT_EQ(t.sample({0.25f, 0.25f}), glm::vec3(1, 0, 0));
    EXPECT_EQ(t.sample({0.75f, 0.25f}), glm::vec3(0, 1, 0));
    EXPECT_EQ(t.sample({0.25f, 0.75f}), glm::vec3(0, 0, 1));
    EXPECT_EQ(t.sample({0.75f, 0.75f}), glm::vec3(grey));
    // REPEAT wrapping, and the edges.
    EXPECT_EQ(t.sample({1.25f, -0.75f}), glm::vec3(1, 0, 0));
    EXPECT_EQ(t.sample({-0.25f, 2.75f}), glm::vec3(grey));
    EXPECT_EQ(t.sample({0.0f, 0.0f}), glm::vec3(1, 0, 0));
    EXPECT_EQ(t.sample({std::nextafter(1.0f, 0.0f), 0.0f}), glm::vec3(0, 1, 0));
    // The box's UV of corner 3 (u 0.75, v 0.625) is texel (1, 1).
    const MeshPart& part = m.parts[0];
    const glm::vec3 c3 = part.positions[part.triangles[0][2]];
    EXPECT_EQ(c3, glm::vec3(1.5f, -0.25f, 2.0f));  // file (1.5, 2, 0.25), y up
    EXPECT_EQ(t.sample(part.uvs[part.triangles[0][2]]), glm::vec3(grey));
  }
}

TEST_F(MeshLoader, LoadingIsDeterministic) {
  writeBoxes();
  for (const char* name : {"box.obj", "box.gltf", "box.glb"}) {
    const Mesh a = loadMesh(objectFor(path(name)), "s.json");
    const Mesh b = loadMesh(objectFor(path(name)), "s.json");
    ASSERT_EQ(a.parts.size(), b.parts.size());
    for (size_t k = 0; k < a.parts.size(); ++k) {
      EXPECT_TRUE(sameBits(a.parts[k].positions, b.parts[k].positions));
      EXPECT_EQ(a.parts[k].triangles, b.parts[k].triangles);
    }
  }
}

TEST_F(MeshLoader, PointsAndLinesAreDroppedBesideTriangles) {
  write("mixed.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "p 4\nl 1 4\nf 1 2 3\n");
  const Mesh m = loadMesh(objectFor(path("mixed.obj"), UpAxis::Z), "s.json");
  EXPECT_EQ(m.triangleCount(), 1u);
  EXPECT_EQ(m.materials.at(m.parts[0].material).baseColor, glm::vec3(0.8f));
}

// ---- Bad input: InputError naming the scene file, the JSON path and the culprit -------------

void expectMeshError(const ObjectDesc& object, const std::string& detail) {
  try {
    loadMesh(object, "the_scene.json");
    ADD_FAILURE() << "no error for " << object.resolvedPath;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.file(), "the_scene.json") << message;
    EXPECT_EQ(e.where(), object.jsonPath + "/file") << message;
    EXPECT_NE(message.find(object.file), std::string::npos) << message;
    EXPECT_NE(message.find(detail), std::string::npos) << message;
  }
}

TEST_F(MeshLoader, MissingUnreadableAndUnknownFilesAreInputErrors) {
  expectMeshError(objectFor(path("nowhere.glb")), "does not exist");
  write("garbage.glb", "glTF this is not a binary glTF file at all");
  expectMeshError(objectFor(path("garbage.glb")), "assimp cannot read it");
  write("garbage.gltf", "{\"asset\": ");
  expectMeshError(objectFor(path("garbage.gltf")), "assimp cannot read it");
  write("mesh.xyz123", "nothing assimp knows");
  expectMeshError(objectFor(path("mesh.xyz123")), "assimp cannot read it");
  // A glTF whose buffer file is missing.
  json doc = json::parse(gltfText(makeBox()));
  doc["buffers"][0]["uri"] = "missing.bin";
  write("nobin.gltf", doc.dump());
  expectMeshError(objectFor(path("nobin.gltf")), "missing.bin");
}

TEST_F(MeshLoader, DirectoriesFifosDevicesAndHugeFilesAreRefusedUnopened) {
  fs::create_directories(path("dir.glb"));
  expectMeshError(objectFor(path("dir.glb")), "is a directory");
  ASSERT_EQ(::mkfifo(path("pipe.obj").c_str(), 0600), 0);
  expectMeshError(objectFor(path("pipe.obj")), "FIFO");  // would block if opened
  ObjectDesc device = objectFor("/dev/zero");
  expectMeshError(device, "character device");
  // A sparse file one byte above the 1 GiB cap: refused by its size, never read.
  { std::ofstream(path("huge.obj")); }
  fs::resize_file(path("huge.obj"), kMaxMeshFileBytes + 1);
  expectMeshError(objectFor(path("huge.obj")), "above the cap of 1073741824 bytes (1024 MiB)");
  // A file the mesh pulls in (an OBJ's .mtl) gets the same checks.
  ASSERT_EQ(::mkfifo(path("pipe.mtl").c_str(), 0600), 0);
  write("fifo_mtl.obj", objText(makeBox(), "pipe.mtl", "paint"));
  expectMeshError(objectFor(path("fifo_mtl.obj")), "FIFO");
}

TEST_F(MeshLoader, NonFinitePositionsAndUvsAreInputErrors) {
  for (const float bad :
       {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    Box b = makeBox();
    b.positions[5][1] = bad;
    write("nan.glb", glbBytes(b));
    expectMeshError(objectFor(path("nan.glb")), "vertex");
    expectMeshError(objectFor(path("nan.glb")), "is not finite");
    b = makeBox();
    b.uvs[2][0] = bad;
    write("nan_uv.gltf", gltfText(b));
    expectMeshError(objectFor(path("nan_uv.gltf")), "texture coordinate");
  }
  // (An OBJ file cannot carry a NaN to the loader: assimp's OBJ parser reads "nan" as a
  // number of its own, so only binary formats are tested here.)
  // Finite but beyond ±1e7 m once placed: what float ray tracing resolves.
  write("far.obj", "v 0 0 0\nv 1 0 0\nv 0 2e7 0\nf 1 2 3\n");
  expectMeshError(objectFor(path("far.obj"), UpAxis::Z), "kMaxCoordinateM");
}

TEST_F(MeshLoader, OutOfRangeIndicesAreInputErrors) {
  Box b = makeBox();
  b.triangles[7][1] = 99;  // 8 vertices
  write("bad_index.gltf", gltfText(b));
  // assimp's glTF importer drops such faces with a warning; the loader refuses the file.
  expectMeshError(objectFor(path("bad_index.gltf")), "out-of-range indices");
  write("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  expectMeshError(objectFor(path("bad_index.obj")), "bad_index.obj");
}

TEST_F(MeshLoader, MeshesWithoutTrianglesAreInputErrors) {
  write("empty.obj", "# nothing\n");
  expectMeshError(objectFor(path("empty.obj")), "");
  write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\np 1 2 3\n");
  expectMeshError(objectFor(path("points.obj")), "no triangles");
  write("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n");
  expectMeshError(objectFor(path("lines.obj")), "no triangles");
  write("empty.gltf", json{{"asset", {{"version", "2.0"}}}}.dump());
  expectMeshError(objectFor(path("empty.gltf")), "");
}

TEST_F(MeshLoader, BadMaterialsAndTexturesAreInputErrors) {
  const Box b = makeBox();
  GltfOptions options;
  options.material = {{"name", "paint"},
                      {"pbrMetallicRoughness", {{"baseColorFactor", {-0.5, 0.5, 0.5, 1.0}}}}};
  write("negative.gltf", gltfText(b, options));
  expectMeshError(objectFor(path("negative.gltf")), "material \"paint\"");
  options.material = {{"name", "paint"}};
  options.externalImage = "no_such_texture.png";
  write("notex.gltf", gltfText(b, options));
  expectMeshError(objectFor(path("notex.gltf")), "no_such_texture.png");
  write("bad.png", "not a png");
  options.externalImage = "bad.png";
  write("badtex.gltf", gltfText(b, options));
  expectMeshError(objectFor(path("badtex.gltf")), "bad.png");
  options.externalImage.clear();
  options.embeddedPng = "definitely not a PNG";
  write("badtex.glb", glbBytes(b, options));
  expectMeshError(objectFor(path("badtex.glb")), "embedded texture #0");
  write("tex.mtl", "newmtl paint\nKd 0.5 0.5 0.5\nmap_Kd gone.png\n");
  write("notex.obj", objText(b, "tex.mtl", "paint"));
  expectMeshError(objectFor(path("notex.obj")), "gone.png");
}

// The scene file's path and a relative "file" resolved against it, end to end.
TEST_F(MeshLoader, ErrorsNameTheSceneFileAndObjectPath) {
  fs::create_directories(path("assets"));
  write("assets/ok.obj", objText(makeBox(), "", ""));
  const json scene = {{"name", "objs"},
                      {"objects",
                       {{{"name", "a"}, {"file", "assets/ok.obj"}},
                        {{"name", "b"}, {"file", "assets/missing.glb"}}}}};
  const std::string scenePath = write("scene.json", scene.dump());
  const SceneDesc d = loadSceneDesc(scenePath);
  ASSERT_EQ(d.objects.size(), 2u);
  EXPECT_EQ(loadMesh(d.objects[0], d.file).triangleCount(), 12u);
  try {
    loadMesh(d.objects[1], d.file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.file(), scenePath);
    EXPECT_EQ(e.where(), "/objects/1/file");
    EXPECT_NE(message.find("assets/missing.glb"), std::string::npos) << message;
    EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  }
}

// ---- assimp-testmodels: every glTF 2.0 and OBJ sample loads or fails with an InputError ------

TEST(MeshLoaderSweep, EveryAssimpGltf2AndObjTestModelLoadsOrFailsCleanly) {
  const fs::path root = "/usr/share/assimp/models";
  if (!fs::is_directory(root / "glTF2") && !fs::is_directory(root / "OBJ")) {
    GTEST_SKIP() << root << " is absent (apt-get install -y assimp-testmodels)";
  }
  std::vector<fs::path> files;
  for (const char* folder : {"glTF2", "OBJ"}) {
    if (!fs::is_directory(root / folder)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / folder)) {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (entry.is_regular_file() && (ext == ".gltf" || ext == ".glb" || ext == ".obj")) {
        files.push_back(entry.path());
      }
    }
  }
  std::sort(files.begin(), files.end());
  ASSERT_GT(files.size(), 40u);
  size_t loaded = 0, refused = 0;
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    ObjectDesc object = objectFor(file.string());
    const auto start = std::chrono::steady_clock::now();
    try {
      const Mesh m = loadMesh(object, "sweep.json");
      ++loaded;
      EXPECT_GT(m.triangleCount(), 0u);
      EXPECT_FALSE(m.materials.empty());
      for (const MeshPart& part : m.parts) {
        EXPECT_LT(part.material, m.materials.size());
        EXPECT_TRUE(part.uvs.empty() || part.uvs.size() == part.positions.size());
        for (const glm::uvec3& t : part.triangles) {
          for (int c = 0; c < 3; ++c) ASSERT_LT(t[c], part.positions.size());
        }
        for (const glm::vec3& p : part.positions) {
          ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
        }
      }
      for (const MeshMaterial& mat : m.materials) {
        EXPECT_LT(mat.texture, int(m.textures.size()));
      }
      RecordProperty(file.filename().string(), std::to_string(m.triangleCount()) + " triangles");
    } catch (const InputError& e) {
      ++refused;
      const std::string message = e.what();
      EXPECT_EQ(e.where(), "/objects/0/file") << message;
      EXPECT_NE(message.find(object.file), std::string::npos) << message;
      EXPECT_GT(e.whatPart().size(), object.file.size() + 16) << message;
      RecordProperty(file.filename().string(), message);
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 30.0) << "slow";
  }
  RecordProperty("loaded", std::to_string(loaded));
  RecordProperty("refused", std::to_string(refused));
  EXPECT_GT(loaded, files.size() / 2);
}

}  // namespace
}  // namespace warpcheck
