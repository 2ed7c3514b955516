#pragma once
/// The linearized flow (paper §3.2, eqs. 5–10, with docs/design.md §3's corrected scale factors):
/// a first-order expansion of the depth-image warp around a motion p0,
///   x̃ = x'(p0) + J(p0)(p − p0) = OP + J p,   OP = x'(p0) − J(p0) p0,
/// with the ten non-zero entries of the 2×6 Jacobian J (A, B, C at p0):
///   ∂x'/∂Tx = f²/(Z C)          ∂y'/∂Ty = f²/(Z C)
///   ∂x'/∂Tz = −f² A/(Z C²)      ∂y'/∂Tz = −f² B/(Z C²)
///   ∂x'/∂Ωx = −f A y/C²         ∂y'/∂Ωx = −f²/C − f B y/C²
///   ∂x'/∂Ωy =  f²/C + f A x/C²  ∂y'/∂Ωy =  f B x/C²
///   ∂x'/∂Ωz = −f y/C            ∂y'/∂Ωz =  f x/C
/// (the paper's printed eqs. 6, 8 and 10 have errors; see docs/design.md §3).
#include <glm/glm.hpp>

#include <array>
#include <span>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {

/// The full 2×6 Jacobian of (x', y') with respect to p at p0, row-major: entries 0–5 are
/// ∂x'/∂(Tx, Ty, Tz, Ωx, Ωy, Ωz), entries 6–11 are ∂y'/∂(…). Entries 1 (∂x'/∂Ty) and 6
/// (∂y'/∂Tx) are always 0; the translation entries are 0 for Z = +inf. NaN if C(p0) ≤ 0 or Z
/// is not positive. Double precision, for tests and sparse predictors.
std::array<double, 12> scaleFactors(double x, double y, double Z, double f, const Motion& p0);

/// The twelve per-pixel parameters of paper eqs. 7 and 9 as SoA float arrays (row-major,
/// width × height each). `opx`/`opy` are stored in *flow* form: OP − (x, y), so the flow is
/// u = opx + Σ J_x p and v = opy + Σ J_y p directly. Pixels whose linearization point is
/// invalid (C(p0) ≤ 0, Z not positive) hold NaN in every array.
struct LinearizedFlow {
  Intrinsics intrinsics;
  Motion p0;  ///< the linearization point
  std::vector<float> opx, opy;
  std::vector<float> dxTx, dxTz, dxWx, dxWy, dxWz;  ///< ∂x'/∂(Tx, Tz, Ωx, Ωy, Ωz)
  std::vector<float> dyTy, dyTz, dyWx, dyWy, dyWz;  ///< ∂y'/∂(Ty, Tz, Ωx, Ωy, Ωz)

  size_t pixelCount() const { return opx.size(); }
  /// Bytes of per-pixel state (12 floats per pixel).
  size_t bytes() const { return 12 * sizeof(float) * pixelCount(); }
};

/// Computes the twelve parameters at p0 (double arithmetic, stored as float). Throws
/// InputError if fx != fy or the depth size does not match the intrinsics.
LinearizedFlow linearize(const Intrinsics& intrinsics, std::span<const float> depth,
                         const Motion& p0);
/// The same into an existing LinearizedFlow, reusing its buffers when the size matches: at
/// every refresh this saves allocating, zero-filling and page-faulting 48 bytes per pixel,
/// which costs more than the computation itself at 1920x1080.
void linearize(const Intrinsics& intrinsics, std::span<const float> depth, const Motion& p0,
               LinearizedFlow& out);

/// General evaluation x̃ = OP + J p as flow (10 mul + 10 add per pixel); `out` is allocated
/// to the image size, its mask left empty.
void evaluate(const LinearizedFlow& lf, const Motion& p, FlowField& out);

/// Incremental evaluation over p_k = p_first + k·dp + k(k−1)/2·ddp (k-th call to next()
/// writes frame k): x̃_{k+1} = x̃_k + J Δp_k with Δp_k = dp + k·ddp. Per pixel and frame:
/// 2 adds under constant velocity (J dp is folded into one per-pixel increment, which covers
/// the paper's "≤ 8 additions"), 4 adds with a constant second difference. No multiplications
/// after construction.
///
/// Float accumulation bound: after k frames the flow carries at most k roundings of ½ ulp of
/// max |u| plus k roundings of the increment: |Δu| ≲ k · 2⁻²⁴ · (max|u| + k |J dp| + k² |J ddp|)
/// ≈ 30 · 6e-8 · 30 px ≈ 5e-5 px for 30 frames of flows below 30 px (docs/flow-notes.md).
class IncrementalLinearizedFlow {
 public:
  IncrementalLinearizedFlow() = default;
  IncrementalLinearizedFlow(const LinearizedFlow& lf, const Motion& pFirst, const Motion& dp,
                            const Motion& ddp = Motion());
  /// Starts a new sequence (frame 0), reusing the buffers when the image size is unchanged.
  void reset(const LinearizedFlow& lf, const Motion& pFirst, const Motion& dp,
             const Motion& ddp = Motion());

  /// Writes the flow of the current frame into `out` and advances one frame.
  void next(FlowField& out);
  int frame() const { return frame_; }
  Motion motionAt(int k) const;

 private:
  int width_ = 0, height_ = 0;
  Motion pFirst_, dp_, ddp_;
  bool accelerated_ = false;
  int frame_ = 0;
  std::vector<float> u_, v_, du_, dv_, ddu_, ddv_;
};

}  // namespace warpcheck
