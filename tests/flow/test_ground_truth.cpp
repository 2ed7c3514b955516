// Ground-truth flow (docs/design.md §3 "Ground truth"): closed forms for translation of a plane and
// rotation of sky, the Behind / OutOfFrame / Sky classes, determinism, input checks.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <random>
#include <vector>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

namespace warpcheck {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Flow is computed in double and stored as float: |flow| ≤ ~100 px here, so float rounding is
// ≤ 100 * 2^-24 ≈ 6e-6 px; 1e-5 px leaves margin for the double maths.
constexpr double kFlowTol = 1e-5;

glm::dmat4 translation(double tx, double ty, double tz) {
  return glm::translate(glm::dmat4(1.0), glm::dvec3(tx, ty, tz));
}

glm::dmat4 rotation(double radians, const glm::dvec3& axis) {
  return glm::rotate(glm::dmat4(1.0), radians, axis);
}

PixelClass classAt(const FlowField& f, int i, int j) {
  return PixelClass(f.mask[size_t(j) * size_t(f.width) + size_t(i)]);
}

TEST(GroundTruth, LateralTranslationOfFrontoParallelPlaneIsFocalTimesTOverZ) {
  const Intrinsics intr = Intrinsics::fromFocal(64, 48, 80.0);
  constexpr double kZ = 25.0, kTx = 0.7, kTy = -0.4;
  const std::vector<float> depth(size_t(intr.pixelCount()), float(kZ));
  FlowField flow;
  groundTruthFlow(intr, depth, translation(kTx, kTy, 0.0), flow);
  ASSERT_EQ(flow.width, 64);
  ASSERT_EQ(flow.mask.size(), size_t(64 * 48));
  for (int j = 0; j < intr.height; ++j) {
    for (int i = 0; i < intr.width; ++i) {
      const size_t k = size_t(j) * 64 + size_t(i);
      EXPECT_NEAR(flow.u[k], intr.fx * kTx / kZ, kFlowTol);
      EXPECT_NEAR(flow.v[k], intr.fy * kTy / kZ, kFlowTol);
      const double uk = i + 0.5 + intr.fx * kTx / kZ, vk = j + 0.5 + intr.fy * kTy / kZ;
      const bool inFrame = uk >= 0 && uk < intr.width && vk >= 0 && vk < intr.height;
      EXPECT_EQ(classAt(flow, i, j), inFrame ? PixelClass::Visible : PixelClass::OutOfFrame);
    }
  }
}

TEST(GroundTruth, AxialTranslationOfPlaneMatchesClosedForm) {
  // P_k = (xZ/f + tx, yZ/f + ty, Z + tz) ⇒ x_k = (x Z + f tx) / (Z + tz).
  const Intrinsics intr = Intrinsics::fromFocal(40, 30, 50.0);
  constexpr double kZ = 12.0, kTx = 0.3, kTy = 0.2, kTz = -1.5;
  const std::vector<float> depth(size_t(intr.pixelCount()), float(kZ));
  FlowField flow;
  groundTruthFlow(intr, depth, translation(kTx, kTy, kTz), flow);
  for (int j = 0; j < intr.height; ++j) {
    for (int i = 0; i < intr.width; ++i) {
      const double x = i + 0.5 - intr.cx, y = j + 0.5 - intr.cy;
      const size_t k = size_t(j) * 40 + size_t(i);
      const double xk = (x * kZ + intr.fx * kTx) / (kZ + kTz);
      const double yk = (y * kZ + intr.fy * kTy) / (kZ + kTz);
      EXPECT_NEAR(flow.u[k], xk - x, kFlowTol);
      EXPECT_NEAR(flow.v[k], yk - y, kFlowTol);
    }
  }
}

TEST(GroundTruth, EqualsDepthImageWarpForPureTranslation) {
  // Without rotation the small-rotation operator is exact (paper eq. 4 with Ω = 0 is the true
  // reprojection), so GT and DI may differ only by the DI's float rounding (docs/design.md §3).
  const Intrinsics intr = Intrinsics::fromHfov(96, 64, 60.0);
  std::vector<float> depth(size_t(intr.pixelCount()));
  for (size_t k = 0; k < depth.size(); ++k) {
    depth[k] = (k % 17 == 0) ? kInf : 4.0f + float((k * 7919) % 997) * 0.1f;
  }
  const glm::dvec3 t(0.3, -0.2, 0.8);
  FlowField gt, di;
  groundTruthFlow(intr, depth, translation(t.x, t.y, t.z), gt);
  depthImageWarp(intr, depth, Motion(t, glm::dvec3(0.0)), di);
  for (size_t k = 0; k < depth.size(); ++k) {
    EXPECT_NEAR(gt.u[k], di.u[k], kFlowTol) << k;
    EXPECT_NEAR(gt.v[k], di.v[k], kFlowTol) << k;
  }
}

TEST(GroundTruth, SkyUnderRotationAboutOpticalAxisRotatesImagePoints) {
  // R = Rz(a) keeps z = 1 for the direction (x/f, y/f, 1), so the image point rotates by a
  // about the principal point: (x_k, y_k) = (cos a x − sin a y, sin a x + cos a y).
  const Intrinsics intr = Intrinsics::fromFocal(32, 24, 30.0);
  const double a = glm::radians(7.0);
  const std::vector<float> depth(size_t(intr.pixelCount()), kInf);
  FlowField flow;
  groundTruthFlow(intr, depth, rotation(a, {0, 0, 1}), flow);
  for (int j = 0; j < intr.height; ++j) {
    for (int i = 0; i < intr.width; ++i) {
      const double x = i + 0.5 - intr.cx, y = j + 0.5 - intr.cy;
      const size_t k = size_t(j) * 32 + size_t(i);
      EXPECT_NEAR(flow.u[k], std::cos(a) * x - std::sin(a) * y - x, kFlowTol);
      EXPECT_NEAR(flow.v[k], std::sin(a) * x + std::cos(a) * y - y, kFlowTol);
      EXPECT_EQ(classAt(flow, i, j), PixelClass::Sky);
    }
  }
}

TEST(GroundTruth, SkyIgnoresTranslationAndEqualsFiniteDepthUnderPureRotation) {
  // Sky rotates the direction only; under a pure rotation any finite depth gives the same flow.
  const Intrinsics intr = Intrinsics::fromFocal(20, 16, 18.0);
  const glm::dmat4 r = rotation(glm::radians(4.0), glm::normalize(glm::dvec3(0.3, -1.0, 0.2)));
  const std::vector<float> sky(size_t(intr.pixelCount()), kInf);
  std::vector<float> finite(size_t(intr.pixelCount()));
  for (size_t k = 0; k < finite.size(); ++k) finite[k] = 3.0f + float(k % 7);
  FlowField skyFlow, skyTranslated, finiteFlow;
  groundTruthFlow(intr, sky, r, skyFlow);
  groundTruthFlow(intr, sky, translation(5, -3, 2) * r, skyTranslated);
  groundTruthFlow(intr, finite, r, finiteFlow);
  for (size_t k = 0; k < sky.size(); ++k) {
    EXPECT_EQ(skyFlow.u[k], skyTranslated.u[k]);
    EXPECT_EQ(skyFlow.v[k], skyTranslated.v[k]);
    EXPECT_NEAR(skyFlow.u[k], finiteFlow.u[k], kFlowTol);
    EXPECT_NEAR(skyFlow.v[k], finiteFlow.v[k], kFlowTol);
    // Border pixels may rotate out of the image: the class follows the target position.
    const double uk = double(k % 20) + 0.5 + finiteFlow.u[k];
    const double vk = double(k / 20) + 0.5 + finiteFlow.v[k];
    const bool inFrame = uk >= 0 && uk < intr.width && vk >= 0 && vk < intr.height;
    EXPECT_EQ(PixelClass(finiteFlow.mask[k]),
              inFrame ? PixelClass::Visible : PixelClass::OutOfFrame);
  }
}

TEST(GroundTruth, SkyRotatedBehindTheCameraKeepsSkyClassWithNaNFlow) {
  const Intrinsics intr = Intrinsics::fromFocal(8, 8, 10.0);
  const std::vector<float> depth(size_t(intr.pixelCount()), kInf);
  FlowField flow;
  groundTruthFlow(intr, depth, rotation(glm::radians(180.0), {0, 1, 0}), flow);
  for (size_t k = 0; k < depth.size(); ++k) {
    EXPECT_EQ(PixelClass(flow.mask[k]), PixelClass::Sky);
    EXPECT_TRUE(std::isnan(flow.u[k]) && std::isnan(flow.v[k]));
  }
}

TEST(GroundTruth, PointsAtOrBehindTheTargetCameraAreBehindWithNaNFlow) {
  // Plane at Z = 10 with a column of nearer points at Z = 4: moving the camera 6 m forward
  // (t_z = −6) puts the near column behind (Z_k = −2), the plane stays in front (Z_k = 4).
  // Z_k = 0 exactly (t_z = −Z) is also Behind.
  const Intrinsics intr = Intrinsics::fromFocal(10, 6, 12.0);
  std::vector<float> depth(size_t(intr.pixelCount()), 10.0f);
  for (int j = 0; j < intr.height; ++j) depth[size_t(j) * 10 + 3] = 4.0f;
  for (int j = 0; j < intr.height; ++j) depth[size_t(j) * 10 + 6] = 6.0f;
  FlowField flow;
  groundTruthFlow(intr, depth, translation(0, 0, -6.0), flow);
  for (int j = 0; j < intr.height; ++j) {
    for (int i = 0; i < intr.width; ++i) {
      const size_t k = size_t(j) * 10 + size_t(i);
      if (i == 3 || i == 6) {
        EXPECT_EQ(classAt(flow, i, j), PixelClass::Behind) << i << "," << j;
        EXPECT_TRUE(std::isnan(flow.u[k]) && std::isnan(flow.v[k]));
      } else {
        EXPECT_NE(classAt(flow, i, j), PixelClass::Behind);
        EXPECT_FALSE(std::isnan(flow.u[k]));
      }
    }
  }
}

TEST(GroundTruth, TargetsLeavingTheImageAreOutOfFrameWithFlowGiven) {
  // f tx / Z = 20 * 1 / 4 = 5 px to the right: pixel centres i + 0.5 + 5 ≥ W = 16 leave the
  // frame (i ≥ 11); the vertical 2.5 px shift (ty = 0.5) sends rows j + 0.5 + 2.5 ≥ 8 (j ≥ 5)
  // out through the bottom.
  const Intrinsics intr = Intrinsics::fromFocal(16, 8, 20.0);
  const std::vector<float> depth(size_t(intr.pixelCount()), 4.0f);
  FlowField flow;
  groundTruthFlow(intr, depth, translation(1.0, 0.5, 0.0), flow);
  for (int j = 0; j < intr.height; ++j) {
    for (int i = 0; i < intr.width; ++i) {
      const size_t k = size_t(j) * 16 + size_t(i);
      const bool out = i >= 11 || j >= 5;
      EXPECT_EQ(classAt(flow, i, j), out ? PixelClass::OutOfFrame : PixelClass::Visible)
          << i << "," << j;
      EXPECT_NEAR(flow.u[k], 5.0, kFlowTol);
      EXPECT_NEAR(flow.v[k], 2.5, kFlowTol);
    }
  }
  // Leaving through the left/top: target u_k < 0.
  groundTruthFlow(intr, depth, translation(-1.0, 0.0, 0.0), flow);
  for (int i = 0; i < intr.width; ++i) {
    EXPECT_EQ(classAt(flow, i, 0), i <= 4 ? PixelClass::OutOfFrame : PixelClass::Visible) << i;
  }
}

TEST(GroundTruth, BitIdenticalForOneAndTwoThreads) {
  const Intrinsics intr = Intrinsics::fromHfov(97, 61, 63.0);
  std::vector<float> depth(size_t(intr.pixelCount()));
  for (size_t k = 0; k < depth.size(); ++k) {
    depth[k] = (k % 13 == 0) ? kInf : 2.0f + float((k * 7919) % 1000) * 0.05f;
  }
  const glm::dmat4 g =
      translation(0.4, -0.3, -1.2) * rotation(glm::radians(3.0), glm::dvec3(0.2, 0.9, -0.1));
  FlowField one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    groundTruthFlow(intr, depth, g, one);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    groundTruthFlow(intr, depth, g, two);
  }
  ASSERT_EQ(one.u.size(), two.u.size());
  EXPECT_EQ(std::memcmp(one.u.data(), two.u.data(), one.u.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(one.v.data(), two.v.data(), one.v.size() * sizeof(float)), 0);
  EXPECT_EQ(one.mask, two.mask);
}

/// Odd width by default: exercises the kernels' padded row tails (AVX-512 works 16 pixels at a
/// time, the others 4 or 2). Includes sky, behind and out of frame.
FlowField groundTruthWithKernel(VectorIsa isa, int width = 101) {
  const Intrinsics intr = Intrinsics::fromHfov(width, 37, 75.0);
  std::vector<float> depth(size_t(intr.pixelCount()));
  for (size_t k = 0; k < depth.size(); ++k) {
    depth[k] = (k % 9 == 0) ? kInf : 0.3f + float((k * 7919) % 1000) * 0.07f;
  }
  const glm::dmat4 g =
      translation(0.4, -0.3, -1.2) * rotation(glm::radians(25.0), glm::dvec3(0.2, 0.9, -0.1));
  FlowField flow;
  detail::groundTruthFlowWith(isa, intr, depth, g, flow);
  return flow;
}

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(GroundTruth, FusedKernelsAvx2AndAvx512AreBitIdentical) {
  if (!vectorIsaAvailable(VectorIsa::Avx2) || !vectorIsaAvailable(VectorIsa::Avx512)) {
    GTEST_SKIP() << "needs both AVX2 and AVX-512";
  }
  // No full block, only blocks, tails of 1 and 15, and the default 101 (tail 5).
  for (int width : {1, 15, 16, 17, 48, 101}) {
    SCOPED_TRACE(width);
    const FlowField a = groundTruthWithKernel(VectorIsa::Avx2, width);
    const FlowField b = groundTruthWithKernel(VectorIsa::Avx512, width);
    EXPECT_TRUE(sameBits(a.u, b.u));
    EXPECT_TRUE(sameBits(a.v, b.v));
    EXPECT_EQ(a.mask, b.mask);
  }
  const FlowField avx2 = groundTruthWithKernel(VectorIsa::Avx2);
  for (auto c :
       {PixelClass::Visible, PixelClass::OutOfFrame, PixelClass::Behind, PixelClass::Sky}) {
    EXPECT_GT(std::count(avx2.mask.begin(), avx2.mask.end(), uint8_t(c)), 0) << int(c);
  }
}

/// One float ulp apart at most (or both NaN).
bool withinOneUlp(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return a == b || std::nextafter(a, b) == b;
}

TEST(GroundTruth, Sse2KernelAgreesWithTheFusedKernelsToOneFloatUlp) {
  // SSE2 rounds a·b + c twice where the others fuse it (ground_truth.cpp): the doubles differ
  // in the last bit at most, so the stored floats by at most one ulp, and the classes not at
  // all unless a target lies within ~1e-13 px of the image border.
  const VectorIsa wideIsa = activeVectorIsa();
  if (wideIsa == VectorIsa::Sse2) GTEST_SKIP() << "no AVX2 or AVX-512 on this CPU";
  const FlowField sse2 = groundTruthWithKernel(VectorIsa::Sse2);
  const FlowField wide = groundTruthWithKernel(wideIsa);
  EXPECT_EQ(sse2.mask, wide.mask);
  size_t differing = 0;
  for (size_t k = 0; k < sse2.pixelCount(); ++k) {
    EXPECT_TRUE(withinOneUlp(sse2.u[k], wide.u[k])) << k << ": " << sse2.u[k] << " " << wide.u[k];
    EXPECT_TRUE(withinOneUlp(sse2.v[k], wide.v[k])) << k << ": " << sse2.v[k] << " " << wide.v[k];
    differing += sse2.u[k] != wide.u[k] && !std::isnan(sse2.u[k]);
  }
  EXPECT_LT(differing, sse2.pixelCount() / 20);  // rare: a double's last bit flips the float
}

/// Every vector kernel this CPU runs (SSE2 always).
std::vector<VectorIsa> availableKernels() {
  std::vector<VectorIsa> isas;
  for (VectorIsa isa : {VectorIsa::Sse2, VectorIsa::Avx2, VectorIsa::Avx512}) {
    if (vectorIsaAvailable(isa)) isas.push_back(isa);
  }
  return isas;
}

TEST(GroundTruth, TargetsExactlyOnTheImageBorderFollowTheHalfOpenRuleUnderEveryKernel) {
  // In frame means 0 <= u_k < W and 0 <= v_k < H. With f = 16, c = (8, 4), Z = 4 and a shift
  // of 0.125 m every value below is exact in double: f t / Z = 0.5 px, so column 15 lands on
  // u_k = 16 = W (out), column 0 under the opposite shift on u_k = 0 (in); rows likewise.
  const Intrinsics intr = Intrinsics::fromFocal(16, 8, 16.0);
  const std::vector<float> depth(size_t(intr.pixelCount()), 4.0f);
  for (VectorIsa isa : availableKernels()) {
    SCOPED_TRACE(vectorIsaName(isa));
    FlowField flow;
    detail::groundTruthFlowWith(isa, intr, depth, translation(0.125, 0.125, 0.0), flow);
    EXPECT_EQ(classAt(flow, 15, 0), PixelClass::OutOfFrame);  // u_k = 16
    EXPECT_EQ(classAt(flow, 14, 0), PixelClass::Visible);     // u_k = 15
    EXPECT_EQ(classAt(flow, 0, 7), PixelClass::OutOfFrame);   // v_k = 8
    EXPECT_EQ(classAt(flow, 0, 6), PixelClass::Visible);      // v_k = 7
    detail::groundTruthFlowWith(isa, intr, depth, translation(-0.125, -0.125, 0.0), flow);
    EXPECT_EQ(classAt(flow, 0, 0), PixelClass::Visible);  // u_k = v_k = 0
    EXPECT_EQ(flow.u[0], -0.5f);
    EXPECT_EQ(flow.v[0], -0.5f);
  }
}

TEST(GroundTruth, TargetAtMinusZeroCountsAsInFrameUnderEveryKernel) {
  // A degenerate motion whose first row is all -0.0 sends every point to X_k = -0; with the
  // principal point cx = -0.0 the target u_k = -0 + -0 would be -0.0, which is >= 0 (in
  // frame) though its sign bit is set. The AVX-512 kernel's unsigned bit-pattern test must
  // agree with the IEEE comparison of the others.
  Intrinsics intr = Intrinsics::fromFocal(9, 3, 4.0);
  intr.cx = -0.0;
  intr.cy = -0.0;
  const std::vector<float> depth(size_t(intr.pixelCount()), 2.0f);
  glm::dmat4 g(1.0);
  for (int col = 0; col < 4; ++col) g[col][0] = -0.0;  // glm: m[col][row]
  g[1][1] = 0.0;                                         // v_k = 0 too
  for (VectorIsa isa : availableKernels()) {
    SCOPED_TRACE(vectorIsaName(isa));
    FlowField flow;
    detail::groundTruthFlowWith(isa, intr, depth, g, flow);
    for (size_t k = 0; k < flow.pixelCount(); ++k) {
      EXPECT_EQ(PixelClass(flow.mask[k]), PixelClass::Visible) << k;
      EXPECT_EQ(flow.u[k], -(float(k % 9) + 0.5f)) << k;  // u_k = 0
    }
  }
}

/// The exact flow and class of one pixel, written independently of the kernels: glm's double
/// matrix product and Camera::project, the sky as a rotated direction (docs/design.md §3).
struct ReferencePixel {
  double u, v;  // NaN when behind
  PixelClass cls;
};

ReferencePixel referenceReprojection(const Camera& cam, const glm::dmat4& g, int i, int j,
                                     float depth) {
  const double us = i + 0.5, vs = j + 0.5;
  const glm::dvec3 d = cam.directionAt(us, vs);
  const bool sky = std::isinf(depth);
  const glm::dvec3 pk = sky ? glm::dmat3(g) * d : glm::dvec3(g * glm::dvec4(d * double(depth), 1));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(pk.z > 0.0)) return {nan, nan, sky ? PixelClass::Sky : PixelClass::Behind};
  const glm::dvec2 uv = cam.project(pk);
  const Intrinsics& in = cam.intrinsics;
  const bool inFrame = uv.x >= 0 && uv.x < in.width && uv.y >= 0 && uv.y < in.height;
  return {uv.x - us, uv.y - vs,
          sky ? PixelClass::Sky : (inFrame ? PixelClass::Visible : PixelClass::OutOfFrame)};
}

