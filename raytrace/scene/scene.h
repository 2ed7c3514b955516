#pragma once
/// A scene ready to trace: the parsed scene description, the heightfield (if the scene has a
/// terrain), the objects' meshes, and the committed Embree scene (terrain + instanced trees +
/// one instance per object). Owns its Embree device and scenes through RAII wrappers
/// (embree_handles.h).
///
/// Geometry ids of the top-level scene (Frame::geomId): the terrain (when there is one), then
/// tree k at firstTreeGeomId() + k, then object k at firstObjectGeomId() + k. Every object is
/// its own Embree scene (one triangle geometry per MeshPart, geometry id = part index) instanced
/// with its world transform, so moving an object only changes its instance transform.
#include <embree3/rtcore.h>

#include <cstdint>
#include <glm/glm.hpp>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <warpcheck/raytrace/scene/scene_object.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

class Heightfield;
class HeightfieldTracer;
class Shader;
struct TreeInstance;

/// How the Embree scene is built and traced. The defaults are the watertight ground truth;
/// the switches exist to measure what each part costs and fixes (benchmarks, tests).
struct SceneBuildOptions {
  /// RTC_SCENE_FLAG_ROBUST on every Embree scene (terrain and tree prototypes): Embree's
  /// robust traversal and ray/triangle test, which stop most rays leaking through edges.
  bool robust = true;
  /// Re-trace terrain misses exactly (HeightfieldTracer; renderer.h says which rays).
  bool exactTerrainFallback = true;
};

class Scene {
 public:
  /// Loads, validates and builds a scene file (InputError on bad input).
  static Scene load(const std::string& path, const SceneBuildOptions& options = {});
  /// Builds a scene, reading every object's mesh file (InputError naming the file and the
  /// object's JSON path on bad input).
  explicit Scene(SceneDesc desc, const SceneBuildOptions& options = {});
  /// Builds a scene with its objects' meshes already in memory: meshes[k] is desc.objects[k]
  /// (InputError if the counts differ or a mesh is malformed: an index out of range, a
  /// non-finite position, UVs not one per position, a material or texture out of range).
  Scene(SceneDesc desc, std::vector<Mesh> meshes, const SceneBuildOptions& options = {});
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  ~Scene();

  const SceneDesc& desc() const;
  const std::string& name() const;
  uint64_t seed() const;
  /// The committed Embree scene, valid while this object lives.
  RTCScene handle() const;
  /// False for a scene of objects without a terrain (SceneDesc::hasTerrain): no heightfield,
  /// no exact terrain fallback, no forest.
  bool hasTerrain() const;
  /// Terrain height z = h(x, y) in metres of the traced surface: linear on the two triangles of
  /// each grid cell (Embree's quad split, Heightfield::heightAt), exact on grid vertices;
  /// clamps outside the terrain. NaN when the scene has no terrain.
  double terrainHeight(double x, double y) const;
  /// The terrain grid; an empty one (0 x 0, no heights) when the scene has no terrain.
  const Heightfield& heightfield() const;
  /// Number of terrain triangles and bytes of Embree geometry buffers for the terrain (0
  /// without a terrain).
  size_t terrainTriangleCount() const;
  size_t terrainGeometryBytes() const;
  /// Seconds spent building (commit) the Embree scene.
  double buildSeconds() const;

  /// Seconds spent generating the heightfield (noise or image decoding) and planting trees.
  double generateSeconds() const;
  /// The scene's shader, with the terrain albedo precomputed per grid vertex at build.
  const Shader& shader() const;
  /// Seconds spent precomputing the shader's vertex albedo (part of neither time above).
  double shadingSeconds() const;
  /// Bytes Embree holds for the whole scene after commit (geometry buffers and BVHs), from
  /// the device's memory monitor.
  size_t embreeBytes() const;
  /// Highest number of bytes Embree held while building (BVH builder temporaries included).
  size_t embreePeakBytes() const;
  /// Geometry id of the terrain in handle(); Frame::geomId holds it for terrain pixels.
  /// RTC_INVALID_GEOMETRY_ID when the scene has no terrain.
  unsigned terrainGeomId() const;
  /// Planted trees; tree k is the instance with geometry id firstTreeGeomId() + k.
  std::span<const TreeInstance> trees() const;
  unsigned firstTreeGeomId() const;
  /// True if `geomId` (as in Frame::geomId) is a tree instance.
  bool isTree(uint32_t geomId) const;
  /// The placed objects, in scene-file order; object k is the instance with geometry id
  /// firstObjectGeomId() + k.
  std::span<const SceneObject> objects() const;

  /// Moving objects (ObjectDesc::motion; object_motion.h) posed at `timeS` on the camera
  /// path's clock (frame k at k / fps). Only the moving objects' own top-level scene is
  /// committed again; the static world is never rebuilt. Not thread-safe: call it between
  /// traces, never during one. A scene starts at time 0. const: the only state a const Scene
  /// lets change is the time its moving objects are posed at (its geometry never changes).
  void setTime(double timeS) const;
  double time() const;
  /// True when some object moves; its instances live in dynamicHandle(), traced after handle().
  bool hasMovingObjects() const;
  /// The moving objects' committed top-level scene, or null when nothing moves.
  RTCScene dynamicHandle() const;
  /// World motion W_o = M_o(tk) · M_o(tb)⁻¹ per object channel value o (index 0: terrain and
  /// forest; o = k + 1: object k), the identity for everything static.
  std::vector<glm::dmat4> objectWorldMotions(double tb, double tk) const;
  unsigned firstObjectGeomId() const;
  /// The object index of `geomId` (as in Frame::geomId), or -1 if it is not an object.
  int objectIndex(uint32_t geomId) const;
  /// The `object` channel value of a pixel whose Frame::geomId is `geomId`: object index + 1,
  /// kTerrainObject for the terrain and trees, kSkyObject for kNoGeometry (sky).
  uint32_t objectChannel(uint32_t geomId) const { return objectIds().channel(geomId); }
  /// The object instances' geometry ids, for per-pixel look-ups.
  ObjectIdRange objectIds() const;
  /// Triangles of all objects' meshes (each counted once, however placed).
  size_t objectTriangleCount() const;
  /// Seconds spent reading the objects' mesh files (0 when the meshes were given).
  double meshLoadSeconds() const;
  /// The exact terrain traversal the renderer re-traces Embree's misses with, or null when
  /// SceneBuildOptions::exactTerrainFallback is off or the scene has no terrain.
  const HeightfieldTracer* exactTerrainFallback() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace warpcheck
