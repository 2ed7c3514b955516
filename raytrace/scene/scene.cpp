#include <warpcheck/raytrace/scene/scene.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <optional>

#include <warpcheck/raytrace/scene/embree_handles.h>
#include <warpcheck/raytrace/scene/forest.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/scene/heightfield_tracer.h>
#include <warpcheck/raytrace/scene/mesh_loader.h>
#include <warpcheck/raytrace/scene/object_motion.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/shading.h>

namespace warpcheck {

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Grid cells per RTCGrid tile. Tiles share their border vertices through the common vertex
// buffer (startVertexID + stride), so the terrain stays watertight.
constexpr int kGridTileCells = 256;

void fillTerrainVertices(const Heightfield& hf, float* xyz) {
  for (int iy = 0; iy < hf.rows(); ++iy) {
    for (int ix = 0; ix < hf.cols(); ++ix) {
      float* v = xyz + 3 * (size_t(iy) * hf.cols() + ix);
      v[0] = float(ix * hf.cellM());
      v[1] = float(iy * hf.cellM());
      v[2] = hf.at(ix, iy);
    }
  }
}

// Reads every object's mesh file, in scene-file order (the first bad file is the one named).
std::vector<Mesh> loadObjectMeshes(const SceneDesc& desc) {
  std::vector<Mesh> meshes;
  meshes.reserve(desc.objects.size());
  for (const ObjectDesc& object : desc.objects) meshes.push_back(loadMesh(object, desc.file));
  return meshes;
}

}  // namespace

struct Scene::Impl {
  SceneDesc desc;
  SceneBuildOptions options;
  Heightfield heightfield;
  std::optional<HeightfieldTracer> tracer;  // refers to `heightfield`, which Impl pins
  std::vector<TreeInstance> trees;
  std::vector<SceneObject> objects;
  std::optional<Shader> shader;
  // Declared before the scenes: members are destroyed in reverse order and the scenes must be
  // released before their device.
  EmbreeDevice device;
  std::vector<EmbreeScene> prototypes;
  std::vector<EmbreeScene> objectScenes;  // object k's own scene, instanced once
  EmbreeScene top;
  // The moving objects' instances, in a top-level scene of their own: posing them for a new
  // time commits this small scene only, never the static world's (terrain, trees, static
  // objects). Traced after `top` by every ray (renderer.cpp).
  EmbreeScene dynamicTop;
  std::vector<size_t> movingObjects;  // indices into `objects`
  double timeS = 0;
  unsigned terrainGeomId = RTC_INVALID_GEOMETRY_ID, firstTreeGeomId = 0, firstObjectGeomId = 0;
  size_t terrainTriangles = 0, terrainBytes = 0, embreeBytes = 0, embreePeakBytes = 0;
  size_t objectTriangles = 0;
  double buildSeconds = 0, generateSeconds = 0, shadingSeconds = 0, meshLoadSeconds = 0;

  void build(std::vector<Mesh> meshes);
  void addTerrain();
  void addForest();
  void addObjects();
  void poseObjectAt(size_t k, double t);
  EmbreeScene newScene() const;
};

EmbreeScene Scene::Impl::newScene() const {
  EmbreeScene scene(device);
  // Robust mode for instanced prototypes too: the issue measured rays leaking through tree
  // mesh edges without it (a pixel seeing a farther tree).
  if (options.robust) rtcSetSceneFlags(scene.get(), RTC_SCENE_FLAG_ROBUST);
  return scene;
}

