#pragma once
/// Forests (docs/design.md §1 "terrain and forests"): tree placement from a low-frequency zone mask
/// with a coverage fraction, and the few prototype meshes every tree instances (Embree
/// RTC_GEOMETRY_TYPE_INSTANCE over one prototype scene each).
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

class Heightfield;

/// One planted tree: its prototype is scaled uniformly by `heightM`, turned by `yawRad` about +z
/// and put with its trunk base at `base` (slightly below the ground so it never floats).
struct TreeInstance {
  glm::dvec3 base{0.0};
  double heightM = 0;
  double yawRad = 0;
  /// cos and sin of yawRad, computed once when the tree is planted: the instance transform
  /// and the renderer's normal rotation (one per tree hit) both use them.
  double cosYaw = 1, sinYaw = 0;
  uint32_t prototype = 0;
  float tint = 0;  ///< per-tree colour variation in [-1, 1]
};

/// A triangle mesh in the prototype's object space: unit height, trunk base at the origin.
struct PrototypeMesh {
  std::vector<glm::vec3> vertices;
  std::vector<glm::uvec3> triangles;
};

/// A tree prototype: trunk (a six-sided prism) and foliage (one or two closed cones), attached
/// to the prototype scene in this order, so geometry id 0 = trunk and 1 = foliage.
struct TreePrototype {
  PrototypeMesh trunk, foliage;
};

inline constexpr unsigned kTrunkGeomId = 0;
inline constexpr unsigned kFoliageGeomId = 1;

/// The fixed prototypes: a two-cone spruce, a slim one-cone fir and a broad one-cone tree.
const std::vector<TreePrototype>& treePrototypes();

/// Plants the forest: zones where the mask noise exceeds the (1 - coverage) quantile of its
/// values over the terrain, one jittered candidate per spacing_m cell, kept with probability
/// `density` on slopes up to max_slope_deg. Deterministic: every candidate draws from
/// hashMix(seed, cell), and the result is in row-major cell order for any thread count.
std::vector<TreeInstance> placeTrees(const ForestDesc& desc, const Heightfield& terrain);

/// The forest-zone mask value at (x, y) (low-frequency fBm, in [-1, 1]).
double forestMask(const ForestDesc& desc, double x, double y);

/// Object-to-world transform of a tree (uniform scale, yaw about +z, translation).
glm::dmat4 treeWorldFromObject(const TreeInstance& tree);

}  // namespace warpcheck
