#include <warpcheck/raytrace/scene/scene_object.h>

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <glm/gtc/quaternion.hpp>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/embree_handles.h>

namespace warpcheck {

namespace {

bool finite(const glm::vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// One message per problem: the scene file, the object's JSON path, then the mesh file and
// what in it is wrong (docs/design.md §8).
struct MeshProblem {
  const ObjectDesc& object;
  const Mesh& mesh;
  const std::string& sceneFile;
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(sceneFile, object.jsonPath + "/file",
                     fmt::format("mesh \"{}\": {}", object.file, what));
  }
};

void checkPart(const MeshProblem& m, size_t index, const MeshPart& part) {
  const size_t n = part.positions.size();
  // Embree indexes vertices with 32-bit unsigned integers.
  if (n > size_t(UINT32_MAX))
    m.fail(fmt::format("part {} has {} vertices (at most 2^32 - 1)", index, n));
  for (size_t v = 0; v < n; ++v) {
    if (!finite(part.positions[v])) {
      const glm::vec3& p = part.positions[v];
      m.fail(fmt::format("part {} vertex {} is ({}, {}, {}); positions must be finite", index, v,
                         p.x, p.y, p.z));
    }
  }
  for (size_t t = 0; t < part.triangles.size(); ++t) {
    const glm::uvec3& tri = part.triangles[t];
    if (tri.x >= n || tri.y >= n || tri.z >= n) {
      m.fail(fmt::format("part {} triangle {} has indices ({}, {}, {}); each must be < {} (the "
                         "part's vertex count)",
                         index, t, tri.x, tri.y, tri.z, n));
    }
  }
  if (!part.uvs.empty() && part.uvs.size() != n) {
    m.fail(fmt::format("part {} has {} UVs for {} vertices (give one per vertex or none)", index,
                       part.uvs.size(), n));
  }
  for (size_t v = 0; v < part.uvs.size(); ++v) {
    if (!std::isfinite(part.uvs[v].x) || !std::isfinite(part.uvs[v].y))
      m.fail(fmt::format("part {} UV {} is not finite", index, v));
  }
  if (part.material >= m.mesh.materials.size()) {
    m.fail(fmt::format("part {} has material {}; the mesh has {} materials", index, part.material,
                       m.mesh.materials.size()));
  }
}

void checkMaterials(const MeshProblem& m) {
  if (m.mesh.materials.empty()) m.fail("has no material (the loader gives at least a default)");
  for (size_t k = 0; k < m.mesh.materials.size(); ++k) {
    const MeshMaterial& mat = m.mesh.materials[k];
    if (!finite(mat.baseColor))
      m.fail(fmt::format("material {} (\"{}\") has a non-finite base colour", k, mat.name));
    if (mat.texture >= 0 && size_t(mat.texture) >= m.mesh.textures.size()) {
      m.fail(fmt::format("material {} (\"{}\") has texture {}; the mesh has {} textures", k,
                         mat.name, mat.texture, m.mesh.textures.size()));
    }
  }
  for (size_t k = 0; k < m.mesh.textures.size(); ++k) {
    const MeshTexture& tex = m.mesh.textures[k];
    if (tex.width < 1 || tex.height < 1 ||
        tex.rgb.size() != 3 * size_t(tex.width) * size_t(tex.height)) {
      m.fail(fmt::format("texture {} (\"{}\") is {} x {} with {} floats (expected 3 per texel)",
                         k, tex.file, tex.width, tex.height, tex.rgb.size()));
    }
  }
}

}  // namespace

SceneObject placeObject(const ObjectDesc& object, Mesh mesh, const std::string& sceneFile) {
  const MeshProblem problem{object, mesh, sceneFile};
  checkMaterials(problem);
  for (size_t k = 0; k < mesh.parts.size(); ++k) checkPart(problem, k, mesh.parts[k]);

  SceneObject o;
  o.desc = &object;
  const ObjectTransform& t = object.transform;
  // glm's quaternion constructor takes (w, x, y, z); normalised here so a quaternion the
  // parser accepted as unit within its tolerance is an exact rotation.
  const glm::dquat q = glm::normalize(
      glm::dquat(t.rotationXyzw[3], t.rotationXyzw[0], t.rotationXyzw[1], t.rotationXyzw[2]));
  o.rotation = glm::mat3_cast(q);
  o.normalRotation = glm::mat3(o.rotation);
  o.translation = {t.translationM[0], t.translationM[1], t.translationM[2]};
  o.scale = t.scale;
  for (const MeshPart& part : mesh.parts) {
    const MeshMaterial& mat = mesh.materials[part.material];
    o.looks.push_back({mat.baseColor, part.uvs.empty() ? -1 : mat.texture});
  }
  o.mesh = std::move(mesh);
  return o;
}

glm::vec3 SceneObject::albedo(unsigned part, unsigned prim, float u, float v) const {
  const PartLook& look = looks[part];
  if (look.texture < 0) return look.baseColor;
  const MeshPart& p = mesh.parts[part];
  const glm::uvec3& tri = p.triangles[prim];
  // Embree's barycentrics: the hit is (1 - u - v) v0 + u v1 + v v2.
  const glm::vec2 uv = (1.0f - u - v) * p.uvs[tri.x] + u * p.uvs[tri.y] + v * p.uvs[tri.z];
  return look.baseColor * mesh.textures[size_t(look.texture)].sample(uv);
}

EmbreeScene buildObjectScene(const EmbreeDevice& device, const SceneObject& object, bool robust) {
  EmbreeScene scene(device);
  if (robust) rtcSetSceneFlags(scene.get(), RTC_SCENE_FLAG_ROBUST);
  for (size_t k = 0; k < object.mesh.parts.size(); ++k) {
    const MeshPart& part = object.mesh.parts[k];
    if (part.triangles.empty()) continue;  // nothing to hit; its id stays free
    EmbreeGeometry g(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          part.positions.size()));
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             part.triangles.size()));
    device.throwIfError(fmt::format("allocating part {} of object {}", k, object.desc->name));
    std::memcpy(v, part.positions.data(), part.positions.size() * sizeof(glm::vec3));
    std::memcpy(t, part.triangles.data(), part.triangles.size() * sizeof(glm::uvec3));
    // Geometry id = part index, so a hit's geomID (inside the instance) names its part.
    rtcCommitGeometry(g.get());
    rtcAttachGeometryByID(scene.get(), g.get(), unsigned(k));
  }
  rtcCommitScene(scene.get());
  device.throwIfError(fmt::format("building object {}", object.desc->name));
  return scene;
}

void setObjectPose(SceneObject& object, const glm::dquat& rotation, const glm::dvec3& translation,
                   double scale) {
  object.rotation = glm::mat3_cast(rotation);
  object.normalRotation = glm::mat3(object.rotation);
  object.translation = translation;
  object.scale = scale;
}

void updateObjectInstance(const EmbreeDevice& device, RTCGeometry instance,
                          const SceneObject& object) {
  // Column-major 3x4: the first three columns are scale · R, the last the translation.
  float xfm[12];
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) xfm[3 * c + r] = float(object.scale * object.rotation[c][r]);
  for (int r = 0; r < 3; ++r) xfm[9 + r] = float(object.translation[r]);
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(instance);
  device.throwIfError(fmt::format("posing object {}", object.desc->name));
}

void attachObjectInstance(const EmbreeDevice& device, RTCScene top, RTCScene objectScene,
                          const SceneObject& object, unsigned geomId) {
  EmbreeGeometry instance(device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(instance.get(), objectScene);
  updateObjectInstance(device, instance.get(), object);
  rtcAttachGeometryByID(top, instance.get(), geomId);
  device.throwIfError(fmt::format("placing object {}", object.desc->name));
}

}  // namespace warpcheck