TEST(GroundTruth, EveryKernelMatchesAnIndependentDoubleReprojection) {
  // Off-centre principal point, a width that leaves a tail for every kernel, depths from 0.5 m
  // to 3 km plus sky, and random rigid motions up to 20° and 5 m. The kernels fold f into R
  // and t and fuse multiply-adds, so their doubles differ from this reference by a few ulps of
  // u_k (~1e-13 px); stored as float they agree to one float ulp of the flow.
  Camera cam;
  cam.intrinsics = Intrinsics{53, 29, 40.0, 41.0, 25.3, 13.9};
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<float> depth(size_t(cam.intrinsics.pixelCount()));
  for (float& z : depth) {
    z = unit(rng) > 0.8 ? kInf : float(0.5 * std::pow(6000.0, 0.5 * (unit(rng) + 1.0)));
  }
  size_t counts[5] = {};
  for (int trial = 0; trial < 6; ++trial) {
    const glm::dvec3 axis = glm::normalize(glm::dvec3(unit(rng), unit(rng), unit(rng)));
    const glm::dmat4 g = translation(5 * unit(rng), 5 * unit(rng), 5 * unit(rng)) *
                         rotation(glm::radians(20.0 * unit(rng)), axis);
    for (VectorIsa isa : availableKernels()) {
      SCOPED_TRACE(::testing::Message() << vectorIsaName(isa) << ", motion " << trial);
      FlowField flow;
      detail::groundTruthFlowWith(isa, cam.intrinsics, depth, g, flow);
      for (int j = 0; j < cam.intrinsics.height; ++j) {
        for (int i = 0; i < cam.intrinsics.width; ++i) {
          const size_t k = size_t(j) * size_t(cam.intrinsics.width) + size_t(i);
          const ReferencePixel ref = referenceReprojection(cam, g, i, j, depth[k]);
          ASSERT_EQ(classAt(flow, i, j), ref.cls) << i << "," << j;
          ++counts[int(ref.cls)];
          if (std::isnan(ref.u)) {
            EXPECT_TRUE(std::isnan(flow.u[k]) && std::isnan(flow.v[k])) << i << "," << j;
            continue;
          }
          // One float ulp of the flow (2^-23 relative) plus 1e-9 px for the doubles' spread.
          EXPECT_NEAR(flow.u[k], ref.u, std::abs(ref.u) * 0x1p-23 + 1e-9) << i << "," << j;
          EXPECT_NEAR(flow.v[k], ref.v, std::abs(ref.v) * 0x1p-23 + 1e-9) << i << "," << j;
        }
      }
    }
  }
  for (PixelClass c :
       {PixelClass::Visible, PixelClass::OutOfFrame, PixelClass::Behind, PixelClass::Sky}) {
    EXPECT_GT(counts[int(c)], 0u) << "class " << int(c) << " never occurred";
  }
}