void Scene::Impl::addTerrain() {
  const Heightfield& hf = heightfield;
  const int cols = hf.cols(), rows = hf.rows();
  const size_t cells = size_t(cols - 1) * size_t(rows - 1);
  terrainTriangles = 2 * cells;
  const RTCGeometryType type =
      desc.terrain.geometry == TerrainGeometry::Grid    ? RTC_GEOMETRY_TYPE_GRID
      : desc.terrain.geometry == TerrainGeometry::Quads ? RTC_GEOMETRY_TYPE_QUAD
                                                        : RTC_GEOMETRY_TYPE_TRIANGLE;
  EmbreeGeometry geometry(device, type);
  auto* xyz = static_cast<float*>(rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          hf.vertexCount()));
  device.throwIfError("allocating the terrain vertex buffer");
  fillTerrainVertices(hf, xyz);
  terrainBytes = hf.vertexCount() * 3 * sizeof(float);
  auto vertex = [cols](int ix, int iy) { return unsigned(iy * cols + ix); };

  if (type == RTC_GEOMETRY_TYPE_GRID) {
    const int tilesX = (cols - 2) / kGridTileCells + 1, tilesY = (rows - 2) / kGridTileCells + 1;
    auto* grids = static_cast<RTCGrid*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_GRID, 0, RTC_FORMAT_GRID,
                                sizeof(RTCGrid), size_t(tilesX) * tilesY));
    device.throwIfError("allocating the terrain grid buffer");
    for (int ty = 0; ty < tilesY; ++ty) {
      for (int tx = 0; tx < tilesX; ++tx) {
        RTCGrid& g = grids[size_t(ty) * tilesX + tx];
        g.startVertexID = vertex(tx * kGridTileCells, ty * kGridTileCells);
        g.stride = unsigned(cols);
        g.width = uint16_t(std::min(kGridTileCells + 1, cols - tx * kGridTileCells));
        g.height = uint16_t(std::min(kGridTileCells + 1, rows - ty * kGridTileCells));
      }
    }
    terrainBytes += size_t(tilesX) * tilesY * sizeof(RTCGrid);
  } else if (type == RTC_GEOMETRY_TYPE_QUAD) {
    auto* quads = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), cells));
    device.throwIfError("allocating the terrain quad buffer");
    size_t k = 0;
    for (int iy = 0; iy + 1 < rows; ++iy) {
      for (int ix = 0; ix + 1 < cols; ++ix, k += 4) {
        quads[k] = vertex(ix, iy);
        quads[k + 1] = vertex(ix + 1, iy);
        quads[k + 2] = vertex(ix + 1, iy + 1);
        quads[k + 3] = vertex(ix, iy + 1);
      }
    }
    terrainBytes += cells * 4 * sizeof(unsigned);
  } else {
    auto* tris = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), 2 * cells));
    device.throwIfError("allocating the terrain triangle buffer");
    size_t k = 0;
    for (int iy = 0; iy + 1 < rows; ++iy) {
      for (int ix = 0; ix + 1 < cols; ++ix, k += 6) {
        // The same split as Embree's quads (v0 v1 v3, v2 v3 v1), see Heightfield::heightAt.
        const unsigned v0 = vertex(ix, iy), v1 = vertex(ix + 1, iy);
        const unsigned v2 = vertex(ix + 1, iy + 1), v3 = vertex(ix, iy + 1);
        const unsigned t[6] = {v0, v1, v3, v2, v3, v1};
        std::memcpy(tris + k, t, sizeof t);
      }
    }
    terrainBytes += 2 * cells * 3 * sizeof(unsigned);
  }
  terrainGeomId = geometry.commitAndAttach(top.get());
  device.throwIfError("creating the terrain geometry");
}

void Scene::Impl::addForest() {
  // One small scene per prototype (trunk = geometry 0, foliage = 1), instanced per tree.
  for (const TreePrototype& proto : treePrototypes()) {
    EmbreeScene scene = newScene();
    for (const PrototypeMesh* mesh : {&proto.trunk, &proto.foliage}) {
      EmbreeGeometry g(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            mesh->vertices.size()));
      auto* t = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(unsigned), mesh->triangles.size()));
      device.throwIfError("allocating a tree prototype");
      std::memcpy(v, mesh->vertices.data(), mesh->vertices.size() * sizeof(glm::vec3));
      std::memcpy(t, mesh->triangles.data(), mesh->triangles.size() * sizeof(glm::uvec3));
      g.commitAndAttach(scene.get());
    }
    rtcCommitScene(scene.get());
    device.throwIfError("committing a tree prototype");
    prototypes.push_back(std::move(scene));
  }
  firstTreeGeomId = terrainGeomId + 1;
  for (size_t k = 0; k < trees.size(); ++k) {
    EmbreeGeometry instance(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(instance.get(), prototypes[trees[k].prototype].get());
    const glm::dmat4 m = treeWorldFromObject(trees[k]);
    float xfm[12];
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) xfm[3 * c + r] = float(m[c][r]);
    rtcSetGeometryTransform(instance.get(), 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    // Attach with an explicit id so tree k is always geometry firstTreeGeomId + k.
    rtcCommitGeometry(instance.get());
    rtcAttachGeometryByID(top.get(), instance.get(), unsigned(firstTreeGeomId + k));
  }
  device.throwIfError("creating the tree instances");
}

