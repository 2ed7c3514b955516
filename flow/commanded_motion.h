#pragma once
/// The viewer's commanded motion as seen from a base frame, and the linearization point taken
/// from it (paper §4.1, docs/design.md §3). A renderer knows its own velocity and acceleration, so
/// the incremental models and p0 may use it; it is read off the camera path's next three poses
/// (not off the images, so it is no ground truth of the flow).
///
/// This is the rule of the `run`/`paper` sequences (validate/experiment/sequence.cpp); `dataset` uses it
/// too, so a dataset's di-incremental, lf-incremental and p0 match what `run` evaluates.
#include <warpcheck/flow/motion.h>

namespace warpcheck {

struct CameraPath;

/// p_n ≈ pFirst + (n−1)·dp + (n−1)(n−2)/2·ddp for the n-th frame after the base (n ≥ 1): the
/// (pFirst, dp, ddp) form the incremental models take (depth_image_warp.h, linearized_flow.h),
/// whose k-th next() call (k = 0, 1, …) is frame n = k + 1.
struct CommandedMotion {
  Motion pFirst, dp, ddp;
  /// The motion at n frames after the base (n may be fractional, e.g. half an interval).
  Motion at(double n) const { return pFirst + (n - 1) * dp + 0.5 * (n - 1) * (n - 2) * ddp; }
};

/// A DOF counts as accelerated when its second difference is not rounding noise: |ddp| above
/// 1e-12 absolute and above 1e-6 relative to max(|dp|, |pFirst|).
bool isAccelerated(double dp, double ddp, double pFirst);

/// The commanded motion from frame `base` of `path`: pFirst = p(base → base+1), dp and ddp the
/// first and second differences of p(base → base+1..base+3). Near the end of the path missing
/// poses are extrapolated at constant velocity (p2 = 2 p1, p3 = 3 p1); at the last frame all
/// three are zero. ddp is zeroed per DOF unless isAccelerated().
CommandedMotion commandedMotion(const CameraPath& path, int base);

/// Where in the expected refresh interval the linearized flow is linearized (docs/design.md §3):
/// at half of it (the paper's rule, §4.1: the error is smallest on average over the interval),
/// at its start (p0 = 0, the Jacobian at the identity) or at its end (exact at the last frame).
enum class LinearizationRule { kHalf, kStart, kEnd };

/// "half", "start", "end".
const char* linearizationRuleName(LinearizationRule rule);

/// The linearization point for an expected refresh interval of `expectedInterval` frames:
/// the commanded motion at the fraction of it that `rule` names.
inline Motion linearizationPoint(const CommandedMotion& command, double expectedInterval,
                                 LinearizationRule rule = LinearizationRule::kHalf) {
  // The start is the identity exactly, not the extrapolated at(0) (which is 0 only up to the
  // rounding of the poses' differences).
  if (rule == LinearizationRule::kStart) return Motion();
  return command.at((rule == LinearizationRule::kEnd ? 1.0 : 0.5) * expectedInterval);
}

}  // namespace warpcheck