TEST(GroundTruth, RejectsBadDepthAndSizeMismatch) {
  const Intrinsics intr = Intrinsics::fromFocal(4, 3, 5.0);
  FlowField flow;
  std::vector<float> depth(12, 1.0f);
  EXPECT_THROW(
      groundTruthFlow(intr, std::span<const float>(depth).first(11), glm::dmat4(1.0), flow),
      InputError);
  for (float bad : {0.0f, -1.0f, -kInf, std::numeric_limits<float>::quiet_NaN()}) {
    depth[7] = bad;
    try {
      groundTruthFlow(intr, depth, glm::dmat4(1.0), flow);
      ADD_FAILURE() << "depth " << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(e.where().find("(3, 1)"), std::string::npos) << e.where();
    }
  }
}

// ---- Occlusion on a scene whose hidden region is known in closed form -------------------------
//
// Flat ground z = 0 with a straight ridge along y (north): heightmap vertices with column
// ix in [kCrestWest, kCrestEast] are at kWallHeight, all others 0, cell 1 m. Because heights
// depend on x only, every grid triangle interpolates linearly in x, so the traced surface is
// the profile h(x): 0 up to x = kCrestWest − 1, a ramp to the crest, flat crest, ramp down, 0.
// Any segment in 3D then sees the same h along its x-projection, so visibility is 2D: a point P
// is hidden from the target centre C iff h(x) > z_seg(x) at one of the profile's kinks strictly
// between P.x and C.x (h − z_seg is piecewise linear, zero at P, negative at C).

