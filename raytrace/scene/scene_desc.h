#pragma once
/// The scene file (docs/design.md §5, docs/raytrace-notes.md): a strictly validated JSON description
/// of the terrain (procedural fractal noise or a heightmap image), optional forests, objects
/// (meshes from files) and the shading. Parsing only checks the JSON; heightmap and mesh files
/// are read when the Scene is built.
#include <array>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace warpcheck {

/// Largest terrain grid accepted, checked before anything is allocated: 8193 vertices per side
/// and 2^25 vertices in all (about 400 MB of heights plus Embree geometry).
inline constexpr int kMaxTerrainSide = 8193;
inline constexpr long long kMaxTerrainVertices = 1LL << 25;

/// How the terrain is handed to Embree; chosen by measurement (tests/bench/bench_render.cpp,
/// docs/raytrace-notes.md). All three split each grid cell along the same diagonal, so
/// Scene::terrainHeight() is exact for each.
enum class TerrainGeometry { Grid, Triangles, Quads };

/// "terrain": {"type": "procedural", ...}: seeded fractal value noise (fBm).
struct ProceduralTerrainDesc {
  uint64_t seed = 0;
  double sizeXM = 0, sizeYM = 0;  ///< "size_m": [east-west, south-north] extent
  double cellM = 0;               ///< "cell_m": grid spacing
  double amplitudeM = 0;          ///< "amplitude_m": height scale of the normalised fBm
  double baseHeightM = 0;         ///< "base_height_m": added to every height
  double wavelengthM = 0;         ///< "wavelength_m": feature size of the first octave
  int octaves = 0;                ///< "octaves"
  double lacunarity = 2.0;        ///< "lacunarity": wavelength divisor per octave
  double gain = 0.5;              ///< "gain": amplitude factor per octave
};

/// "terrain": {"type": "heightmap", ...}: height = offset + scale x stored value, column i at
/// x = i * cell_m, row 0 the north edge (row r at y = (rows - 1 - r) * cell_m).
struct HeightmapTerrainDesc {
  std::string file;          ///< as written in the scene file
  std::string resolvedPath;  ///< relative paths resolved against the scene file's directory
  double cellM = 0;
  double heightOffsetM = 0;
  double heightScaleM = 1;
};

struct TerrainDesc {
  enum class Type { Procedural, Heightmap } type = Type::Procedural;
  ProceduralTerrainDesc procedural;
  HeightmapTerrainDesc heightmap;
  TerrainGeometry geometry = TerrainGeometry::Grid;  ///< "geometry" (optional)
};

/// "forest" (optional): zones where a low-frequency noise mask exceeds the quantile that gives
/// `coverage`; inside them one candidate tree per jittered grid cell of `spacing_m`.
struct ForestDesc {
  uint64_t seed = 0;
  double coverage = 0.4;         ///< "coverage": fraction of the terrain area in forest zones
  double maskWavelengthM = 800;  ///< "mask_wavelength_m": size of the forest zones
  double spacingM = 10;          ///< "spacing_m": jittered-grid cell, one candidate per cell
  double density = 0.8;          ///< "density": probability a candidate in a zone is planted
  double minHeightM = 8, maxHeightM = 22;  ///< "height_m": [min, max] tree height
  double maxSlopeDeg = 35;                 ///< "max_slope_deg": no trees on steeper ground
};

/// "shading" (optional): one sun, a sky gradient, albedo from height/slope plus detail noise.
struct ShadingDesc {
  double sunAzimuthDeg = 135;   ///< "sun_azimuth_deg": 0 = north, clockwise (like heading)
  double sunElevationDeg = 35;  ///< "sun_elevation_deg": above the horizon, (0, 90]
  std::array<double, 3> sunRgb{2.6, 2.45, 2.2};           ///< "sun_rgb": irradiance multiplier
  std::array<double, 3> ambientRgb{0.30, 0.34, 0.42};     ///< "ambient_rgb": sky fill light
  std::array<double, 3> skyZenithRgb{0.18, 0.32, 0.65};   ///< "sky_zenith_rgb"
  std::array<double, 3> skyHorizonRgb{0.70, 0.78, 0.88};  ///< "sky_horizon_rgb"
  double detailStrength = 0.35;  ///< "detail_strength": contrast of the detail texture, [0, 1]
  double detailScaleM = 2.0;     ///< "detail_scale_m": finest detail wavelength
};

