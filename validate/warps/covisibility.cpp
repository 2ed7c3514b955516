#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/validate/warps/covisibility.h>

#include <cmath>
#include <glm/glm.hpp>

namespace warpcheck {

std::vector<uint8_t> covisibleFromBase(const Scene& scene, const Camera& base, const Camera& target,
                                       std::span<const float> targetDepth) {
  const Intrinsics& in = target.intrinsics;
  const size_t n = size_t(in.pixelCount());
  // Flow from the target to the base, with the visibility classes seen from the base camera.
  FlowField toBase;
  groundTruthWithVisibility(scene, target, base, targetDepth, toBase);
  std::vector<uint8_t> covisible(n);
  std::vector<uint32_t> sky;  // sky pixels landing inside the base image, in index order
  for (size_t k = 0; k < n; ++k) {
    const auto cls = PixelClass(toBase.mask[k]);
    covisible[k] = cls == PixelClass::Visible;
    if (cls != PixelClass::Sky) continue;
    // Where the sky direction lands in the base image (NaN when behind the base camera).
    const double u = double(k % size_t(in.width)) + 0.5 + double(toBase.u[k]);
    const double v = double(k / size_t(in.width)) + 0.5 + double(toBase.v[k]);
    if (u >= 0 && u < in.width && v >= 0 && v < in.height) sky.push_back(uint32_t(k));
  }
  std::vector<glm::vec3> directions(sky.size());
  const glm::dmat3 worldFromTarget(target.worldFromCamera);
  for (size_t s = 0; s < sky.size(); ++s) {
    const size_t k = sky[s];
    const glm::dvec3 d =
        target.directionAt(double(k % size_t(in.width)) + 0.5, double(k / size_t(in.width)) + 0.5);
    directions[s] = glm::vec3(glm::normalize(worldFromTarget * d) * kSkyReachM);
  }
  std::vector<float> tHit(sky.size());
  traceSegments(scene, base.position(), directions, kSkyRayNear, tHit);
  for (size_t s = 0; s < sky.size(); ++s) covisible[sky[s]] = std::isinf(tHit[s]);
  return covisible;
}

std::vector<uint8_t> reachedByBaseCentres(const Camera& base, const Camera& target,
                                          std::span<const float> baseDepth) {
  const Intrinsics& in = base.intrinsics;
  const size_t n = size_t(in.pixelCount());
  std::vector<uint8_t> reached(size_t(target.intrinsics.pixelCount()));
  if (baseDepth.size() != n) return reached;
  const glm::dmat4 targetFromBase = glm::inverse(target.worldFromCamera) * base.worldFromCamera;
  const glm::dmat3 rotation(targetFromBase);
  for (size_t k = 0; k < n; ++k) {
    const double z = baseDepth[k];
    if (!(z > 0)) continue;
    const glm::dvec3 d =
        base.directionAt(double(k % size_t(in.width)) + 0.5, double(k / size_t(in.width)) + 0.5);
    const glm::dvec3 q = std::isinf(z) ? rotation * d : glm::dvec3(targetFromBase * glm::dvec4(z * d, 1.0));
    if (!(q.z > 0)) continue;
    const glm::dvec2 uv = target.project(q);
    if (!(uv.x >= 0 && uv.y >= 0 && uv.x < target.intrinsics.width &&
          uv.y < target.intrinsics.height)) {
      continue;
    }
    reached[size_t(uv.y) * size_t(target.intrinsics.width) + size_t(uv.x)] = 1;
  }
  return reached;
}

}  // namespace warpcheck