constexpr int kTerrainVertices = 201;  // 200 m x 200 m
constexpr int kCrestWest = 95, kCrestEast = 100;
constexpr double kWallHeight = 25.0;
constexpr double kHeightScale = 0.001;  // 16-bit raw value 25000 → 25 m

double profileHeight(double x) {
  if (x <= kCrestWest - 1 || x >= kCrestEast + 1) return 0.0;
  if (x < kCrestWest) return kWallHeight * (x - (kCrestWest - 1));
  if (x > kCrestEast) return kWallHeight * ((kCrestEast + 1) - x);
  return kWallHeight;
}

constexpr std::array<double, 4> kKinks = {kCrestWest - 1, kCrestWest, kCrestEast, kCrestEast + 1};

/// First hit parameter s > 0 of origin + s dir with the profile (pieces solved in closed form).
double intersectProfile(const glm::dvec3& o, const glm::dvec3& d) {
  double best = std::numeric_limits<double>::infinity();
  // Piece x in [x0, x1] with h(x) = h0 + slope (x − anchor), anchor finite.
  auto tryPiece = [&](double x0, double x1, double anchor, double h0, double slope) {
    // o.z + s d.z = h0 + slope (o.x + s d.x − anchor), accepted where x(s) lies in [x0, x1].
    const double denom = d.z - slope * d.x;
    if (denom == 0.0) return;
    const double s = (h0 + slope * (o.x - anchor) - o.z) / denom;
    const double x = o.x + s * d.x;
    if (s > 0.0 && x >= x0 && x <= x1) best = std::min(best, s);
  };
  const double inf = std::numeric_limits<double>::infinity();
  tryPiece(-inf, kKinks[0], kKinks[0], 0.0, 0.0);
  tryPiece(kKinks[0], kKinks[1], kKinks[0], 0.0, kWallHeight);
  tryPiece(kKinks[1], kKinks[2], kKinks[1], kWallHeight, 0.0);
  tryPiece(kKinks[2], kKinks[3], kKinks[2], kWallHeight, -kWallHeight);
  tryPiece(kKinks[3], inf, kKinks[3], 0.0, 0.0);
  return best;
}

