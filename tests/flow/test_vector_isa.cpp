// The run-time vector ISA choice (flow/vector_isa.h): the depth-image warp and the linearized
// flow give bit-identical results (NaN where NaN) whichever variant runs — SSE2, AVX2, AVX-512 — on
// an image whose width is no multiple of any vector width (remainder loops) and whose depth has
// sky, zero and NaN pixels. (Ground truth's own kernels: tests/flow/test_ground_truth.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/flow/vector_isa.h>

namespace warpcheck {
namespace {

constexpr float kInfF = std::numeric_limits<float>::infinity();

// 53 = 3·16 + 5: full 16-, 8- and 4-lane blocks and a scalar tail in every row.
const Intrinsics kIntrinsics = Intrinsics::fromHfov(53, 19, 70.0);

std::vector<float> testDepth() {
  std::vector<float> depth(size_t(kIntrinsics.pixelCount()));
  for (size_t k = 0; k < depth.size(); ++k) {
    depth[k] = (k % 11 == 0) ? kInfF : 0.25f + float((k * 7919) % 997) * 0.31f;
    if (k % 29 == 3) depth[k] = 0.0f;
    if (k % 31 == 5) depth[k] = std::numeric_limits<float>::quiet_NaN();
  }
  return depth;
}

// Large enough that some pixels end up behind the camera (C <= 0) and flows reach ~100 px.
const Motion kMotion(std::array<double, 6>{0.7, -0.4, -1.5, 0.21, -0.33, 0.12});
const Motion kStep(std::array<double, 6>{0.05, 0.01, -0.3, 0.004, -0.006, 0.002});
const Motion kAccel(std::array<double, 6>{0.002, 0.0, -0.01, 0.0003, 0.0001, 0.0});

/// Bit for bit, except that a NaN only has to be a NaN: its sign bit is not specified (the
/// compiler may move a negation across a NaN, or pick which NaN operand of a product
/// propagates), and it may differ between the vector body and the scalar tail of a loop.
bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (std::isnan(a[k]) || std::isnan(b[k])) {
      if (std::isnan(a[k]) != std::isnan(b[k])) return false;
    } else if (std::memcmp(&a[k], &b[k], sizeof(float)) != 0) {
      return false;
    }
  }
  return true;
}

bool sameFlow(const FlowField& a, const FlowField& b) {
  return sameBits(a.u, b.u) && sameBits(a.v, b.v) && a.mask == b.mask;
}

/// Every model's output under the active ISA, concatenated frame by frame.
std::vector<FlowField> allModels() {
  const std::vector<float> depth = testDepth();
  std::vector<FlowField> out(1);
  depthImageWarp(kIntrinsics, depth, kMotion, out.back());
  IncrementalDepthImageWarp di(kIntrinsics, depth, kMotion, kStep, kAccel);
  for (int k = 0; k < 5; ++k) di.next(out.emplace_back());
  const LinearizedFlow lf = linearize(kIntrinsics, depth, kMotion * 0.5);
  for (auto* a : {&lf.opx, &lf.opy, &lf.dxTx, &lf.dxTz, &lf.dxWx, &lf.dxWy, &lf.dxWz, &lf.dyTy,
                  &lf.dyTz, &lf.dyWx, &lf.dyWy, &lf.dyWz}) {
    FlowField& f = out.emplace_back();
    f.u = *a;
  }
  evaluate(lf, kMotion, out.emplace_back());
  IncrementalLinearizedFlow inc(lf, kMotion, kStep, kAccel);
  for (int k = 0; k < 5; ++k) inc.next(out.emplace_back());
  // Ground truth's kernels are tested in test_ground_truth.cpp: its SSE2 fallback does not
  // fuse multiply-adds, so it agrees with AVX2/AVX-512 to one float ulp, not bit for bit.
  return out;
}

TEST(VectorIsa, EveryModelIsBitIdenticalUnderEveryIsa) {
  std::vector<FlowField> reference;
  {
    ScopedVectorIsa sse2(VectorIsa::Sse2);
    EXPECT_EQ(activeVectorIsa(), VectorIsa::Sse2);
    reference = allModels();
  }
  // The inputs reach every branch: NaN (bad depth, behind) and finite values in each output.
  size_t nan = 0, finite = 0;
  for (const FlowField& f : reference) {
    for (float u : f.u) (std::isnan(u) ? nan : finite) += 1;
  }
  EXPECT_GT(nan, 100u);
  EXPECT_GT(finite, 10000u);
  int compared = 0;
  for (VectorIsa isa : {VectorIsa::Avx2, VectorIsa::Avx512}) {
    if (!vectorIsaAvailable(isa)) continue;
    ScopedVectorIsa scoped(isa);
    const std::vector<FlowField> wide = allModels();
    ASSERT_EQ(wide.size(), reference.size());
    for (size_t m = 0; m < wide.size(); ++m) {
      EXPECT_TRUE(sameFlow(wide[m], reference[m])) << vectorIsaName(isa) << " output " << m;
    }
    ++compared;
  }
  if (compared == 0) GTEST_SKIP() << "no AVX2 or AVX-512 on this CPU";
}

TEST(VectorIsa, ActiveIsaIsTheWidestAvailableUnlessOverridden) {
  const VectorIsa widest = vectorIsaAvailable(VectorIsa::Avx512) ? VectorIsa::Avx512
                           : vectorIsaAvailable(VectorIsa::Avx2) ? VectorIsa::Avx2
                                                                 : VectorIsa::Sse2;
  EXPECT_EQ(activeVectorIsa(), widest);
  EXPECT_TRUE(vectorIsaAvailable(VectorIsa::Sse2));
  EXPECT_TRUE(vectorIsaAvailable(VectorIsa::Best));
  {
    ScopedVectorIsa outer(VectorIsa::Sse2);
    {
      ScopedVectorIsa inner(VectorIsa::Best);  // Best: back to the automatic choice
      EXPECT_EQ(activeVectorIsa(), widest);
    }
    EXPECT_EQ(activeVectorIsa(), VectorIsa::Sse2);
  }
  EXPECT_EQ(activeVectorIsa(), widest);
#if defined(__x86_64__)
  EXPECT_EQ(vectorIsaAvailable(VectorIsa::Avx2), bool(__builtin_cpu_supports("avx2")));
#endif
}

TEST(VectorIsa, UnavailableIsaIsRefused) {
  for (VectorIsa isa : {VectorIsa::Avx2, VectorIsa::Avx512}) {
    if (vectorIsaAvailable(isa)) continue;
    EXPECT_THROW(ScopedVectorIsa scoped(isa), RuntimeFailure) << vectorIsaName(isa);
  }
  EXPECT_STREQ(vectorIsaName(VectorIsa::Avx512), "avx512");
}

}  // namespace
}  // namespace warpcheck
