#pragma once
/// Exact ground-truth flow from base depth and the true rigid transform, with the visibility
/// classes of docs/design.md §3 "Ground truth" and §5 (mask values).
///
/// Per pixel (double maths): u = i + 0.5, x = u − cx; P_b = (x Z/fx, y Z/fy, Z);
/// P_k = R P_b + t (R, t from `targetFromBase`, no small-rotation approximation);
/// target (u_k, v_k) = (fx X_k/Z_k + cx, fy Y_k/Z_k + cy); flow = target − source.
/// Base and target share the same intrinsics.
#include <glm/glm.hpp>
#include <span>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/scene/exact_fallback.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/vector_isa.h>

namespace warpcheck {

class Scene;
struct PairObjectMotion;

/// Fills `out` (resized to the image, mask included) with the exact reprojection flow.
///
/// Classes, in order of precedence:
/// - Sky (Z = +inf): the direction (x/fx, y/fy, 1) is rotated only (translation vanishes at
///   infinity). The flow is defined and given; it is NaN only if the rotated direction does
///   not point in front of the target camera (the mask stays Sky).
/// - Behind (Z_k <= 0): the point is not in front of the target camera; flow NaN.
/// - OutOfFrame: the target position (u_k, v_k) lies outside [0, W) x [0, H); flow given.
/// - Visible otherwise. (Occlusion needs the scene: see markOcclusions.)
///
/// Depth must be > 0 or +inf at every pixel; InputError (naming the pixel and value)
/// otherwise. `baseDepth.size()` must be W*H. Deterministic for any thread count.
void groundTruthFlow(const Intrinsics& intr, std::span<const float> baseDepth,
                     const glm::dmat4& targetFromBase, FlowField& out);

namespace detail {
/// groundTruthFlow with a chosen vector kernel (vector_isa.h: 2 doubles per register with SSE2,
/// 4 with AVX2, 8 with AVX-512; Best = activeVectorIsa()). All give bit-identical results;
/// exposed so tests and bench_flow can check and quote each. RuntimeFailure if `isa` is not
/// available here.
void groundTruthFlowWith(VectorIsa isa, const Intrinsics& intr, std::span<const float> baseDepth,
                         const glm::dmat4& targetFromBase, FlowField& out);
}  // namespace detail

/// Occlusion test options.
///
/// Why relTol = 1e-3 (relative to the target-camera-to-point distance d): the base depth and the
/// occlusion ray are both traced by Embree in float with world coordinates at km scale, so the
/// reconstructed point P and the ray origin each carry an absolute error of about
/// 2^-24 * |coordinate| ≈ 0.3 mm at 5 km (plus the depth's own float rounding, ~6e-8 d). A ray
/// that grazes the surface at angle θ turns a perpendicular error δ into an along-ray error
/// δ / sin θ: with δ = 1 mm and θ = 1° that is 6 cm, ≤ 1e-3 d for every d ≥ 60 m, and the
/// surface self-hit at t ≈ 1 is not counted. In the other direction, 1e-3 d is 1 cm at 10 m and
/// 1 m at 1 km, well below the terrain cell size (metres) and tree sizes, so a real occluder
/// — a ridge, block or tree at least a cell in front of the point — is still found. Closer,
/// grazing configurations (d < 60 m at θ < 1°) can rarely self-occlude; raise relTol for them.
/// Measured on hills.json: self hits stay below 1e-4 d, occluders sit at >= 1e-3 d, with no hit
/// in between (docs/groundtruth-notes.md; asserted by tests/flow/test_ground_truth.cpp).
struct OcclusionOptions {
  double relTol = 1e-3;  ///< hits at t < 1 − relTol (t = 1 at the point) occlude
  float tNear = 1e-6f;   ///< segment start, in units of the segment (skips t ≈ 0 only)
};

/// Marks Visible pixels of `inout` (produced by groundTruthFlow for base → target) as Occluded
/// when a segment traced from the TARGET camera centre towards the base pixel's world point
/// P = worldFromBase · P_b hits the scene before it (t < 1 − relTol). Other classes are left as
/// they are (an OutOfFrame pixel stays OutOfFrame whatever its visibility); flow is unchanged.
/// Returns how many segments the exact terrain fallback re-traced (traceSegments) and, as
/// `hits`, how many of them it found occluded (not its self-hits at t >= 1 - relTol).
/// With moving objects (flow/object_flow.h), `baseObject` (the base frame's object channel) and
/// `motion` move each pixel's point to X' = W_O P first; the scene must then be posed at the
/// target's time (the caller's part: Scene at t_k).
ExactFallbackCounts markOcclusions(const Scene& scene, const Camera& base, const Camera& target,
                                   std::span<const float> baseDepth, FlowField& inout,
                                   const OcclusionOptions& options = {},
                                   std::span<const uint32_t> baseObject = {},
                                   const PairObjectMotion* motion = nullptr);

/// groundTruthFlow with targetFromBase = inverse(target pose) · base pose, then
/// markOcclusions (whose fallback counts it returns). Base and target intrinsics must be
/// equal (InputError otherwise).
ExactFallbackCounts groundTruthWithVisibility(const Scene& scene, const Camera& base,
                                              const Camera& target,
                                              std::span<const float> baseDepth, FlowField& out,
                                              const OcclusionOptions& options = {});

}  // namespace warpcheck
