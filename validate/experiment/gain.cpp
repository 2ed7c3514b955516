#include <warpcheck/validate/experiment/gain.h>

#include <algorithm>
#include <cmath>

namespace warpcheck {

long long depthImageWarpOps(const IntervalOps& interval) {
  return (long long)interval.warpedFrames * OpsModel::kDepthImageWarpOps;
}

long long linearizedFlowOps(const IntervalOps& interval) {
  if (interval.warpedFrames == 0) return 0;
  // Tx and Ty each have one scale factor (x or y only); the others one per coordinate.
  constexpr std::array<int, 6> kTermsPerDof{1, 1, 2, 2, 2, 2};
  int adds = 0, accelerationMuls = 0;
  for (size_t i = 0; i < 6; ++i) {
    if (interval.active[i]) adds += kTermsPerDof[i];
    if (interval.accelerated[i]) accelerationMuls += kTermsPerDof[i];
  }
  adds = std::min(adds, OpsModel::kMaxIncrementalAdds);
  const long long first = OpsModel::kDepthImageWarpOps + OpsModel::kSetupExtraOps;
  return first + (long long)(interval.warpedFrames - 1) * (adds + accelerationMuls);
}

double opsModelGain(const std::vector<IntervalOps>& intervals) {
  long long di = 0, lf = 0;
  for (const IntervalOps& interval : intervals) {
    di += depthImageWarpOps(interval);
    lf += linearizedFlowOps(interval);
  }
  return lf > 0 ? double(di) / double(lf) : NAN;
}

Gains computeGains(const std::vector<IntervalOps>& intervals, const WarpTimings& t) {
  Gains g;
  g.opsModel = opsModelGain(intervals);
  const double lf = t.incrementalLinearizedFlowS;
  g.measured = lf > 0 ? t.depthImageWarpS / lf : NAN;
  g.measuredVsIncrementalDi = lf > 0 ? t.incrementalDepthImageWarpS / lf : NAN;
  return g;
}

}  // namespace warpcheck