void Scene::Impl::addObjects() {
  // After the terrain and the trees: their ids are unchanged by adding objects, so a scene
  // whose objects are out of view renders bit-identically to the one without them.
  firstObjectGeomId =
      desc.hasTerrain ? unsigned(terrainGeomId + 1 + trees.size()) : 0u;
  for (size_t k = 0; k < objects.size(); ++k) {
    objectScenes.push_back(buildObjectScene(device, objects[k], options.robust));
    const bool moves = objects[k].desc->motion.moves();
    if (moves) {
      if (dynamicTop.get() == nullptr) dynamicTop = newScene();
      movingObjects.push_back(k);
      poseObjectAt(k, 0.0);
    }
    // The same ids in either scene, so a hit's id names its object wherever it came from.
    attachObjectInstance(device, moves ? dynamicTop.get() : top.get(), objectScenes.back().get(),
                         objects[k], unsigned(firstObjectGeomId + k));
    objectTriangles += objects[k].mesh.triangleCount();
  }
}

void Scene::Impl::poseObjectAt(size_t k, double t) {
  const ObjectDesc& d = *objects[k].desc;
  const ObjectPose pose = objectPoseAt(d.transform, d.motion, t);
  setObjectPose(objects[k], pose.rotation, pose.translation, pose.scale);
}

void Scene::setTime(double timeS) const {
  Impl& s = *impl_;
  if (s.movingObjects.empty() || timeS == s.timeS) {
    s.timeS = timeS;
    return;
  }
  for (const size_t k : s.movingObjects) {
    s.poseObjectAt(k, timeS);
    RTCGeometry instance = rtcGetGeometry(s.dynamicTop.get(), unsigned(s.firstObjectGeomId + k));
    updateObjectInstance(s.device, instance, s.objects[k]);
  }
  rtcCommitScene(s.dynamicTop.get());
  s.device.throwIfError("posing the moving objects");
  s.timeS = timeS;
}

double Scene::time() const { return impl_->timeS; }
RTCScene Scene::dynamicHandle() const { return impl_->dynamicTop.get(); }
bool Scene::hasMovingObjects() const { return !impl_->movingObjects.empty(); }

std::vector<glm::dmat4> Scene::objectWorldMotions(double tb, double tk) const {
  std::vector<glm::dmat4> motions(impl_->objects.size() + 1, glm::dmat4(1.0));
  for (const size_t k : impl_->movingObjects) {
    const ObjectDesc& d = *impl_->objects[k].desc;
    motions[k + 1] = objectMotionBetween(d.transform, d.motion, tb, tk);
  }
  return motions;
}

Scene Scene::load(const std::string& path, const SceneBuildOptions& options) {
  return Scene(loadSceneDesc(path), options);
}

Scene::Scene(SceneDesc desc, const SceneBuildOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->desc = std::move(desc);
  impl_->options = options;
  const auto loadStart = std::chrono::steady_clock::now();
  std::vector<Mesh> meshes = loadObjectMeshes(impl_->desc);
  impl_->meshLoadSeconds = secondsSince(loadStart);
  impl_->build(std::move(meshes));
}

Scene::Scene(SceneDesc desc, std::vector<Mesh> meshes, const SceneBuildOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->desc = std::move(desc);
  impl_->options = options;
  if (meshes.size() != impl_->desc.objects.size()) {
    throw InputError(impl_->desc.file, "/objects",
                     fmt::format("{} meshes given for {} objects", meshes.size(),
                                 impl_->desc.objects.size()));
  }
  impl_->build(std::move(meshes));
}