/// "rotation_xyzw" must have |q| within this of 1 (it is then normalised).
inline constexpr double kUnitQuaternionTolerance = 1e-6;
/// "scale" is in (0, kMaxObjectScale].
inline constexpr double kMaxObjectScale = 1e6;
/// Most entries in "objects" (each one a mesh file read when the Scene is built).
inline constexpr size_t kMaxSceneObjects = 100000;

/// An object's file axes: "up_axis" "y" (glTF's rule; a file point (x, y, z) is placed at
/// (x, −z, y)) or "z" (as is).
enum class UpAxis { Y, Z };

/// "transform": the pose at time 0; world point = translation + R(q) · (scale · p), p in z-up
/// object space (after the up-axis conversion).
struct ObjectTransform {
  std::array<double, 3> translationM{0, 0, 0};   ///< "translation_m"
  std::array<double, 4> rotationXyzw{0, 0, 0, 1};  ///< "rotation_xyzw": unit (normalised)
  double scale = 1;                                ///< "scale": in (0, kMaxObjectScale]
};

/// "motion"."keyframes"[k]: an absolute pose (the keys of "transform") at `time_s`.
struct ObjectKeyframe {
  double timeS = 0;
  ObjectTransform pose;
};

/// "motion" of an object; absent = Static.
///  - Velocity: "linear_m_s" moves the origin, "angular_deg_s" rotates about the object's
///    origin, both in world axes; "transform" is the pose at t = 0:
///    translation(t) = translation + v·t, R(t) = exp(t·[ω]×) · R(q).
///  - Keyframes: "keyframes" (strictly increasing time_s) replace "transform": translation and
///    scale interpolated linearly, rotation by slerp (shortest arc); before the first and after
///    the last key the pose holds.
struct ObjectMotion {
  enum class Kind { Static, Velocity, Keyframes } kind = Kind::Static;
  std::array<double, 3> linearMS{0, 0, 0};     ///< "linear_m_s"
  std::array<double, 3> angularDegS{0, 0, 0};  ///< "angular_deg_s"
  std::vector<ObjectKeyframe> keyframes;       ///< "keyframes"
  bool moves() const { return kind != Kind::Static; }
};

/// "objects"[k]: a mesh read from `file` by assimp (mesh_loader.h), placed by `transform`.
struct ObjectDesc {
  std::string name;          ///< "name": unique within the scene
  std::string file;          ///< "file" as written
  std::string resolvedPath;  ///< relative paths resolved against the scene file's directory
  UpAxis upAxis = UpAxis::Y;  ///< "up_axis"
  ObjectTransform transform;  ///< "transform"
  ObjectMotion motion;        ///< "motion" (optional: static; object_motion.h)
  std::string jsonPath;       ///< "/objects/k", for messages about this object
};

struct SceneDesc {
  std::string file;         ///< the scene file (for messages); empty for in-memory descriptions
  std::string name;         ///< "name", default: the file's stem
  std::string description;  ///< "description" (optional free text)
  /// "terrain" is optional once a scene has objects; without it hasTerrain is false and
  /// `terrain` holds its defaults (no heightfield is built).
  bool hasTerrain = true;
  TerrainDesc terrain;
  std::optional<ForestDesc> forest;  ///< needs a terrain
  std::vector<ObjectDesc> objects;   ///< "objects" (optional), in file order
  ShadingDesc shading;

  /// The scene's seed for metadata: the procedural terrain seed, else the forest seed, else 0.
  uint64_t seed() const;
};

class JsonObject;

/// Reads and checks a "transform" object (or a keyframe's transform keys): translation within
/// ±kMaxCoordinateM, rotation_xyzw a unit quaternion within kUnitQuaternionTolerance
/// (normalised), scale in (0, kMaxObjectScale]; then finish() (unknown keys are errors).
ObjectTransform parseObjectTransform(JsonObject o);

/// Parses and strictly validates a scene description (InputError naming `file`, the JSON path,
/// the value and the rule). Reads no other file.
SceneDesc parseSceneDesc(const nlohmann::json& json, const std::string& file);

/// Loads and parses a scene file.
SceneDesc loadSceneDesc(const std::string& path);

}  // namespace warpcheck
