#pragma once
/// Shading for ground-truth frames that warps can be judged on (textured, never flat): albedo
/// from height and slope with procedural detail noise, coloured trees, one sun (Lambert, with
/// ray-traced shadows decided by the renderer), sky fill light and a sky gradient.
///
/// What the image metrics need (docs/raytrace-notes.md "Shading"): a view-independent
/// (Lambertian) radiance that is a deterministic function of the surface point, textured at
/// every scale down to a few pixels. Within that, the look is chosen for speed: the terrain's
/// low-frequency albedo is precomputed per grid vertex when the scene is built and
/// interpolated at a hit, which adds only one fine value-noise lookup.
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include <warpcheck/raytrace/io/huge_page_allocator.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

class Heightfield;
struct TreeInstance;

/// Mesh: a scene object's triangle, whose albedo (material base colour x texture at the hit's
/// UV, SceneObject::albedo) the renderer looks up and hands over.
enum class SurfaceKind { Terrain, Trunk, Foliage, Mesh };

/// What the shader needs to know about a hit.
struct SurfacePoint {
  glm::dvec3 position{0.0};          ///< world, metres
  glm::dvec3 normal{0.0, 0.0, 1.0};  ///< world, unit, facing the viewer
  SurfaceKind kind = SurfaceKind::Terrain;
  float tint = 0;  ///< per-tree colour variation in [-1, 1] (TreeInstance::tint)
  glm::vec3 meshAlbedo{0.0f};  ///< linear albedo of a Mesh hit (used for SurfaceKind::Mesh only)
};

/// What shading needs of one tree instance, 12 bytes instead of TreeInstance's 64, so the
/// records a frame's tree hits read stay in cache: the yaw's cos and sin rounded to float
/// (the renderer turns Embree's float normal with them) and the tint.
struct TreeLook {
  float cosYaw = 1, sinYaw = 0, tint = 0;
};

/// The hits of one 16-ray packet as structures of arrays, for Shader::radiancePacket: the
/// same inputs as SurfacePoint (position x and y only: the albedo ignores the height) plus
/// whether the sun is visible. Only the lanes whose bit is set in `lanes` are read.
struct HitPacket {
  static constexpr int kLanes = 16;
  uint32_t lanes = 0;
  alignas(64) double x[kLanes], y[kLanes];
  alignas(64) double nx[kLanes], ny[kLanes], nz[kLanes];  ///< unit, facing the viewer
  float tint[kLanes];
  float albedoR[kLanes], albedoG[kLanes], albedoB[kLanes];  ///< SurfacePoint::meshAlbedo
  SurfaceKind kind[kLanes];
  bool sunVisible[kLanes];
};

/// Per-lane RGB of a packet (radiancePacket, skyPacket), structure of arrays.
struct RgbPacket {
  alignas(64) double r[HitPacket::kLanes], g[HitPacket::kLanes], b[HitPacket::kLanes];
};

class Shader {
 public:
  /// Precomputes the terrain's low-frequency albedo at every vertex of `terrain` (parallel
  /// over rows; every vertex depends only on its own inputs, so the result is identical for
  /// any thread count). The shader keeps no reference to `terrain`.
  /// Also keeps a TreeLook per tree of `trees` (same order).
  Shader(const ShadingDesc& desc, uint64_t seed, const Heightfield& terrain,
         std::span<const TreeInstance> trees = {});

  /// Unit world direction towards the sun (azimuth clockwise from north, elevation up).
  glm::dvec3 sunDirection() const { return sun_; }

  /// The low-frequency terrain albedo evaluated directly at a point of height z whose upward
  /// unit normal is `up`: meadow to dry grass with height, soil patches, rock on slopes, times
  /// the coarse detail octaves. This is the function sampled at the grid vertices.
  glm::dvec3 terrainBaseAlbedo(double x, double y, double z, const glm::dvec3& up) const;
  /// The precomputed base albedo of vertex (ix, iy): terrainBaseAlbedo at the vertex with the
  /// vertex normal from central differences of the heights.
  glm::vec3 vertexAlbedo(int ix, int iy) const {
    return vertexAlbedo_[size_t(iy) * size_t(cols_) + size_t(ix)];
  }
  /// Bilinear interpolation of the vertex albedo over the grid cell containing (x, y)
  /// (clamped to the grid): continuous across cell edges, exact at vertices.
  glm::dvec3 interpolatedBaseAlbedo(double x, double y) const;
  /// Per-hit detail factor 1 + strength x fine value noise at detail_scale_m, the only noise
  /// evaluated per hit: it carries the texture below the grid spacing.
  double fineDetail(double x, double y) const;
  /// Value noise in [-1, 1] with unit feature size (quintic fade like valueNoise) over a
  /// seeded lattice table that repeats every kFineLatticeSide units: four table reads instead
  /// of four hashes, and the repeat (512 m at the default 2 m scale) is hidden under the
  /// coarse octaves and soil patches, which do not repeat.
  double fineNoise(double x, double y) const;
  static constexpr int kFineLatticeSide = 256;

  /// Linear albedo of a surface point: interpolated base x fine detail on the terrain; trunks
  /// brown, foliage dark green with the tree's tint, both x fine detail; a mesh's own albedo
  /// (material x texture, no procedural detail: the asset's texture is its detail).
  glm::dvec3 albedo(const SurfacePoint& p) const;
  /// Linear radiance leaving a surface: albedo x (sun x max(0, n.l) x lit + ambient x sky
  /// visibility approximated by (1 + n.z) / 2).
  glm::dvec3 radiance(const SurfacePoint& p, bool sunVisible) const;
  /// Sky radiance along a world direction (gradient from horizon to zenith, a sun glow).
  glm::dvec3 sky(const glm::dvec3& direction) const;

  /// radiance() of every lane of `hits`, bit for bit, in passes over the 16 lanes: where each
  /// lane reads, then every table read of every lane (so the cache misses of all lanes
  /// overlap), then the arithmetic. Lanes outside hits.lanes are left unset.
  void radiancePacket(const HitPacket& hits, RgbPacket& out) const;
  /// sky() of the float directions (a ray packet's, 16 lanes) of the lanes whose bit is set
  /// in `lanes`, bit for bit.
  void skyPacket(uint32_t lanes, const float* dx, const float* dy, const float* dz,
                 RgbPacket& out) const;

  /// The shading record of tree k (TreeInstance order).
  const TreeLook& treeLook(size_t k) const { return treeLooks_[k]; }

  /// Bytes of the precomputed vertex albedo, fine-noise lattice and tree records.
  size_t bytes() const {
    return vertexAlbedo_.size() * sizeof(glm::vec3) + fineLattice_.size() * sizeof(float) +
           treeLooks_.size() * sizeof(TreeLook);
  }

 private:
  ShadingDesc desc_;
  uint64_t seed_;
  double minHeight_, heightRange_;
  glm::dvec3 sun_;
  int cols_ = 0, rows_ = 0;
  double cellM_ = 1;
  // Row-major, south row first, like the heights; on huge pages (27 MB on the default scene,
  // read at random: docs/raytrace-notes.md "Shading").
  std::vector<glm::vec3, HugePageAllocator<glm::vec3>> vertexAlbedo_;
  std::vector<float> fineLattice_;       // kFineLatticeSide^2 lattice values in [-1, 1]
  std::vector<TreeLook> treeLooks_;
};

}  // namespace warpcheck
