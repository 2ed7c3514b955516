// Scene objects (issue 22): meshes placed by their transforms, traced as Embree instances,
// shaded from their materials, marked in the `object` buffer — closed forms first: ray/box
// depth for a cube on a flat terrain and for a rotated, scaled, translated cube; the
// instance's rotation on normals; barycentric UVs; out-of-view objects leave frames
// bit-identical; rays exactly through a cube's edges and vertices never leak.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/render/shading.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

#include "mesh_shapes.h"

namespace warpcheck {
namespace {

using test::boxMesh;
using test::intersectBox;
using test::objectDesc;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kPlaneZ = 100.0;  // the flat terrain below
constexpr double kExtent = 1000.0;

// Depth tolerance for mesh hits, relative to the depth. Embree traces in float: the camera
// position is exactly representable here, the direction carries 2^-24 relative rounding per
// component, the instance's inverse transform (computed by Embree in float) and the object-
// space ray another few ulps, and the watertight triangle test a few more: a few 1e-7 of the
// depth. 1e-5 is ~20x that estimate and still 0.5 mm at 50 m, far below anything a test
// could confuse with another surface (the measured worst is recorded by the tests).
constexpr double kMeshDepthRelTol = 1e-5;

// A flat procedural terrain at z = 100 (amplitude 0: every height is exactly 100).
SceneDesc flatDesc() {
  const nlohmann::json j = {{"name", "flat-objects"},
                            {"terrain",
                             {{"type", "procedural"},
                              {"seed", 1},
                              {"size_m", {kExtent, kExtent}},
                              {"cell_m", 10},
                              {"amplitude_m", 0},
                              {"base_height_m", kPlaneZ},
                              {"wavelength_m", 500},
                              {"octaves", 1}}}};
  return parseSceneDesc(j, "flat-objects.json");
}

SceneDesc withObjects(SceneDesc desc, std::vector<ObjectDesc> objects) {
  for (size_t k = 0; k < objects.size(); ++k) objects[k].jsonPath = "/objects/" + std::to_string(k);
  desc.objects = std::move(objects);
  return desc;
}

Camera cameraAt(glm::dvec3 position, double heading, double pitch, int w = 96, int h = 72,
                double hfov = 60.0) {
  Camera c;
  c.intrinsics = Intrinsics::fromHfov(w, h, hfov);
  c.worldFromCamera = poseFromHeadingPitchRoll(position, heading, pitch, 0.0);
  return c;
}

// The expected first hit of a pixel's ray in a scene of one box (world [lo, hi]) on the flat
// terrain: what it is, its depth and whether float rounding may decide it (the ray passes
// within `margin` of the box's silhouette or the terrain's border).
struct Expected {
  enum Kind { Box, Terrain, Sky } kind = Sky;
  double depth = std::numeric_limits<double>::infinity();
  bool ambiguous = false;
};

Expected expectAxisBox(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo,
                       const glm::dvec3& hi) {
  constexpr double kMargin = 1e-3;  // metres: float rounding of rays and vertices is < 1e-4
  const glm::dvec3 pad(kMargin);
  const auto inner = intersectBox(o, d, lo + pad, hi - pad);
  const auto outer = intersectBox(o, d, lo - pad, hi + pad);
  Expected e;
  if (inner.has_value() != outer.has_value()) e.ambiguous = true;
  if (const auto box = intersectBox(o, d, lo, hi); box && box->tEnter > 0) {
    e.kind = Expected::Box;
    e.depth = box->tEnter;
    return e;
  }
  if (d.z < 0) {
    const double t = (kPlaneZ - o.z) / d.z;
    const glm::dvec3 p = o + t * d;
    const double border = std::min({p.x, p.y, kExtent - p.x, kExtent - p.y});
    if (std::abs(border) < 0.5) e.ambiguous = true;
    if (border > 0) {
      e.kind = Expected::Terrain;
      e.depth = t;
    }
  }
  return e;
}

// A 20 m cube standing on the terrain (bottom face on z = 100), seen from above at an angle:
// three faces, the terrain around it and the sky above the horizon.
TEST(SceneObjects, CubeOnFlatTerrainDepthAndObjectChannel) {
  const SceneDesc desc = withObjects(flatDesc(), {objectDesc("cube", {500.0, 500.0, 110.0}, 10.0)});
  std::vector<Mesh> meshes{boxMesh()};
  const Scene scene(desc, std::move(meshes));
  ASSERT_EQ(scene.objects().size(), 1u);
  EXPECT_EQ(scene.objectTriangleCount(), 12u);
  const glm::dvec3 lo(490.0, 490.0, 100.0), hi(510.0, 510.0, 120.0);
  // South-west of the cube, 25 m up, looking north-east and down: exactly representable.
  const Camera camera = cameraAt({460.0, 452.0, 125.0}, 40.0, -12.0);
  const glm::dmat3 r(camera.worldFromCamera);
  const glm::dvec3 o = camera.position();

  for (const bool depthOnly : {true, false}) {
    const Frame frame = render(scene, camera, {.depthOnly = depthOnly});
    ASSERT_EQ(frame.object.size(), frame.pixelCount());
    int counts[3] = {0, 0, 0}, ambiguous = 0;
    double worstRel = 0;
    for (int j = 0; j < frame.height; ++j) {
      for (int i = 0; i < frame.width; ++i) {
        const size_t index = size_t(j) * frame.width + i;
        const glm::dvec3 d = r * camera.directionAt(i + 0.5, j + 0.5);
        const Expected e = expectAxisBox(o, d, lo, hi);
        if (e.ambiguous) {
          ++ambiguous;
          continue;
        }
        ++counts[e.kind];
        const float z = frame.depth[index];
        if (e.kind == Expected::Sky) {
          EXPECT_EQ(z, kInf) << i << "," << j;
          EXPECT_EQ(frame.object[index], kSkyObject) << i << "," << j;
          continue;
        }
        // The terrain is traced by Embree's grid in float at km coordinates: the renderer
        // tests' 1e-4.
        const double tol = (e.kind == Expected::Box ? kMeshDepthRelTol : 1e-4) * e.depth;
        EXPECT_NEAR(z, e.depth, tol) << i << "," << j;
        if (e.kind == Expected::Box) worstRel = std::max(worstRel, std::abs(z - e.depth) / e.depth);
        EXPECT_EQ(frame.object[index], e.kind == Expected::Box ? 1u : kTerrainObject)
            << i << "," << j;
        EXPECT_EQ(scene.objectIndex(frame.geomId[index]), e.kind == Expected::Box ? 0 : -1);
      }
    }
    EXPECT_GT(counts[Expected::Box], 500);
    EXPECT_GT(counts[Expected::Terrain], 1000);
    EXPECT_GT(counts[Expected::Sky], 100);
    EXPECT_LT(ambiguous, 200);
    RecordProperty(depthOnly ? "worst_rel_depth_error_depth_only" : "worst_rel_depth_error",
                   fmt::format("{:.3g}", worstRel));
  }
}

// A cube turned by a quaternion, scaled and translated: the closed-form depth from the ray
// taken into object space in double (o' = R^T (o - T) / s, d' = R^T d / s keeps t), the
// world normal = R times the object-space face normal, the shaded colour = the material's
// base colour times the light (Shader's formula, sun lit: the faces towards the sun see sky).
TEST(SceneObjects, RotatedScaledTranslatedCubeDepthNormalAndColour) {
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1.0, 2.0, 3.0));
  const double angle = 0.7;
  const glm::dquat q = glm::angleAxis(angle, axis);
  const glm::dvec3 translation(503.25, 497.5, 140.0);
  const double scale = 7.5;
  SceneDesc desc = withObjects(flatDesc(), {objectDesc("turned", {translation.x, translation.y,
                                                                   translation.z},
                                                       scale, {q.x, q.y, q.z, q.w})});
  const glm::vec3 base(0.5f, 0.25f, 0.125f);
  std::vector<Mesh> meshes{boxMesh(glm::vec3(-1.0f), glm::vec3(1.0f), base)};
  const Scene scene(desc, std::move(meshes));
  const glm::dmat3 rot = glm::mat3_cast(q);
  const Camera camera = cameraAt({470.0, 460.0, 150.0}, 35.0, -10.0);
  const glm::dmat3 r(camera.worldFromCamera);
  const glm::dvec3 o = camera.position();
  const glm::dvec3 oObj = glm::transpose(rot) * (o - translation) / scale;
  const Frame frame = render(scene, camera, {.shadows = false});
  const ShadingDesc& sd = desc.shading;
  int boxPixels = 0;
  for (int j = 0; j < frame.height; ++j) {
    for (int i = 0; i < frame.width; ++i) {
      const size_t index = size_t(j) * frame.width + i;
      const glm::dvec3 d = r * camera.directionAt(i + 0.5, j + 0.5);
      const glm::dvec3 dObj = glm::transpose(rot) * d / scale;
      const auto inner = intersectBox(oObj, dObj, glm::dvec3(-0.999), glm::dvec3(0.999));
      const auto outer = intersectBox(oObj, dObj, glm::dvec3(-1.001), glm::dvec3(1.001));
      if (!inner || !outer) {
        if (!outer) {
          EXPECT_NE(frame.object[index], 1u) << i << "," << j;
        }
        continue;  // misses, or within 1 mm (object space: 7.5 mm) of the silhouette
      }
      const auto hit = intersectBox(oObj, dObj, glm::dvec3(-1.0), glm::dvec3(1.0));
      ASSERT_TRUE(hit);
      ++boxPixels;
      EXPECT_NEAR(frame.depth[index], hit->tEnter, kMeshDepthRelTol * hit->tEnter) << i << "," << j;
      EXPECT_EQ(frame.object[index], 1u);
      glm::dvec3 nObj(0.0);
      nObj[hit->axis] = hit->sign;
      const glm::dvec3 n = rot * nObj;  // faces the camera: the entry face
      const glm::dvec3 got(frame.normal[3 * index], frame.normal[3 * index + 1],
                           frame.normal[3 * index + 2]);
      EXPECT_NEAR(glm::length(got - n), 0.0, 1e-5) << i << "," << j;
      // radiance = base x (sun x max(0, n.l) x visible + ambient x (1 + n.z) / 2), shadows off.
      const glm::dvec3 nf(got);
      const glm::dvec3 light =
          glm::dvec3(sd.ambientRgb[0], sd.ambientRgb[1], sd.ambientRgb[2]) * (0.5 * (1.0 + nf.z));
      const glm::dvec3 expected = glm::dvec3(base) * light;
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(frame.rgb[3 * index + c], expected[c], 1e-6) << i << "," << j << " c" << c;
    }
  }
  EXPECT_GT(boxPixels, 800);
}

