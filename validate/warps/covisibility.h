#pragma once
/// Which pixels of a target frame a forward warp of the base frame *can* get right
/// (`warpcheck validate --images`, docs/validate-your-warp.md "Warped images").
#include <warpcheck/raytrace/render/camera.h>

#include <cstdint>
#include <span>
#include <vector>

namespace warpcheck {

class Scene;

/// Per target pixel 1 = covisible, 0 = disoccluded. A target pixel with a surface hit is
/// covisible when its surface point (from `targetDepth`) projects in front of the base camera,
/// inside the base image, and the segment from the base camera centre to it hits nothing
/// before it: the occlusion test of flow/ground_truth.h (markOcclusions, same tolerances) run
/// with the roles of the cameras swapped (groundTruthWithVisibility from target to base). A
/// sky pixel (depth +inf: a point at infinity) is covisible when its direction, rotated into
/// the base camera, lands inside the base image and a ray from the base camera centre along it
/// (kSkyReachM long) hits nothing: the base sees the same sky. Otherwise the base sees terrain
/// or trees there (or nothing: out of frame) and the sky pixel is disoccluded.
/// Deterministic for any thread count.
std::vector<uint8_t> covisibleFromBase(const Scene& scene, const Camera& base, const Camera& target,
                                       std::span<const float> targetDepth);

/// Per target pixel 1 where at least one base pixel centre lands: every base pixel (i, j)'s
/// centre (i + ½, j + ½) with its depth from `baseDepth` (a surface point; +inf: a direction),
/// moved rigidly into the target camera and projected, falls inside target pixel (⌊u⌋, ⌊v⌋)
/// when in front of it; occlusion is not tested (a lower bound on what a splat misses). A
/// covisible target pixel without one is a sub-pixel gap of the base sampling (foreshortened
/// crowns and slopes): even a perfect nearest-pixel splat has no colour for it.
std::vector<uint8_t> reachedByBaseCentres(const Camera& base, const Camera& target,
                                          std::span<const float> baseDepth);

/// Length of the sky visibility ray: beyond any scene (scenes are at most tens of km wide).
inline constexpr double kSkyReachM = 1e6;
/// Its start, as a share of kSkyReachM (1 mm): skips nothing a camera could be inside of.
inline constexpr float kSkyRayNear = 1e-9f;

}  // namespace warpcheck