/// Largest height of the profile above the segment P → C at the kinks strictly between them
/// (metres; > 0 means hidden).
double occlusionMargin(const glm::dvec3& p, const glm::dvec3& c) {
  double margin = -std::numeric_limits<double>::infinity();
  for (double xk : kKinks) {
    const double s = (xk - p.x) / (c.x - p.x);
    if (!(s > 1e-9 && s < 1.0)) continue;
    margin = std::max(margin, profileHeight(xk) - (p.z + s * (c.z - p.z)));
  }
  return margin;
}

std::filesystem::path writeRidgeScene() {
  const auto dir =
      std::filesystem::temp_directory_path() / ("warpcheck_gt_ridge_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<uint16_t> raw(size_t(kTerrainVertices) * kTerrainVertices, 0);
  for (int r = 0; r < kTerrainVertices; ++r) {
    for (int ix = kCrestWest; ix <= kCrestEast; ++ix) {
      raw[size_t(r) * kTerrainVertices + size_t(ix)] = uint16_t(kWallHeight / kHeightScale);
    }
  }
  const std::string png = (dir / "ridge.png").string();
  auto out = OIIO::ImageOutput::create(png);
  EXPECT_TRUE(out);
  OIIO::ImageSpec spec(kTerrainVertices, kTerrainVertices, 1, OIIO::TypeDesc::UINT16);
  EXPECT_TRUE(out->open(png, spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, raw.data()));
  EXPECT_TRUE(out->close());
  std::ofstream(dir / "ridge.json")
      << R"({"name": "ridge", "terrain": {"type": "heightmap", "file": "ridge.png",
             "cell_m": 1.0, "height_offset_m": 0.0, "height_scale_m": 0.001}})";
  return dir;
}

