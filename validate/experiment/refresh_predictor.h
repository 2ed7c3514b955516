#pragma once
/// Closed-loop refresh control predicts the mean error of the next frame without ground truth
/// (docs/design.md §4): from the base depth, the linearization point p0 and the commanded motion p
/// of that frame only. Two predictors, both evaluated on a sparse pixel sample (every
/// `stride`-th pixel in x and y, offset stride/2, finite depth only — the `all` set less the
/// pixels the sample skips):
/// - sample: the depth-image warp (paper eqs. 3–4) against the linearized flow at p, i.e. the
///   linearization error measured on the sample;
/// - bound: the analytic second-order bound ½ Σ_jk |Δ_j||Δ_k| mean|H_jk| with Δ = p − p0 and H
///   the Hessians of x' and y' (A, B, C are affine in p, so H_jk = f(2A c_j c_k/C³ −
///   (a_j c_k + a_k c_j)/C²)), precomputed at the refresh: 36 multiply-adds per frame.
/// Both add the small-rotation error's second-order term, which needs no ground truth either:
/// exp([Ω]×) − (I + [Ω]×) ≈ ½[Ω]×², projected at each sample pixel (independent of depth).
#include <array>
#include <span>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {

struct ErrorPrediction {
  double linearizationPx = 0;  ///< predicted mean |DI − LF|
  double smallRotationPx = 0;  ///< predicted mean |GT − DI| (second-order term)
  /// Predicted mean total error; mean|a + b| ≤ mean|a| + mean|b|.
  double totalPx() const { return linearizationPx + smallRotationPx; }
};

class RefreshPredictor {
 public:
  RefreshPredictor(const Intrinsics& intrinsics, std::span<const float> baseDepth, const Motion& p0,
                   int stride);

  ErrorPrediction sample(const Motion& p) const;
  ErrorPrediction bound(const Motion& p) const;
  size_t sampleCount() const { return points_.size(); }

 private:
  struct SamplePoint {
    double x, y, Z;
    double warpedX0, warpedY0;  ///< x'(p0), y'(p0)
    std::array<double, 12> J;   ///< scaleFactors at p0
  };
  double smallRotationTerm(const Motion& p) const;
  double f_ = 0;
  Motion p0_;
  std::vector<SamplePoint> points_;
  std::array<double, 36> meanAbsHessianX_{}, meanAbsHessianY_{};
};

}  // namespace warpcheck
