#pragma once
/// An object of a scene file placed in the world (docs/design.md §5 "Dynamic scenes"): its
/// mesh, its pose, and what shading reads per hit; and the Embree scene and instance that
/// trace it (scene.h builds them). World point = translation + R(q) · (scale · p) for a z-up
/// object-space point p (ObjectTransform).
#include <embree3/rtcore.h>

#include <cstdint>
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <string>
#include <vector>

#include <warpcheck/raytrace/scene/mesh.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

class EmbreeDevice;
class EmbreeScene;

/// Frame::object / the `object` EXR channels: object index + 1 in scene-file order, 0 for the
/// terrain and the forest, kSkyObject where nothing is hit.
inline constexpr uint32_t kTerrainObject = 0;
inline constexpr uint32_t kSkyObject = 0xFFFFFFFFu;

/// The geometry ids of a scene's object instances (first, first + 1, ...): the `object`
/// channel value of a pixel from its Frame::geomId, inline for the renderer's per-pixel use.
struct ObjectIdRange {
  uint32_t first = 0, count = 0;
  /// object index + 1 for an object instance id, kSkyObject for RTC_INVALID_GEOMETRY_ID (the
  /// sky), else kTerrainObject (terrain and trees).
  uint32_t channel(uint32_t geomId) const {
    if (geomId == RTC_INVALID_GEOMETRY_ID) return kSkyObject;
    const uint32_t k = geomId - first;  // wraps to a large value below `first`
    return k < count ? k + 1 : kTerrainObject;
  }
};

/// One placed object: its mesh in z-up object space and the pose of its instance.
struct SceneObject {
  const ObjectDesc* desc = nullptr;  ///< the scene file's entry (name, file, JSON path)
  Mesh mesh;
  /// world point = translation + rotation * (scale * p) (ObjectDesc::transform, in double).
  glm::dmat3 rotation{1.0};
  glm::dvec3 translation{0.0};
  double scale = 1;
  /// rotation in float, for turning Embree's object-space Ng into world space (the scale is
  /// uniform and positive, so normals turn by the rotation alone).
  glm::mat3 normalRotation{1.0f};
  /// Per part: its material's base colour and texture index (-1: none, or the part has no
  /// UVs), resolved once at build instead of per hit.
  struct PartLook {
    glm::vec3 baseColor{0.8f};
    int texture = -1;
  };
  std::vector<PartLook> looks;

  /// The world point of an object-space point, in double (the closed form of the transform).
  glm::dvec3 worldFromObject(const glm::dvec3& p) const {
    return translation + rotation * (scale * p);
  }
  /// Albedo of part `part` at a hit of triangle `prim` with Embree's barycentrics (u, v):
  /// baseColor x texture((1 - u - v) uv0 + u uv1 + v uv2), or baseColor without a texture.
  glm::vec3 albedo(unsigned part, unsigned prim, float u, float v) const;
};

/// Checks `mesh` for what would make Embree or the shader read out of bounds or trace
/// garbage — a triangle index >= the part's positions, a non-finite position, UVs not one per
/// position, a material or texture index out of range, a texture whose texel count is not
/// width x height — and places it by `object`'s transform. InputError naming `sceneFile`, the
/// object's JSON path, the mesh file and the value.
SceneObject placeObject(const ObjectDesc& object, Mesh mesh, const std::string& sceneFile);

/// The object's own Embree scene: one triangle geometry per non-empty MeshPart, attached with
/// geometry id = part index (so a hit's geomID names its part), committed. `robust` sets
/// RTC_SCENE_FLAG_ROBUST (watertight ray/triangle tests within each part).
EmbreeScene buildObjectScene(const EmbreeDevice& device, const SceneObject& object, bool robust);

/// Moves a placed object to `pose` (its rotation, translation, scale and normal rotation).
void setObjectPose(SceneObject& object, const glm::dquat& rotation, const glm::dvec3& translation,
                   double scale);

/// Writes the object's pose into its instance geometry and commits it (the top scene holding
/// it must be committed again before tracing).
void updateObjectInstance(const EmbreeDevice& device, RTCGeometry instance,
                          const SceneObject& object);

/// Attaches an instance of `objectScene` to `top` with geometry id `geomId` and the object's
/// world transform (float 3x4, columns scale · R and translation).
void attachObjectInstance(const EmbreeDevice& device, RTCScene top, RTCScene objectScene,
                          const SceneObject& object, unsigned geomId);

}  // namespace warpcheck
