#pragma once
/// A terrain scene ready to trace: the parsed scene description, the heightfield, and the
/// committed Embree scene (terrain + instanced trees). Owns its Embree device and scene
/// through RAII wrappers (embree_handles.h).
#include <embree3/rtcore.h>

#include <memory>
#include <span>
#include <string>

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
  explicit Scene(SceneDesc desc, const SceneBuildOptions& options = {});
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  ~Scene();

  const SceneDesc& desc() const;
  const std::string& name() const;
  uint64_t seed() const;
  /// The committed Embree scene, valid while this object lives.
  RTCScene handle() const;
  /// Terrain height z = h(x, y) in metres of the traced surface: linear on the two triangles of
  /// each grid cell (Embree's quad split, Heightfield::heightAt), exact on grid vertices;
  /// clamps outside the terrain.
  double terrainHeight(double x, double y) const;
  const Heightfield& heightfield() const;
  /// Number of terrain triangles and bytes of Embree geometry buffers for the terrain.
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
  unsigned terrainGeomId() const;
  /// Planted trees; tree k is the instance with geometry id firstTreeGeomId() + k.
  std::span<const TreeInstance> trees() const;
  unsigned firstTreeGeomId() const;
  /// True if `geomId` (as in Frame::geomId) is a tree instance.
  bool isTree(uint32_t geomId) const;
  /// The exact terrain traversal the renderer re-traces Embree's misses with, or null when
  /// SceneBuildOptions::exactTerrainFallback is off.
  const HeightfieldTracer* exactTerrainFallback() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace warpcheck
