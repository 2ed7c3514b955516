#pragma once
/// Computational gain of the linearized flow over the depth-image warp (docs/design.md §4),
/// each reported by name:
/// - `ops_model`: the paper's §3.4 operation counts (multiplications and divisions counted
///   alike, as are additions and subtractions);
/// - `measured`: wall-clock of the warp evaluations over the sequence, depth-image warp per
///   frame vs linearized flow (setup at each refresh + incremental evaluation);
/// - `measured_vs_incremental_di`: the same against the incremental depth-image warp, the
///   honest strong baseline (docs/design.md §3).
#include <array>
#include <vector>

namespace warpcheck {

/// Paper §3.4 operation counts per pixel.
struct OpsModel {
  static constexpr int kDepthImageWarpOps = 13 + 9;  ///< eqs. 3–4 per frame, optimised
  static constexpr int kSetupExtraOps = 34 + 9;      ///< the 12 parameters, at a refresh
  static constexpr int kMaxIncrementalAdds = 8;      ///< "a maximum of 8 additions"
};

/// One base frame and the frames warped from it.
struct IntervalOps {
  int warpedFrames = 0;               ///< frames displayed by warping (base+1 … next base−1)
  std::array<bool, 6> active{};       ///< DOFs with non-zero motion (docs/design.md §3 order)
  std::array<bool, 6> accelerated{};  ///< DOFs whose per-frame step changes
};

/// Operations per pixel of the depth-image warp over an interval: 22 per warped frame.
long long depthImageWarpOps(const IntervalOps& interval);

/// Operations per pixel of the linearized flow over an interval: the first warped frame
/// computes A, B, C and the scale factors (22 + 43); every later frame adds one term per
/// active scale factor (1 for Tx, Ty; 2 for Tz, Ωx, Ωy, Ωz; at most 8) plus 2 multiplications
/// per accelerated DOF (1 for Tx, Ty) — paper §3.4.
long long linearizedFlowOps(const IntervalOps& interval);

/// Σ depth-image ops / Σ linearized-flow ops over all intervals (NaN if nothing is warped).
double opsModelGain(const std::vector<IntervalOps>& intervals);

/// The paper's own single-DOF rule, Table 3: gain = refresh interval / 3 (shown beside ours).
inline double paperRuleGain(double refreshInterval) { return refreshInterval / 3.0; }

/// Wall-clock seconds of the warp evaluations of one sequence (minimum over repeats, summed
/// over intervals).
struct WarpTimings {
  double depthImageWarpS = 0;             ///< per-frame eqs. 3–4 for every warped frame
  double incrementalDepthImageWarpS = 0;  ///< A, B, C advanced by adds
  double linearizedFlowS = 0;             ///< setup + general evaluation OP + J p
  double incrementalLinearizedFlowS = 0;  ///< setup + adds-only evaluation
};

struct Gains {
  double opsModel = 0, measured = 0, measuredVsIncrementalDi = 0;
};

Gains computeGains(const std::vector<IntervalOps>& intervals, const WarpTimings& timings);

}  // namespace warpcheck