// A textured quad facing the camera (z up, at y = 600) with UVs (0,0) (1,0) (1,1) (0,1) on its
// corners and a 2 x 2 texture: each quarter of the quad shows its texel times the base colour
// (nearest sampling of the UV interpolated with Embree's barycentrics).
TEST(SceneObjects, TextureSampledAtBarycentricUv) {
  Mesh mesh;
  mesh.file = "quad (in memory)";
  MeshPart part;
  part.positions = {{-10, 0, -10}, {10, 0, -10}, {10, 0, 10}, {-10, 0, 10}};
  part.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  part.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.parts.push_back(part);
  MeshTexture tex;
  tex.file = "checker";
  tex.width = tex.height = 2;
  // Row 0 = v in [0, 0.5): texel (0,0) red, (1,0) green; row 1: blue, white.
  tex.rgb = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  mesh.textures.push_back(tex);
  mesh.materials.push_back({"checker", glm::vec3(0.5f), 0});
  const SceneDesc desc = withObjects(flatDesc(), {objectDesc("quad", {500.0, 600.0, 200.0})});
  const Scene scene(desc, std::vector<Mesh>{mesh});
  // Looking north (+y) at the quad from 50 m: camera x = world x, camera y = -world z.
  const Camera camera = cameraAt({500.0, 550.0, 200.0}, 0.0, 0.0, 64, 64, 40.0);
  const Frame frame = render(scene, camera);  // shadows on: nothing lies towards the sun
  const ShadingDesc& sd = desc.shading;
  const glm::dvec3 ambient(sd.ambientRgb[0], sd.ambientRgb[1], sd.ambientRgb[2]);
  int checked = 0;
  for (int j = 0; j < 64; ++j) {
    for (int i = 0; i < 64; ++i) {
      const size_t index = size_t(j) * 64 + i;
      const glm::dvec3 dc = camera.directionAt(i + 0.5, j + 0.5);
      const double x = 50.0 * dc.x, z = -50.0 * dc.y;  // hit point relative to the centre
      if (std::abs(x) > 9.9 || std::abs(z) > 9.9 || std::abs(x) < 0.1 || std::abs(z) < 0.1)
        continue;  // off the quad, or within 0.1 m of a texel border
      const int tu = x > 0 ? 1 : 0, tv = z > 0 ? 1 : 0;
      const size_t texel = size_t(tv) * 2 + size_t(tu);
      EXPECT_EQ(frame.object[index], 1u);
      EXPECT_NEAR(frame.depth[index], 50.0, 50.0 * kMeshDepthRelTol);
      // The viewer-facing normal is -y (horizontal: ambient x 1/2); the sun stands in the
      // south-east (azimuth 135 deg), so it lights this south face: n.l > 0.
      const glm::dvec3 n(frame.normal[3 * index], frame.normal[3 * index + 1],
                         frame.normal[3 * index + 2]);
      EXPECT_NEAR(n.y, -1.0, 1e-6);
      const double lambert = glm::dot(n, scene.shader().sunDirection());
      EXPECT_GT(lambert, 0.1);
      const glm::dvec3 sun(sd.sunRgb[0], sd.sunRgb[1], sd.sunRgb[2]);
      const glm::dvec3 light = sun * lambert + ambient * (0.5 * (1.0 + n.z));
      for (int c = 0; c < 3; ++c) {
        const double albedo = 0.5 * tex.rgb[3 * texel + size_t(c)];
        EXPECT_NEAR(frame.rgb[3 * index + c], albedo * light[c], 1e-6) << i << "," << j;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

// Objects that no primary, shadow or occlusion ray can reach (far below the terrain, outside
// its extent) leave every buffer bit-identical to the scene without them: the terrain's and
// trees' geometry ids do not move, and Embree's answers for the other rays are the same.
TEST(SceneObjects, OutOfViewObjectsLeaveFramesBitIdentical) {
  const nlohmann::json j = {
      {"name", "hills-and-hidden-objects"},
      {"terrain",
       {{"type", "procedural"}, {"seed", 7}, {"size_m", {1000, 1000}}, {"cell_m", 10},
        {"amplitude_m", 60}, {"base_height_m", 100}, {"wavelength_m", 400}, {"octaves", 3}}},
      {"forest",
       {{"coverage", 0.6}, {"mask_wavelength_m", 300}, {"spacing_m", 10}, {"density", 0.8},
        {"height_m", {8, 20}}, {"max_slope_deg", 40}}}};
  const SceneDesc bare = parseSceneDesc(j, "hills.json");
  const SceneDesc hidden = withObjects(
      bare, {objectDesc("below", {500.0, 500.0, -4000.0}, 30.0),
             objectDesc("far", {-5000.0, -6000.0, -3000.0}, 100.0, {0.0, 0.0, 0.38268343, 0.92387953})});
  const Scene a(bare);
  const Scene b(hidden, std::vector<Mesh>{boxMesh(), boxMesh()});
  ASSERT_EQ(a.terrainGeomId(), b.terrainGeomId());
  ASSERT_EQ(a.firstTreeGeomId(), b.firstTreeGeomId());
  const Camera base = cameraAt({500.0, 380.0, 190.0}, 10.0, -8.0, 80, 60);
  const Camera target = cameraAt({506.0, 392.0, 191.0}, 14.0, -8.5, 80, 60);
  for (const bool depthOnly : {true, false}) {
    const Frame fa = render(a, base, {.depthOnly = depthOnly});
    const Frame fb = render(b, base, {.depthOnly = depthOnly});
    EXPECT_EQ(fa.depth, fb.depth);
    EXPECT_EQ(fa.geomId, fb.geomId);
    EXPECT_EQ(fa.object, fb.object);
    EXPECT_EQ(fa.rgb, fb.rgb);
    EXPECT_EQ(fa.normal, fb.normal);
    for (const uint32_t o : fa.object) EXPECT_TRUE(o == kTerrainObject || o == kSkyObject);
  }
  // Occlusion segments see the same scene too.
  const Frame fa = render(a, base, {.depthOnly = true});
  std::vector<glm::vec3> dirs;
  for (size_t k = 0; k < fa.pixelCount(); ++k) {
    const int i = int(k % 80), jj = int(k / 80);
    const float z = std::isinf(fa.depth[k]) ? 1e4f : fa.depth[k];
    const glm::dvec3 p = glm::dvec3(base.worldFromCamera *
                                    glm::dvec4(base.directionAt(i + 0.5, jj + 0.5) * double(z), 1.0));
    dirs.emplace_back(p - target.position());
  }
  std::vector<uint8_t> valid(dirs.size(), 1), occA(dirs.size()), occB(dirs.size());
  occludedSegments(a, target.position(), dirs, valid, 1e-6f, 0.999f, occA);
  occludedSegments(b, target.position(), dirs, valid, 1e-6f, 0.999f, occB);
  EXPECT_EQ(occA, occB);
}

// Meshes whose contents would make Embree or the shader read out of bounds are InputErrors
// naming the scene file, the object's JSON path and what is wrong.
TEST(SceneObjects, MalformedMeshesAreInputErrors) {
  const SceneDesc desc = withObjects(flatDesc(), {objectDesc("bad", {500.0, 500.0, 110.0})});
  auto expectError = [&](Mesh mesh, const std::string& needle) {
    try {
      const Scene scene(desc, std::vector<Mesh>{std::move(mesh)});
      ADD_FAILURE() << "no error for " << needle;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "flat-objects.json");
      EXPECT_EQ(e.where(), "/objects/0/file");
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Mesh index = boxMesh();
  index.parts[0].triangles[3] = {0, 1, 8};
  expectError(index, "triangle 3 has indices (0, 1, 8); each must be < 8");
  Mesh nan = boxMesh();
  nan.parts[0].positions[5].y = std::numeric_limits<float>::quiet_NaN();
  expectError(nan, "vertex 5");
  Mesh uvs = boxMesh();
  uvs.parts[0].uvs.resize(3);
  expectError(uvs, "3 UVs for 8 vertices");
  Mesh material = boxMesh();
  material.parts[0].material = 2;
  expectError(material, "material 2; the mesh has 1 materials");
  Mesh texture = boxMesh();
  texture.materials[0].texture = 0;
  expectError(texture, "texture 0; the mesh has 0 textures");
  EXPECT_THROW({ const Scene none(desc, std::vector<Mesh>{}); }, InputError);
}

// A scene of objects without a terrain: no heightfield, no fallback, no terrain id; the
// accessors that need a terrain say so (NaN height, empty grid).
TEST(SceneObjects, SceneWithoutTerrain) {
  SceneDesc desc;
  desc.name = "objects-only";
  desc.hasTerrain = false;
  desc = withObjects(desc, {objectDesc("cube", {0.0, 0.0, 0.0}, 5.0)});
  const Scene scene(desc, std::vector<Mesh>{boxMesh()});
  EXPECT_FALSE(scene.hasTerrain());
  EXPECT_EQ(scene.exactTerrainFallback(), nullptr);
  EXPECT_EQ(scene.terrainGeomId(), RTC_INVALID_GEOMETRY_ID);
  EXPECT_EQ(scene.firstObjectGeomId(), 0u);
  EXPECT_TRUE(std::isnan(scene.terrainHeight(0.0, 0.0)));
  EXPECT_EQ(scene.heightfield().vertexCount(), 0u);
  EXPECT_EQ(scene.terrainTriangleCount(), 0u);
  // Looking north at the cube's south face (y = -5) from 20 m: depth 15 at the centre.
  const Camera camera = cameraAt({0.0, -20.0, 0.0}, 0.0, 0.0, 32, 32, 20.0);
  for (const bool depthOnly : {true, false}) {
    const Frame frame = render(scene, camera, {.depthOnly = depthOnly});
    const size_t centre = 16 * 32 + 16;
    EXPECT_NEAR(frame.depth[centre], 15.0, 15.0 * kMeshDepthRelTol);
    EXPECT_EQ(frame.object[centre], 1u);
    EXPECT_EQ(frame.fallback.traced, 0u);
  }
}

// Watertightness (docs/raytrace-notes.md "Meshes"): rays aimed exactly at points of a cube's
// edges, face diagonals (the edge two triangles of a face share) and vertices, from origins
// where every face meeting there faces the origin, must hit at the aimed point — none passes
// between triangles to the far side or misses. Once through an identity instance (the rays
// stay exact in object space) and once through a rotated, scaled one.
struct AlignedRays {
  std::vector<glm::dvec3> origins;  // one per target
  std::vector<glm::dvec3> targets;
};

// True if the segment o -> t first touches the cube [-1, 1]^3 at t and then runs through
// its inside (beyond t it is at least 0.005 inside every face for a while): rays that only
// graze an edge or a vertex, or meet a face at a grazing angle, are left out — for them a
// float ulp decides between touching and missing, which is no leak.
bool entersAt(const glm::dvec3& o, const glm::dvec3& t) {
  const auto hit = intersectBox(o, t - o, glm::dvec3(-1.0), glm::dvec3(1.0));
  if (!hit || std::abs(hit->tEnter - 1.0) > 1e-12 || hit->tExit < 1.05) return false;
  const glm::dvec3 inside = o + 1.02 * (t - o);
  for (int a = 0; a < 3; ++a)
    if (std::abs(inside[a]) > 0.995) return false;
  return true;
}

AlignedRays alignedRays(uint64_t seed) {
  std::mt19937_64 rng(seed);
  // Binary fractions in [-1, 1]: exact in float, so targets are exactly on the edges.
  auto coord = [&] { return double(int64_t(rng() % 257) - 128) / 128.0; };
  auto away = [&] { return 1.5 + double(rng() % 64) / 8.0; };  // 1.5 ... 9.375, exact
  auto sgn = [&] { return rng() & 1 ? 1.0 : -1.0; };
  AlignedRays r;
  while (r.targets.size() < 600) {
    const int type = int(r.targets.size() % 3);  // 0 edge, 1 vertex, 2 face diagonal
    const glm::dvec3 s(sgn(), sgn(), sgn());
    glm::dvec3 t, o;
    if (type == 0) {
      const int free = int(rng() % 3);
      for (int a = 0; a < 3; ++a) t[a] = a == free ? coord() : s[a];
      // Outside both faces that meet at the edge (beyond them along their normals).
      for (int a = 0; a < 3; ++a) o[a] = a == free ? coord() * 3.0 : s[a] * away();
    } else if (type == 1) {
      t = s;
      for (int a = 0; a < 3; ++a) o[a] = s[a] * away();
    } else {
      // The diagonal of the face on axis `a` (its corners (0,2) in boxPart's quads): the two
      // in-face coordinates are equal along it on every face.
      const int a = int(rng() % 3);
      const double c = coord();
      t[a] = s[a];
      t[(a + 1) % 3] = c;
      t[(a + 2) % 3] = c;
      o = t;
      o[a] = s[a] * away();
      o[(a + 1) % 3] += coord();
      o[(a + 2) % 3] += coord();
    }
    if (!entersAt(o, t)) continue;
    r.origins.push_back(o);
    r.targets.push_back(t);
  }
  return r;
}

// Traces the aligned rays through the cube placed by (rot, translation, scale); returns the
// indices of those not hit at the aimed point (within tol) and the worst |t - 1/2| of the rest.
struct LeakCount {
  std::vector<size_t> bad;
  double worst = 0;
};

LeakCount traceAligned(const Scene& scene, const glm::dmat3& rot, const glm::dvec3& translation,
                       double scale, double tol) {
  const AlignedRays rays = alignedRays(42);
  LeakCount c;
  for (size_t k = 0; k < rays.targets.size(); ++k) {
    const glm::dvec3 o = translation + rot * (scale * rays.origins[k]);
    const glm::dvec3 t = translation + rot * (scale * rays.targets[k]);
    // Direction twice the segment: the aimed point is at t = 1/2, inside traceSegments' (0, 1].
    const std::vector<glm::vec3> dir{glm::vec3(2.0 * (t - o))};
    std::vector<float> tHit(1);
    traceSegments(scene, o, dir, 0.0f, tHit);
    const double error = std::abs(double(tHit[0]) - 0.5);
    if (!(error <= tol)) {
      c.bad.push_back(k);
    } else {
      c.worst = std::max(c.worst, error);
    }
  }
  return c;
}

void expectNoLeaks(const LeakCount& c, const char* label) {
  for (const size_t k : c.bad) ADD_FAILURE() << label << " ray " << k << " (type " << k % 3 << ")";
  testing::Test::RecordProperty(std::string(label) + "_worst_t_error", fmt::format("{:.3g}", c.worst));
}

TEST(SceneObjects, EdgeAndVertexAlignedRaysNeverLeak) {
  SceneDesc desc;
  desc.name = "cube-only";
  desc.hasTerrain = false;
  {
    desc = withObjects(desc, {objectDesc("cube", {0.0, 0.0, 0.0}, 1.0)});
    const Scene scene(desc, std::vector<Mesh>{boxMesh()});
    // Exact rays, exact vertices: the hit is at 1/2 to float rounding of t alone.
    expectNoLeaks(traceAligned(scene, glm::dmat3(1.0), glm::dvec3(0.0), 1.0, 1e-6), "identity");
  }
  const glm::dquat q = glm::angleAxis(1.1, glm::normalize(glm::dvec3(-2.0, 1.0, 0.5)));
  const glm::dvec3 translation(312.5, -80.25, 45.0);
  desc = withObjects(desc, {objectDesc("cube", {translation.x, translation.y, translation.z}, 3.5,
                                       {q.x, q.y, q.z, q.w})});
  const Scene scene(desc, std::vector<Mesh>{boxMesh()});
  // The rays now reach the cube through float transforms: world coordinates of ~300 m carry
  // 1.5e-5 m rounding, a few 1e-6 in object space, which moves the hit along a ray meeting a
  // face at an angle of a few degrees by up to ~1e-5 of its parameter. What must not happen
  // is a miss or a hit on the far side (t - 1/2 of 0.1 or more).
  expectNoLeaks(traceAligned(scene, glm::mat3_cast(q), translation, 3.5, 1e-4), "turned");
  // What the robust flag buys, recorded, not asserted (Embree's default test is not
  // watertight by contract; docs/raytrace-notes.md "Objects").
  for (const bool turned : {false, true}) {
    SceneDesc plainDesc = desc;
    if (!turned) plainDesc = withObjects(desc, {objectDesc("cube", {0.0, 0.0, 0.0}, 1.0)});
    const Scene plain(plainDesc, std::vector<Mesh>{boxMesh()}, {.robust = false});
    const LeakCount c = turned ? traceAligned(plain, glm::mat3_cast(q), translation, 3.5, 1e-4)
                               : traceAligned(plain, glm::dmat3(1.0), glm::dvec3(0.0), 1.0, 1e-6);
    RecordProperty(turned ? "plain_turned_bad" : "plain_identity_bad", int(c.bad.size()));
  }
}

}  // namespace
}  // namespace warpcheck