void Scene::Impl::build(std::vector<Mesh> meshes) {
  // Every mesh is checked before anything is generated or built (docs/design.md §8).
  objects.reserve(meshes.size());
  for (size_t k = 0; k < meshes.size(); ++k)
    objects.push_back(placeObject(desc.objects[k], std::move(meshes[k]), desc.file));

  const auto generateStart = std::chrono::steady_clock::now();
  if (desc.hasTerrain) {
    heightfield = makeHeightfield(desc.terrain, desc.file);
    // A forest needs a terrain to stand on (the parser rejects one without).
    if (desc.forest) trees = placeTrees(*desc.forest, heightfield);
  }
  generateSeconds = secondsSince(generateStart);

  // Without a terrain the shader gets the empty heightfield: no terrain hit ever reads it.
  const auto shadingStart = std::chrono::steady_clock::now();
  shader.emplace(desc.shading, desc.seed(), heightfield, trees);
  shadingSeconds = secondsSince(shadingStart);

  const auto buildStart = std::chrono::steady_clock::now();
  top = newScene();
  if (desc.hasTerrain) addTerrain();
  if (!trees.empty()) addForest();
  if (!objects.empty()) addObjects();
  rtcCommitScene(top.get());
  if (dynamicTop.get() != nullptr) rtcCommitScene(dynamicTop.get());
  device.throwIfError("committing the scene");
  if (options.exactTerrainFallback && desc.hasTerrain) tracer.emplace(heightfield);
  buildSeconds = secondsSince(buildStart);
  embreeBytes = size_t(std::max<int64_t>(0, device.embreeBytes()));
  embreePeakBytes = size_t(std::max<int64_t>(0, device.peakEmbreeBytes()));
}

Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;
Scene::~Scene() = default;

const SceneDesc& Scene::desc() const { return impl_->desc; }
const std::string& Scene::name() const { return impl_->desc.name; }
uint64_t Scene::seed() const { return impl_->desc.seed(); }
RTCScene Scene::handle() const { return impl_->top.get(); }
bool Scene::hasTerrain() const { return impl_->desc.hasTerrain; }
double Scene::terrainHeight(double x, double y) const {
  return impl_->desc.hasTerrain ? impl_->heightfield.heightAt(x, y)
                                : std::numeric_limits<double>::quiet_NaN();
}
const Heightfield& Scene::heightfield() const { return impl_->heightfield; }
size_t Scene::terrainTriangleCount() const { return impl_->terrainTriangles; }
size_t Scene::terrainGeometryBytes() const { return impl_->terrainBytes; }
double Scene::buildSeconds() const { return impl_->buildSeconds; }
double Scene::generateSeconds() const { return impl_->generateSeconds; }
const Shader& Scene::shader() const { return *impl_->shader; }
double Scene::shadingSeconds() const { return impl_->shadingSeconds; }
size_t Scene::embreeBytes() const { return impl_->embreeBytes; }
size_t Scene::embreePeakBytes() const { return impl_->embreePeakBytes; }
unsigned Scene::terrainGeomId() const { return impl_->terrainGeomId; }
std::span<const TreeInstance> Scene::trees() const { return impl_->trees; }
unsigned Scene::firstTreeGeomId() const { return impl_->firstTreeGeomId; }
const HeightfieldTracer* Scene::exactTerrainFallback() const {
  return impl_->tracer ? &*impl_->tracer : nullptr;
}
std::span<const SceneObject> Scene::objects() const { return impl_->objects; }
unsigned Scene::firstObjectGeomId() const { return impl_->firstObjectGeomId; }
int Scene::objectIndex(uint32_t geomId) const {
  const Impl& s = *impl_;
  if (s.objects.empty() || geomId < s.firstObjectGeomId) return -1;
  const uint32_t k = geomId - s.firstObjectGeomId;
  return k < s.objects.size() ? int(k) : -1;
}
ObjectIdRange Scene::objectIds() const {
  return {impl_->firstObjectGeomId, uint32_t(impl_->objects.size())};
}
size_t Scene::objectTriangleCount() const { return impl_->objectTriangles; }
double Scene::meshLoadSeconds() const { return impl_->meshLoadSeconds; }
bool Scene::isTree(uint32_t geomId) const {
  return !impl_->trees.empty() && geomId >= impl_->firstTreeGeomId &&
         geomId - impl_->firstTreeGeomId < impl_->trees.size();
}

}  // namespace warpcheck
