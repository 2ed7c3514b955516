#include <warpcheck/flow/commanded_motion.h>

#include <algorithm>
#include <cmath>

#include <warpcheck/flow/camera_path.h>

namespace warpcheck {

bool isAccelerated(double dp, double ddp, double pFirst) {
  return std::abs(ddp) > 1e-12 && std::abs(ddp) > 1e-6 * std::max(std::abs(dp), std::abs(pFirst));
}

CommandedMotion commandedMotion(const CameraPath& path, int base) {
  const int last = int(path.worldFromCamera.size()) - 1;
  CommandedMotion m;
  if (base + 1 > last) return m;
  const Motion p1 = relativeMotion(path, base, base + 1);
  const Motion p2 = base + 2 <= last ? relativeMotion(path, base, base + 2) : 2.0 * p1;
  const Motion p3 = base + 3 <= last ? relativeMotion(path, base, base + 3) : 3.0 * p1;
  m.pFirst = p1;
  m.dp = p2 - p1;
  const Motion ddp = p3 - 2.0 * p2 + p1;
  for (int i = 0; i < 6; ++i) m.ddp[i] = isAccelerated(m.dp[i], ddp[i], p1[i]) ? ddp[i] : 0.0;
  return m;
}

const char* linearizationRuleName(LinearizationRule rule) {
  switch (rule) {
    case LinearizationRule::kStart:
      return "start";
    case LinearizationRule::kEnd:
      return "end";
    case LinearizationRule::kHalf:
      break;
  }
  return "half";
}

}  // namespace warpcheck
