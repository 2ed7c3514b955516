#include <warpcheck/flow/object_flow.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

const glm::dmat4 kIdentity(1.0);
constexpr uint32_t kSkyObject = 0xFFFFFFFFu;

void checkObjectSize(const Intrinsics& intr, std::span<const uint32_t> baseObject) {
  if (baseObject.size() != size_t(intr.pixelCount()))
    throw InputError("", "baseObject",
                     fmt::format("{} object values for a {}x{} image (need width*height)",
                                 baseObject.size(), intr.width, intr.height));
}

/// The object values present in the frame that move, in increasing order.
std::vector<uint32_t> movingObjectsIn(std::span<const uint32_t> baseObject,
                                      const PairObjectMotion& motion) {
  std::vector<uint8_t> present(motion.worldMotion.size(), 0);
  for (const uint32_t o : baseObject)
    if (o < present.size()) present[o] = 1;
  std::vector<uint32_t> moving;
  for (uint32_t o = 1; o < present.size(); ++o)
    if (present[o] && motion.moves(o)) moving.push_back(o);
  return moving;
}

}  // namespace

const glm::dmat4& PairObjectMotion::of(uint32_t objectValue) const {
  return objectValue < worldMotion.size() ? worldMotion[objectValue] : kIdentity;
}

bool PairObjectMotion::moves(uint32_t objectValue) const {
  return objectValue != 0 && objectValue != kSkyObject && of(objectValue) != kIdentity;
}

bool PairObjectMotion::anyMoves() const {
  for (uint32_t o = 1; o < worldMotion.size(); ++o)
    if (moves(o)) return true;
  return false;
}

void groundTruthFlowWithObjects(const Intrinsics& intr, std::span<const float> baseDepth,
                                std::span<const uint32_t> baseObject,
                                const glm::dmat4& worldFromBase, const glm::dmat4& worldFromTarget,
                                const PairObjectMotion& motion, FlowField& out) {
  groundTruthFlow(intr, baseDepth, targetFromBase(worldFromBase, worldFromTarget), out);
  checkObjectSize(intr, baseObject);
  const std::vector<uint32_t> moving = movingObjectsIn(baseObject, motion);
  if (moving.empty()) return;
  const glm::dmat4 targetFromWorld = glm::inverse(worldFromTarget);
  FlowField scratch;
  // One dense pass per moving object in view: the kernel's class rules stay the only ones, and
  // a frame rarely shows more than a few moving objects (docs/groundtruth-notes.md measures it).
  for (const uint32_t o : moving) {
    groundTruthFlow(intr, baseDepth, targetFromWorld * motion.of(o) * worldFromBase, scratch);
    for (size_t k = 0; k < baseObject.size(); ++k) {
      if (baseObject[k] != o) continue;
      out.u[k] = scratch.u[k];
      out.v[k] = scratch.v[k];
      out.mask[k] = scratch.mask[k];
    }
  }
}

void sceneFlowOf(const Intrinsics& intr, std::span<const float> baseDepth,
                 std::span<const uint32_t> baseObject, const glm::dmat4& worldFromBase,
                 const PairObjectMotion& motion, SceneFlow& out) {
  checkObjectSize(intr, baseObject);
  if (baseDepth.size() != baseObject.size())
    throw InputError("", "baseDepth", fmt::format("{} depth values for {} object values",
                                                  baseDepth.size(), baseObject.size()));
  const size_t n = baseObject.size();
  out.width = intr.width;
  out.height = intr.height;
  out.x.assign(n, 0.0f);
  out.y.assign(n, 0.0f);
  out.z.assign(n, 0.0f);
  const glm::dmat4 baseFromWorld = glm::inverse(worldFromBase);
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  for (size_t k = 0; k < n; ++k) {
    const double z = baseDepth[k];
    if (std::isinf(z)) {
      out.x[k] = out.y[k] = out.z[k] = kNaN;
      continue;
    }
    if (!motion.moves(baseObject[k])) continue;
    const double u = double(k % size_t(intr.width)) + 0.5, v = double(k / size_t(intr.width)) + 0.5;
    const glm::dvec3 pBase((u - intr.cx) / intr.fx * z, (v - intr.cy) / intr.fy * z, z);
    // X' − X in base axes: baseFromWorld · W · worldFromBase · P_b − P_b.
    const glm::dmat4 g = baseFromWorld * motion.of(baseObject[k]) * worldFromBase;
    const glm::dvec3 moved(g * glm::dvec4(pBase, 1.0));
    out.x[k] = float(moved.x - pBase.x);
    out.y[k] = float(moved.y - pBase.y);
    out.z[k] = float(moved.z - pBase.z);
  }
}

glm::dvec3 movedWorldPoint(const Camera& base, std::span<const float> baseDepth,
                           std::span<const uint32_t> baseObject, const PairObjectMotion& motion,
                           size_t k) {
  const Intrinsics& intr = base.intrinsics;
  const double u = double(k % size_t(intr.width)) + 0.5, v = double(k / size_t(intr.width)) + 0.5;
  const glm::dvec3 pBase = base.unproject({u, v}, double(baseDepth[k]));
  const glm::dvec4 world = base.worldFromCamera * glm::dvec4(pBase, 1.0);
  const uint32_t o = baseObject.empty() ? 0 : baseObject[k];
  return glm::dvec3(motion.of(o) * world);
}

}  // namespace warpcheck
