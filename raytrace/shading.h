#pragma once
/// Shading for ground-truth frames that warps can be judged on (textured, never flat): albedo
/// from height and slope with procedural detail noise, coloured trees, one sun (Lambert, with
/// ray-traced shadows decided by the renderer), sky fill light and a sky gradient.
#include <cstdint>
#include <glm/glm.hpp>

#include <warpcheck/raytrace/scene_desc.h>

namespace warpcheck {

enum class SurfaceKind { Terrain, Trunk, Foliage };

/// What the shader needs to know about a hit.
struct SurfacePoint {
  glm::dvec3 position{0.0};          ///< world, metres
  glm::dvec3 normal{0.0, 0.0, 1.0};  ///< world, unit, facing the viewer
  SurfaceKind kind = SurfaceKind::Terrain;
  float tint = 0;  ///< per-tree colour variation in [-1, 1] (TreeInstance::tint)
};

class Shader {
 public:
  /// `minHeight`, `maxHeight`: terrain height range, for the height-dependent albedo.
  Shader(const ShadingDesc& desc, uint64_t seed, double minHeight, double maxHeight);

  /// Unit world direction towards the sun (azimuth clockwise from north, elevation up).
  glm::dvec3 sunDirection() const { return sun_; }
  /// Linear albedo of a surface point.
  glm::dvec3 albedo(const SurfacePoint& p) const;
  /// Linear radiance leaving a surface: albedo x (sun x max(0, n.l) x lit + ambient x sky
  /// visibility approximated by (1 + n.z) / 2).
  glm::dvec3 radiance(const SurfacePoint& p, bool sunVisible) const;
  /// Sky radiance along a world direction (gradient from horizon to zenith, a sun glow).
  glm::dvec3 sky(const glm::dvec3& direction) const;

 private:
  ShadingDesc desc_;
  uint64_t seed_;
  double minHeight_, heightRange_;
  glm::dvec3 sun_;
};

}  // namespace warpcheck
