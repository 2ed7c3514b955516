#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/raytrace/input_error.h>
#include <warpcheck/validate/covisibility.h>

#include <cmath>

namespace warpcheck {

std::vector<uint8_t> covisibleFromBase(const Scene& scene, const Camera& base, const Camera& target,
                                       std::span<const float> targetDepth,
                                       std::span<const float> baseDepth) {
  const Intrinsics& in = target.intrinsics;
  const size_t n = size_t(in.pixelCount());
  if (baseDepth.size() != n) {
    throw InputError("", "base depth",
                     "has " + std::to_string(baseDepth.size()) + " values for " +
                         std::to_string(n) + " pixels");
  }
  // Flow from the target to the base, with the visibility classes seen from the base camera.
  FlowField toBase;
  groundTruthWithVisibility(scene, target, base, targetDepth, toBase);
  std::vector<uint8_t> covisible(n);
  for (size_t k = 0; k < n; ++k) {
    const auto cls = PixelClass(toBase.mask[k]);
    if (cls == PixelClass::Visible) {
      covisible[k] = 1;
    } else if (cls == PixelClass::Sky) {
      // Where the sky direction lands in the base image (NaN when behind the base camera).
      const double u = double(k % size_t(in.width)) + 0.5 + double(toBase.u[k]);
      const double v = double(k / size_t(in.width)) + 0.5 + double(toBase.v[k]);
      const bool inside = u >= 0 && u < in.width && v >= 0 && v < in.height;  // false for NaN
      covisible[k] = inside && std::isinf(baseDepth[size_t(v) * size_t(in.width) + size_t(u)]);
    }
  }
  return covisible;
}

}  // namespace warpcheck