TEST(GroundTruthOcclusion, OccludedPixelsAreExactlyThoseHiddenBehindTheRidge) {
  const auto sceneDir = writeRidgeScene();
  const Scene scene = Scene::load((sceneDir / "ridge.json").string());
  // Helicopter-like oblique view above the ridge, yawed so the ridge crosses the image
  // diagonally; the target moves 8 m east (sideways), hiding the ground west of the ridge.
  Camera base;
  base.intrinsics = Intrinsics::fromHfov(160, 120, 60.0);
  base.worldFromCamera = poseFromHeadingPitchRoll({97.5, 90.0, 60.0}, 20.0, -70.0, 0.0);
  Camera target = base;
  target.worldFromCamera[3] += glm::dvec4(8.0, 0.0, 0.0, 0.0);
  RenderOptions depthOnly;
  depthOnly.depthOnly = true;
  const Frame frame = render(scene, base, depthOnly);
  FlowField flow;
  groundTruthWithVisibility(scene, base, target, frame.depth, flow);

  const int w = base.intrinsics.width, h = base.intrinsics.height;
  const glm::dmat3 baseRotation(base.worldFromCamera);
  const glm::dvec3 origin = base.position(), c = target.position();
  std::vector<int> expected(size_t(w) * h, -1);  // 1 hidden, 0 visible, -1 not tested
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const size_t k = size_t(j) * w + size_t(i);
      const glm::dvec3 dir = baseRotation * base.directionAt(i + 0.5, j + 0.5);
      const double s = intersectProfile(origin, dir);
      ASSERT_TRUE(std::isfinite(s)) << i << "," << j;
      const PixelClass cls = PixelClass(flow.mask[k]);
      if (cls == PixelClass::Visible || cls == PixelClass::Occluded) {
        expected[k] = occlusionMargin(origin + s * dir, c) > 0.0 ? 1 : 0;
      }
    }
  }
  // The rendered depth is the closed-form hit (z along the optical axis, s with dir.z_cam = 1);
  // the 1-pixel band below also covers silhouette pixels where float rays may pick the other
  // side of a depth jump.
  constexpr double kDepthTol = 1e-3;  // m; float ray/triangle error at 100 m coordinates ~1e-5
  auto inBand = [&](int i, int j) {
    const int e = expected[size_t(j) * w + size_t(i)];
    for (auto [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int ni = i + di, nj = j + dj;
      if (ni < 0 || nj < 0 || ni >= w || nj >= h) continue;
      if (expected[size_t(nj) * w + size_t(ni)] != e) return true;
    }
    return false;
  };
  int hidden = 0, visible = 0, bandMismatches = 0;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const size_t k = size_t(j) * w + size_t(i);
      const glm::dvec3 dir = baseRotation * base.directionAt(i + 0.5, j + 0.5);
      const bool band = inBand(i, j);
      if (!band) {
        EXPECT_NEAR(frame.depth[k], intersectProfile(origin, dir), kDepthTol) << i << "," << j;
      }
      if (expected[k] < 0) continue;
      const bool marked = PixelClass(flow.mask[k]) == PixelClass::Occluded;
      (expected[k] == 1 ? hidden : visible) += 1;
      if (marked != (expected[k] == 1)) {
        if (band) {
          ++bandMismatches;
        } else {
          ADD_FAILURE() << "pixel " << i << "," << j << " expected "
                        << (expected[k] ? "occluded" : "visible");
        }
      }
    }
  }
  std::printf("ridge: %d hidden, %d visible, %d mismatches in the 1-pixel band\n", hidden, visible,
              bandMismatches);
  EXPECT_GT(hidden, 300);  // the test must exercise a real hidden region
  EXPECT_GT(visible, 5000);
  EXPECT_LE(bandMismatches, hidden / 10);
  std::filesystem::remove_all(sceneDir);
}

