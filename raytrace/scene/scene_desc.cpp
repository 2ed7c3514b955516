#include <warpcheck/raytrace/scene/scene_desc.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <map>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/raytrace/scene/object_motion.h>
#include <warpcheck/raytrace/render/camera.h>

namespace warpcheck {

namespace {

// Sizes and heights beyond these are certainly typos (documented in docs/raytrace-notes.md).
constexpr double kMaxExtentM = 1e6;
constexpr double kMaxHeightM = 1e5;

std::array<double, 3> rgb(JsonObject& o, std::string_view key, std::array<double, 3> fallback) {
  if (!o.has(key)) return fallback;
  const auto v = o.numbers(key, 3, Range::closed(0.0, 1000.0));
  return {v[0], v[1], v[2]};
}

/// A file named in the scene: relative paths are relative to the scene file's directory.
std::string resolveAgainstScene(const std::string& file, const std::string& sceneFile) {
  const std::filesystem::path p(file);
  return p.is_relative() && !sceneFile.empty()
             ? (std::filesystem::path(sceneFile).parent_path() / p).string()
             : file;
}

TerrainGeometry parseGeometry(JsonObject& o) {
  const std::string g = o.choice("geometry", {"grid", "triangles", "quads"}, "grid");
  if (g == "triangles") return TerrainGeometry::Triangles;
  if (g == "quads") return TerrainGeometry::Quads;
  return TerrainGeometry::Grid;
}

ProceduralTerrainDesc parseProcedural(JsonObject& o) {
  ProceduralTerrainDesc p;
  p.seed = o.seed("seed", 0);
  const auto size = o.numbers("size_m", 2, Range{0.0, kMaxExtentM, true, false});
  p.sizeXM = size[0];
  p.sizeYM = size[1];
  p.cellM = o.number("cell_m", Range{0.0, kMaxExtentM, true, false});
  // Vertex count per side is ceil(size / cell) + 1; check it before anything is allocated.
  for (int axis = 0; axis < 2; ++axis) {
    const double cells = std::ceil(size[axis] / p.cellM - 1e-9);
    if (cells + 1 > kMaxTerrainSide) {
      o.fail("cell_m",
             fmt::format("size_m[{}] / cell_m = {} / {} gives {} vertices per side, above "
                         "the cap of {}",
                         axis, size[axis], p.cellM, cells + 1, kMaxTerrainSide));
    }
  }
  const double vx = std::ceil(p.sizeXM / p.cellM - 1e-9) + 1;
  const double vy = std::ceil(p.sizeYM / p.cellM - 1e-9) + 1;
  if (vx * vy > double(kMaxTerrainVertices)) {
    o.fail("cell_m",
           fmt::format("{} x {} vertices is above the cap of {}", vx, vy, kMaxTerrainVertices));
  }
  p.amplitudeM = o.number("amplitude_m", Range::closed(0.0, kMaxHeightM));
  p.baseHeightM = o.number("base_height_m", 0.0, Range::closed(-kMaxHeightM, kMaxHeightM));
  p.wavelengthM = o.number("wavelength_m", Range{0.0, kMaxExtentM, true, false});
  p.octaves = int(o.integer("octaves", 1, 16));
  p.lacunarity = o.number("lacunarity", 2.0, Range::closed(1.1, 4.0));
  p.gain = o.number("gain", 0.5, Range{0.0, 1.0, true, true});
  return p;
}

HeightmapTerrainDesc parseHeightmap(JsonObject& o, const std::string& sceneFile) {
  HeightmapTerrainDesc h;
  h.file = o.string("file");
  if (h.file.empty()) o.fail("file", "must not be empty");
  h.resolvedPath = resolveAgainstScene(h.file, sceneFile);
  h.cellM = o.number("cell_m", Range{0.0, kMaxExtentM, true, false});
  h.heightOffsetM = o.number("height_offset_m", 0.0, Range::closed(-kMaxHeightM, kMaxHeightM));
  h.heightScaleM = o.number("height_scale_m", 1.0, Range::closed(-kMaxHeightM, kMaxHeightM));
  return h;
}

TerrainDesc parseTerrain(JsonObject o, const std::string& sceneFile) {
  TerrainDesc t;
  const std::string type = o.choice("type", {"procedural", "heightmap"});
  t.geometry = parseGeometry(o);
  if (type == "procedural") {
    t.type = TerrainDesc::Type::Procedural;
    t.procedural = parseProcedural(o);
  } else {
    t.type = TerrainDesc::Type::Heightmap;
    t.heightmap = parseHeightmap(o, sceneFile);
  }
  o.finish();
  return t;
}

ForestDesc parseForest(JsonObject o, uint64_t defaultSeed) {
  ForestDesc f;
  f.seed = o.seed("seed", defaultSeed);
  f.coverage = o.number("coverage", f.coverage, Range::closed(0.0, 1.0));
  f.maskWavelengthM =
      o.number("mask_wavelength_m", f.maskWavelengthM, Range{0.0, kMaxExtentM, true, false});
  // Below 2 m the trees would overlap heavily and a 6 km scene would hold millions of instances.
  f.spacingM = o.number("spacing_m", f.spacingM, Range::closed(2.0, 1000.0));
  f.density = o.number("density", f.density, Range::closed(0.0, 1.0));
  if (o.has("height_m")) {
    const auto h = o.numbers("height_m", 2, Range{0.0, 200.0, true, false});
    if (h[1] < h[0]) {
      o.fail("height_m", fmt::format("[{}, {}]: max must not be below min", h[0], h[1]));
    }
    f.minHeightM = h[0];
    f.maxHeightM = h[1];
  }
  f.maxSlopeDeg = o.number("max_slope_deg", f.maxSlopeDeg, Range::closed(0.0, 90.0));
  o.finish();
  return f;
}

ShadingDesc parseShading(JsonObject o) {
  ShadingDesc s;
  s.sunAzimuthDeg = o.number("sun_azimuth_deg", s.sunAzimuthDeg, Range::closed(-360.0, 360.0));
  s.sunElevationDeg =
      o.number("sun_elevation_deg", s.sunElevationDeg, Range{0.0, 90.0, true, false});
  s.sunRgb = rgb(o, "sun_rgb", s.sunRgb);
  s.ambientRgb = rgb(o, "ambient_rgb", s.ambientRgb);
  s.skyZenithRgb = rgb(o, "sky_zenith_rgb", s.skyZenithRgb);
  s.skyHorizonRgb = rgb(o, "sky_horizon_rgb", s.skyHorizonRgb);
  s.detailStrength = o.number("detail_strength", s.detailStrength, Range::closed(0.0, 1.0));
  s.detailScaleM = o.number("detail_scale_m", s.detailScaleM, Range{0.0, 1e4, true, false});
  o.finish();
  return s;
}

}  // namespace

ObjectTransform parseObjectTransform(JsonObject o) {
  ObjectTransform t;
  if (o.has("translation_m")) {
    const auto v = o.numbers("translation_m", 3, Range::closed(-kMaxCoordinateM, kMaxCoordinateM));
    t.translationM = {v[0], v[1], v[2]};
  }
  if (o.has("rotation_xyzw")) {
    const auto q = o.numbers("rotation_xyzw", 4, Range::closed(-2.0, 2.0));
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(std::abs(norm - 1.0) <= kUnitQuaternionTolerance)) {
      o.fail("rotation_xyzw",
             fmt::format("[{}, {}, {}, {}] has |q| = {:.9g}: must be a unit quaternion "
                         "(|q| within {:g} of 1)",
                         q[0], q[1], q[2], q[3], norm, kUnitQuaternionTolerance));
    }
    t.rotationXyzw = {q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
  }
  t.scale = o.number("scale", 1.0, Range{0.0, kMaxObjectScale, true, false});
  o.finish();
  return t;
}

namespace {

ObjectDesc parseObject(JsonObject o, const std::string& sceneFile) {
  ObjectDesc d;
  d.jsonPath = o.path();
  d.name = o.string("name");
  if (d.name.empty()) o.fail("name", "must not be empty");
  d.file = o.string("file");
  if (d.file.empty()) o.fail("file", "must not be empty");
  d.resolvedPath = resolveAgainstScene(d.file, sceneFile);
  d.upAxis = o.choice("up_axis", {"y", "z"}, "y") == "z" ? UpAxis::Z : UpAxis::Y;
  if (o.has("transform")) d.transform = parseObjectTransform(o.object("transform"));
  if (o.has("motion")) {
    JsonObject motion = o.object("motion");
    d.motion = parseObjectMotion(motion);
  }
  o.finish();
  return d;
}

std::vector<ObjectDesc> parseObjects(JsonObject& scene, const std::string& sceneFile) {
  const nlohmann::json& list = scene.raw("objects");
  if (!list.is_array()) {
    scene.fail("objects", fmt::format("expected an array of objects, got {}", shortDump(list)));
  }
  if (list.size() > kMaxSceneObjects) {
    scene.fail("objects",
               fmt::format("{} objects, above the cap of {}", list.size(), kMaxSceneObjects));
  }
  std::vector<ObjectDesc> objects;
  std::map<std::string, size_t> byName;
  for (size_t k = 0; k < list.size(); ++k) {
    const std::string path = fmt::format("{}/{}", scene.pathOf("objects"), k);
    objects.push_back(parseObject(JsonObject(list[k], scene.file(), path), sceneFile));
    const auto [it, fresh] = byName.emplace(objects.back().name, k);
    if (!fresh) {
      throw InputError(scene.file(), path + "/name",
                       fmt::format("\"{}\" is already the name of {}/{}: names must be unique",
                                   objects.back().name, scene.pathOf("objects"), it->second));
    }
  }
  return objects;
}

}  // namespace

uint64_t SceneDesc::seed() const {
  if (hasTerrain && terrain.type == TerrainDesc::Type::Procedural) return terrain.procedural.seed;
  return forest ? forest->seed : 0;
}

SceneDesc parseSceneDesc(const nlohmann::json& json, const std::string& file) {
  JsonObject o(json, file);
  SceneDesc d;
  d.file = file;
  // The file's stem is the natural default ("hills" for hills.json).
  const std::string stem = std::filesystem::path(file).stem().string();
  d.name = o.has("name") || stem.empty() ? o.string("name") : o.string("name", stem);
  if (d.name.empty()) o.fail("name", "must not be empty");
  d.description = o.string("description", "");
  if (o.has("objects")) d.objects = parseObjects(o, file);
  // The terrain is optional once there are objects; a scene of nothing is an error.
  d.hasTerrain = o.has("terrain") || d.objects.empty();
  if (d.hasTerrain && !o.has("terrain")) {
    o.fail("terrain", "missing required key (a scene needs a terrain, objects, or both)");
  }
  if (d.hasTerrain) d.terrain = parseTerrain(o.object("terrain"), file);
  // Without an explicit forest seed, derive one from the terrain seed so that a procedural scene
  // is fully determined by one number.
  const uint64_t forestSeed =
      d.terrain.type == TerrainDesc::Type::Procedural ? d.terrain.procedural.seed + 1 : 1;
  if (o.has("forest")) {
    if (!d.hasTerrain) o.fail("forest", "needs a terrain (trees stand on it)");
    d.forest = parseForest(o.object("forest"), forestSeed);
  }
  if (o.has("shading")) d.shading = parseShading(o.object("shading"));
  o.finish();
  return d;
}

SceneDesc loadSceneDesc(const std::string& path) {
  return parseSceneDesc(loadJsonFile(path), path);
}

}  // namespace warpcheck
