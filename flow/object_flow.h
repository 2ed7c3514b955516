#pragma once
/// Exact ground truth with moving objects (issue "Moving objects"; docs/design.md §3, §5).
///
/// A base pixel whose ray hits object O at time t_b at world point X moves with O:
/// X' = W_O X with W_O = M_O(t_k) · M_O(t_b)⁻¹; its flow is the projection of X' in camera k
/// minus the base pixel centre, its scene flow X' − X (in base-camera axes). The static world
/// (terrain, forest, objects without motion) has W = identity and takes exactly the static path
/// (groundTruthFlow), so a scene whose objects do not move gives bit-identical results.
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include <warpcheck/flow/flow_field.h>
#include <warpcheck/raytrace/render/camera.h>

namespace warpcheck {

/// The world motion of every object channel value between two times: worldMotion[o] for
/// object channel value o (0 = terrain and forest, o = k + 1 object k; docs/formats.md
/// `object`). worldMotion[0] is the identity; a value past the end is static too.
struct PairObjectMotion {
  std::vector<glm::dmat4> worldMotion;
  /// W_o, the identity for o = 0, o past the end, or the sky value.
  const glm::dmat4& of(uint32_t objectValue) const;
  /// True when W_o is not exactly the identity.
  bool moves(uint32_t objectValue) const;
  bool anyMoves() const;
};

/// Per-pixel scene flow X' − X in base-camera axes (metres), NaN for sky.
struct SceneFlow {
  int width = 0, height = 0;
  std::vector<float> x, y, z;
};

/// groundTruthFlow (flow/ground_truth.h) with each pixel's surface point moving with its
/// object (baseObject: the base frame's object channel, one value per pixel). Pixels on a
/// moving object take the same dense kernel with targetFromBase = kFromWorld · W_O ·
/// worldFromBase, so the class rules (behind, out of frame, sky) are the static ones.
void groundTruthFlowWithObjects(const Intrinsics& intr, std::span<const float> baseDepth,
                                std::span<const uint32_t> baseObject,
                                const glm::dmat4& worldFromBase, const glm::dmat4& worldFromTarget,
                                const PairObjectMotion& motion, FlowField& out);

/// X' − X per pixel in base-camera axes: 0 on the static world, NaN for sky (Z = +inf).
void sceneFlowOf(const Intrinsics& intr, std::span<const float> baseDepth,
                 std::span<const uint32_t> baseObject, const glm::dmat4& worldFromBase,
                 const PairObjectMotion& motion, SceneFlow& out);

/// The world point of base pixel k after its object's motion: W_O · worldFromBase · P_b.
glm::dvec3 movedWorldPoint(const Camera& base, std::span<const float> baseDepth,
                           std::span<const uint32_t> baseObject, const PairObjectMotion& motion,
                           size_t k);

}  // namespace warpcheck