TEST(GroundTruthOcclusion, RelativeToleranceSitsInTheGapBetweenSelfHitsAndOccluders) {
  // The default scene at km-scale coordinates, helicopter view 60 m above ground at pitch −10°:
  // distant terrain is seen at grazing angles, the hardest case for the relative tolerance
  // (ground_truth.h). Segments from the target centre to the base points end on the surface
  // their pixel rays hit, so a hit at 1 − t below ~1e-4 is that surface itself (float error);
  // real occluders (ridges, trees) sit much further in front. relTol = 1e-3 must fall in the
  // empty gap between the two, for no motion and for 2 m sideways.
  const Scene scene = Scene::load(std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json");
  Camera base;
  base.intrinsics = Intrinsics::fromHfov(160, 120, 60.0);
  const glm::dvec3 position(3000.0, 3000.0, scene.terrainHeight(3000.0, 3000.0) + 60.0);
  base.worldFromCamera = poseFromHeadingPitchRoll(position, 30.0, -10.0, 0.0);
  RenderOptions depthOnly;
  depthOnly.depthOnly = true;
  const Frame frame = render(scene, base, depthOnly);
  const OcclusionOptions defaults;
  for (double sideways : {0.0, 2.0}) {
    Camera target = base;
    target.worldFromCamera = base.worldFromCamera * translation(sideways, 0.0, 0.0);
    FlowField flow;
    groundTruthWithVisibility(scene, base, target, frame.depth, flow);
    std::vector<glm::vec3> directions;
    for (size_t k = 0; k < flow.mask.size(); ++k) {
      const PixelClass c = PixelClass(flow.mask[k]);
      if (c != PixelClass::Visible && c != PixelClass::Occluded) continue;
      const glm::dvec2 uv(double(k % 160) + 0.5, double(k / 160) + 0.5);
      const glm::dvec4 p = base.worldFromCamera * glm::dvec4(base.unproject(uv, frame.depth[k]), 1);
      directions.push_back(glm::vec3(glm::dvec3(p) - target.position()));
    }
    std::vector<float> tHit(directions.size());
    traceSegments(scene, target.position(), directions, defaults.tNear, tHit);
    int selfHits = 0, inGap = 0, occluders = 0;
    for (float t : tHit) {
      const double before = 1.0 - double(t);  // +inf t (no hit): -inf, not counted
      if (before >= defaults.relTol) {
        ++occluders;
      } else if (before >= 0.1 * defaults.relTol) {
        ++inGap;
      } else if (std::isfinite(before)) {
        ++selfHits;
      }
    }
    const auto occluded =
        std::count(flow.mask.begin(), flow.mask.end(), uint8_t(PixelClass::Occluded));
    EXPECT_EQ(inGap, 0) << sideways;
    EXPECT_EQ(occluded, occluders) << sideways;
    EXPECT_GT(selfHits, 5000) << sideways;
    if (sideways == 0.0) {
      EXPECT_EQ(occluded, 0);
      for (size_t k = 0; k < flow.u.size(); ++k) {
        if (flow.mask[k] != uint8_t(PixelClass::Visible)) continue;
        ASSERT_NEAR(flow.u[k], 0.0, kFlowTol);  // identity motion: zero flow
        ASSERT_NEAR(flow.v[k], 0.0, kFlowTol);
      }
    } else {
      EXPECT_GT(occluded, 20);  // trees and ridges hide something after 2 m
    }
    std::printf(
        "hills, %.0f m sideways: %d self hits (1-t < 1e-4), %d in [1e-4, 1e-3), %d occluded\n",
        sideways, selfHits, inGap, occluders);
  }
}

TEST(GroundTruthOcclusion, RejectsMismatchedInputs) {
  const auto sceneDir = writeRidgeScene();
  const Scene scene = Scene::load((sceneDir / "ridge.json").string());
  Camera base;
  base.intrinsics = Intrinsics::fromHfov(16, 12, 60.0);
  base.worldFromCamera = poseFromHeadingPitchRoll({97.5, 90.0, 60.0}, 0.0, -80.0, 0.0);
  Camera other = base;
  other.intrinsics = Intrinsics::fromHfov(16, 12, 50.0);
  const std::vector<float> depth(16 * 12, 50.0f);
  FlowField flow;
  EXPECT_THROW(groundTruthWithVisibility(scene, base, other, depth, flow), InputError);
  FlowField wrongSize;
  wrongSize.allocate(8, 12, WithMask::kYes);
  EXPECT_THROW(markOcclusions(scene, base, base, depth, wrongSize), InputError);
  groundTruthFlow(base.intrinsics, depth, glm::dmat4(1.0), flow);
  OcclusionOptions bad;
  bad.relTol = -0.1;
  EXPECT_THROW(markOcclusions(scene, base, base, depth, flow, bad), InputError);
  std::filesystem::remove_all(sceneDir);
}

}  // namespace
}  // namespace warpcheck
