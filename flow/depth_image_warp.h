#pragma once
/// The depth-image warp (McMillan's 3D warp with the small-rotation operator; paper eqs. 1–4,
/// docs/design.md §3), per frame and incrementally.
///
/// Per pixel, with image-plane coordinates x = u − cx, y = v − cy (pixel centre u = i + 0.5)
/// and f = fx = fy:
///   A = x − Ωz y + f Ωy + Tx f/Z      x' = f A / C
///   B = y + Ωz x − f Ωx + Ty f/Z      y' = f B / C
///   C = Ωx y − Ωy x + f + Tz f/Z
/// and the flow is (x' − x, y' − y). Z = +inf (sky) makes the translation terms vanish
/// (f/Z = 0); C ≤ 0 (the point ends up behind the camera) and Z ≤ 0 or NaN give NaN flow.
#include <bit>
#include <cstdint>
#include <glm/glm.hpp>
#include <limits>
#include <span>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {

namespace detail {
/// The motion-dependent parts of paper eq. 4 (A = x + a, B = y + b, C = f + c) and the flow
/// numerators N_u = f A − x C = f a − x c, N_v = f b − y c (so u = x' − x = N_u / C). All of
/// them are linear in p (zero at p = 0), which the incremental forms rely on. q = f/Z (0 for
/// sky); p in docs/design.md §3 order. Always inline: the dense loops vectorise, and compile for
/// the vector ISA of their caller (vector_isa.h).
template <class T>
struct WarpTerms {
  T a, b, c, nu, nv;
};
template <class T>
[[gnu::always_inline]] inline WarpTerms<T> warpTerms(T x, T y, T q, T f, const T* p) {
  WarpTerms<T> t;
  t.a = -p[5] * y + f * p[4] + p[0] * q;
  t.b = p[5] * x - f * p[3] + p[1] * q;
  t.c = p[3] * y - p[4] * x + p[2] * q;
  t.nu = f * t.a - x * t.c;
  t.nv = f * t.b - y * t.c;
  return t;
}

// Validity tests on float bit patterns: a float compare may raise FE_INVALID on NaN, and under
// the default -ftrapping-math GCC then refuses to if-convert (vectorise) the per-pixel select.
// An integer compare of the bits is exception-free: a float is > 0 (or +inf, or a NaN with
// clear sign, which propagates NaN anyway) exactly when its bits as int32 are > 0.
[[gnu::always_inline]] inline int32_t positiveMask(float x) {
  return -int32_t(std::bit_cast<int32_t>(x) > 0);
}
/// `value` where `mask` is all ones, NaN where it is zero.
[[gnu::always_inline]] inline float valueOrNan(float value, int32_t mask) {
  constexpr int32_t kNanBits = std::bit_cast<int32_t>(std::numeric_limits<float>::quiet_NaN());
  return std::bit_cast<float>((std::bit_cast<int32_t>(value) & mask) | (kNanBits & ~mask));
}
}  // namespace detail

/// Checks what every dense flow model needs: fx == fy (paper eq. 2 has one focal length) and
/// a depth buffer of exactly width × height values. Throws InputError otherwise.
void checkFlowModelInputs(const Intrinsics& intrinsics, size_t depthCount);

/// Sizes `out` for a dense model that writes every u, v value: reuses its buffers when the
/// size already matches (no refill: a model pass then touches each output byte once) and
/// leaves the mask empty.
void prepareFlowOutput(FlowField& out, int width, int height);

/// Target image-plane position (x', y') of image point (x, y) at depth Z under motion p
/// (paper eqs. 3–4), in double; NaN when C ≤ 0 or Z is not positive. For tests and sparse
/// predictors.
glm::dvec2 depthImageWarpPoint(double x, double y, double Z, double f, const Motion& p);

/// Dense depth-image warp of a whole depth image (row-major, width × height floats, metres,
/// +inf = sky). Writes flow u, v (pixels, target − source) into `out` (allocated to the
/// image size; its mask is left empty). Throws InputError if fx != fy or the depth size does
/// not match the intrinsics. Each pixel is independent: deterministic under any thread count.
void depthImageWarp(const Intrinsics& intrinsics, std::span<const float> depth, const Motion& p,
                    FlowField& out);

/// The depth-image warp evaluated incrementally over a sequence of motions with constant
/// first difference (and optionally constant second difference): the k-th call to next()
/// (k = 0, 1, …) writes the flow for p_k = p_first + k·dp + k(k−1)/2·ddp.
///
/// A, B, C are affine in p, and so are N_u = f A − x C = (x' − x) C and N_v = f B − y C, so
/// the state (N_u, N_v, c = C − f) advances by per-pixel constant deltas: per pixel and frame
/// 3 adds (+3 under acceleration), C = f + c (1 add), one reciprocal and 2 multiplications.
/// Keeping N_u (∝ the flow) and c (∝ the motion) instead of A and C keeps float rounding
/// relative to the flow rather than to x ~ W/2 and f.
///
/// Float accumulation bound: after k frames each state value carries at most k rounding
/// errors of ½ ulp of its largest magnitude reached, plus k times the rounding of its delta,
/// so |Δu| ≲ k · 2⁻²³ · (max_k |N_u| + |u| max_k |c|) / C ≈ k · 1.2e-7 · (|u|max + |u| |c|/f);
/// for 30 frames and flows below 30 px this is ≤ ~1e-4 px and typically √k times smaller
/// (docs/flow-notes.md).
class IncrementalDepthImageWarp {
 public:
  IncrementalDepthImageWarp() = default;
  IncrementalDepthImageWarp(const Intrinsics& intrinsics, std::span<const float> depth,
                            const Motion& pFirst, const Motion& dp, const Motion& ddp = Motion());
  /// Starts a new sequence (frame 0), reusing the buffers when the image size is unchanged.
  void reset(const Intrinsics& intrinsics, std::span<const float> depth, const Motion& pFirst,
             const Motion& dp, const Motion& ddp = Motion());

  /// Writes the flow of the current frame into `out` and advances one frame.
  void next(FlowField& out);
  /// Index k of the frame the next call to next() writes.
  int frame() const { return frame_; }
  /// The motion p_k of frame k under this object's (p_first, dp, ddp).
  Motion motionAt(int k) const;

 private:
  Intrinsics intrinsics_;
  Motion pFirst_, dp_, ddp_;
  bool accelerated_ = false;
  int frame_ = 0;
  // Per-pixel state and its first and (if accelerated) second differences, SoA.
  std::vector<float> nu_, nv_, c_;
  std::vector<float> dnu_, dnv_, dc_;
  std::vector<float> ddnu_, ddnv_, ddc_;
};

}  // namespace warpcheck
