// Depth-image warp and linearized flow (docs/design.md §3): closed forms, the analytic scale
// factors against finite differences, the error orders of both approximations, the
// incremental forms against the general ones, and input checks.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();

// Central-difference step, the same in metres and radians. The error of a central difference
// is h²/6 |∂³x'| (truncation) + ε|x'|/h (rounding, ε = 1.1e-16, |x'| ≲ 400 px). For the
// pixels and motions below |∂³x'| ≲ 2e3 (rotations: ~6f), so h = 1e-5 gives ≲ 4e-8 + 4e-9
// px per unit motion — far below the 1e-6 relative tolerance on factors of size ≥ 1.
constexpr double kFdStep = 1e-5;
constexpr double kFdRelTol = 1e-6;
// Floor for the relative test: entries that vanish or nearly vanish (∂x'/∂Ωx at y ≈ 0, the
// translation factors at large Z) have no scale of their own; the difference error there is
// absolute (~1e-8 px per metre or radian), so it is judged against 1 px per unit motion.
constexpr double kFdFloor = 1.0;
// Dense models run in float: flows up to ~50 px carry a few 1e-6 px of rounding.
constexpr double kFloatTol = 1e-4;

double maxAbsDiff(const FlowField& a, const FlowField& b) {
  double worst = 0;
  for (size_t i = 0; i < a.pixelCount(); ++i) {
    const bool nanA = std::isnan(a.u[i]) || std::isnan(a.v[i]);
    const bool nanB = std::isnan(b.u[i]) || std::isnan(b.v[i]);
    if (nanA || nanB) {
      if (nanA != nanB) return kInf;  // validity must agree
      continue;
    }
    worst = std::max({worst, std::abs(double(a.u[i]) - b.u[i]),
                      std::abs(double(a.v[i]) - b.v[i])});
  }
  return worst;
}

/// A test camera: 96x72 at 60° horizontal FOV (f ≈ 83 px) — small for speed, with the same
/// angular extent as the 320x240 paths.
Intrinsics testIntrinsics() { return Intrinsics::fromHfov(96, 72, 60.0); }

/// Random depths log-uniform in [zMin, zMax] with every `skyEvery`-th pixel sky (+inf).
std::vector<float> randomDepth(const Intrinsics& in, double zMin, double zMax, uint64_t seed,
                               int skyEvery = 7) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> logZ(std::log(zMin), std::log(zMax));
  std::vector<float> depth(size_t(in.pixelCount()));
  for (size_t i = 0; i < depth.size(); ++i) {
    depth[i] = (i % size_t(skyEvery) == 3) ? kInfF : float(std::exp(logZ(rng)));
  }
  return depth;
}

/// Image-plane (x, y) of pixel index k.
glm::dvec2 imagePoint(const Intrinsics& in, size_t k) {
  return {double(k % size_t(in.width)) + 0.5 - in.cx, double(k / size_t(in.width)) + 0.5 - in.cy};
}

/// Flow of the depth-image warp at one pixel from the double-precision point function.
glm::dvec2 pointFlow(double x, double y, double Z, double f, const Motion& p) {
  return depthImageWarpPoint(x, y, Z, f, p) - glm::dvec2(x, y);
}

/// Exact rigid motion of the pixel's 3D point (docs/design.md §3 ground truth), image-plane.
/// Sky (Z = +inf): rotate the direction (x/f, y/f, 1) only.
glm::dvec2 exactWarpPoint(double x, double y, double Z, double f, const Motion& p) {
  const bool sky = std::isinf(Z);
  const glm::dvec3 Pb = sky ? glm::dvec3(x / f, y / f, 1.0) : glm::dvec3(x * Z / f, y * Z / f, Z);
  const glm::dvec3 Pk = expSO3(p.rotation()) * Pb + (sky ? glm::dvec3(0.0) : p.translation());
  return {f * Pk.x / Pk.z, f * Pk.y / Pk.z};
}

TEST(DepthImageWarp, FrontoParallelPlaneClosedForm) {
  // Plane Z = 100 m, camera 10 m closer (Tz = −10): C = f (1 − 0.1), so x' = x / 0.9 and the
  // flow is x/9 (and y/9) everywhere.
  const Intrinsics in = testIntrinsics();
  const std::vector<float> depth(size_t(in.pixelCount()), 100.0f);
  FlowField flow;
  depthImageWarp(in, depth, Motion::single(Motion::Tz, -10.0), flow);
  ASSERT_EQ(flow.width, in.width);
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const glm::dvec2 xy = imagePoint(in, k);
    EXPECT_NEAR(flow.u[k], xy.x / 9.0, 1e-5);
    EXPECT_NEAR(flow.v[k], xy.y / 9.0, 1e-5);
  }
  EXPECT_TRUE(flow.mask.empty());
}

TEST(DepthImageWarp, PureRotationClosedForms) {
  // Ωz alone rotates the image plane to first order: flow (−Ωz y, Ωz x), independent of Z.
  const double f = 300, w = 0.01;
  const glm::dvec2 a = pointFlow(40, -25, 55, f, Motion::single(Motion::Wz, w));
  EXPECT_NEAR(a.x, -w * -25, 1e-12);
  EXPECT_NEAR(a.y, w * 40, 1e-12);
  // Ωy alone at the principal point: x' = f² Ωy / f = f Ωy.
  const glm::dvec2 b = pointFlow(0, 0, 80, f, Motion::single(Motion::Wy, w));
  EXPECT_NEAR(b.x, f * w, 1e-12);
  EXPECT_NEAR(b.y, 0.0, 1e-12);
}

TEST(DepthImageWarp, SkyAndBehind) {
  const double f = 300;
  // Sky: translation does not move it.
  const glm::dvec2 sky = pointFlow(10, 20, kInf, f, Motion(glm::dvec3(5, -3, -40), glm::dvec3(0)));
  EXPECT_EQ(sky, glm::dvec2(0.0));
  // A point 20 m ahead with the camera 30 m forward is behind: C = f (1 − 1.5) < 0.
  const glm::dvec2 behind = depthImageWarpPoint(0, 0, 20, f, Motion::single(Motion::Tz, -30));
  EXPECT_TRUE(std::isnan(behind.x) && std::isnan(behind.y));
  EXPECT_TRUE(std::isnan(depthImageWarpPoint(0, 0, 0.0, f, Motion()).x));
  EXPECT_TRUE(std::isnan(depthImageWarpPoint(0, 0, -5.0, f, Motion()).x));

  const Intrinsics in = testIntrinsics();
  std::vector<float> depth(size_t(in.pixelCount()), kInfF);
  depth[0] = 20.0f;
  depth[1] = std::numeric_limits<float>::quiet_NaN();
  FlowField flow;
  depthImageWarp(in, depth, Motion::single(Motion::Tz, -30), flow);
  EXPECT_TRUE(std::isnan(flow.u[0]) && std::isnan(flow.v[0]));
  EXPECT_TRUE(std::isnan(flow.u[1]));
  EXPECT_EQ(flow.u[2], 0.0f);  // sky under pure translation
  EXPECT_EQ(flow.v[2], 0.0f);
}

TEST(DepthImageWarp, DenseMatchesPointFunction) {
  const Intrinsics in = testIntrinsics();
  const std::vector<float> depth = randomDepth(in, 20, 3000, 11);
  const Motion p(glm::dvec3(0.4, -0.3, -1.8), glm::dvec3(0.004, -0.006, 0.008));
  FlowField flow;
  depthImageWarp(in, depth, p, flow);
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const glm::dvec2 xy = imagePoint(in, k);
    const glm::dvec2 ref = pointFlow(xy.x, xy.y, depth[k], in.fx, p);
    EXPECT_NEAR(flow.u[k], ref.x, kFloatTol) << k;
    EXPECT_NEAR(flow.v[k], ref.y, kFloatTol) << k;
  }
}

TEST(DepthImageWarp, RejectsBadInputs) {
  Intrinsics in = testIntrinsics();
  std::vector<float> depth(size_t(in.pixelCount()), 10.0f);
  FlowField flow;
  std::vector<float> shortDepth(depth.begin(), depth.end() - 1);
  EXPECT_THROW(depthImageWarp(in, shortDepth, Motion(), flow), InputError);
  in.fy = in.fx * 1.01;
  EXPECT_THROW(depthImageWarp(in, depth, Motion(), flow), InputError);
  EXPECT_THROW(linearize(in, depth, Motion()), InputError);
  EXPECT_THROW(IncrementalDepthImageWarp(in, depth, Motion(), Motion()), InputError);
}

TEST(LinearizedFlow, ScaleFactorsEqualFiniteDifferences) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> px(-160, 160), py(-120, 120), logZ(std::log(5.0),
                                                                            std::log(5000.0));
  std::uniform_real_distribution<double> trans(-2.0, 2.0), rot(-0.05, 0.05);
  const double f = 277.128;  // 320 px at 60° horizontal FOV
  for (int trial = 0; trial < 400; ++trial) {
    const double x = px(rng), y = py(rng);
    const double Z = trial % 5 == 0 ? kInf : std::exp(logZ(rng));
    const Motion p0(glm::dvec3(trans(rng), trans(rng), trans(rng)),
                    glm::dvec3(rot(rng), rot(rng), rot(rng)));
    if (std::isnan(depthImageWarpPoint(x, y, Z, f, p0).x)) continue;  // behind at p0
    const std::array<double, 12> J = scaleFactors(x, y, Z, f, p0);
    for (int d = 0; d < 6; ++d) {
      const Motion h = Motion::single(d, kFdStep);
      const glm::dvec2 fd = (depthImageWarpPoint(x, y, Z, f, p0 + h) -
                             depthImageWarpPoint(x, y, Z, f, p0 - h)) /
                            (2 * kFdStep);
      const double tolX = kFdRelTol * std::max(std::abs(J[size_t(d)]), kFdFloor);
      const double tolY = kFdRelTol * std::max(std::abs(J[size_t(6 + d)]), kFdFloor);
      EXPECT_NEAR(J[size_t(d)], fd.x, tolX) << "x' d" << d << " trial " << trial;
      EXPECT_NEAR(J[size_t(6 + d)], fd.y, tolY) << "y' d" << d << " trial " << trial;
    }
    EXPECT_EQ(J[1], 0.0);  // ∂x'/∂Ty
    EXPECT_EQ(J[6], 0.0);  // ∂y'/∂Tx
    if (std::isinf(Z)) {
      for (size_t d : {0, 2, 7, 8}) EXPECT_EQ(J[d], 0.0) << "sky translation factor " << d;
    }
  }
}

TEST(LinearizedFlow, PaperErrataOfEq10) {
  // The value the paper prints as Δ_yΩx (f B x / C²) is ∂y'/∂Ωy, and its "Δ_xΩy"
  // (−(f²/C + f B y/C²)) is ∂y'/∂Ωx (docs/design.md §3).
  const double x = 50, y = -30, Z = 120, f = 277;
  const Motion p0(glm::dvec3(0.2, 0.1, -1.0), glm::dvec3(0.01, 0.02, -0.01));
  const std::array<double, 12> J = scaleFactors(x, y, Z, f, p0);
  const double B = y + p0.wz() * x - f * p0.wx() + p0.ty() * f / Z;
  const double C = p0.wx() * y - p0.wy() * x + f + p0.tz() * f / Z;
  EXPECT_NEAR(J[10], f * B * x / (C * C), 1e-12);
  EXPECT_NEAR(J[9], -(f * f / C + f * B * y / (C * C)), 1e-12);
}

TEST(LinearizedFlow, LinearDofsHaveNoLinearizationError) {
  // Tx, Ty and Ωz alone enter the depth-image warp linearly (docs/design.md §3): the linearized
  // flow equals it for any offset from p0. Depths from 50 m keep the flows of 80 frames below
  // ~130 px, where float rounding (ulp ≤ 1.5e-5 px) stays below kFloatTol.
  const Intrinsics in = testIntrinsics();
  const std::vector<float> depth = randomDepth(in, 50, 3000, 31);
  const std::array<std::pair<int, double>, 3> dofs{
      {{Motion::Tx, 0.926}, {Motion::Ty, 0.926}, {Motion::Wz, 0.00524}}};  // 100 km/h, 9°/s
  for (const auto& [dof, perFrame] : dofs) {
    const LinearizedFlow lf = linearize(in, depth, Motion::single(dof, 10 * perFrame));
    FlowField di, lin;
    for (int k : {0, 1, 5, 20, 40, 80}) {
      const Motion p = Motion::single(dof, k * perFrame);
      depthImageWarp(in, depth, p, di);
      evaluate(lf, p, lin);
      EXPECT_LT(maxAbsDiff(di, lin), kFloatTol) << motionParameterName(dof) << " frame " << k;
    }
  }
}

TEST(LinearizedFlow, ErrorGrowsQuadraticallyWithOffset) {
  // First-order Taylor: the remainder is ½ δᵀ H δ + O(δ³), so doubling the offset from p0
  // multiplies the error by ≈ 4. Double-precision point functions, so no float noise.
  const double f = 277.128;
  const Motion p0(glm::dvec3(0.0, 0.0, -1.0), glm::dvec3(0.0));
  const std::array<Motion, 4> directions{
      Motion::single(Motion::Tz, -0.2), Motion::single(Motion::Wx, 0.002),
      Motion::single(Motion::Wy, 0.002),
      Motion(glm::dvec3(0.1, -0.05, -0.2), glm::dvec3(0.001, 0.002, -0.003))};
  constexpr double kRatioTol = 0.05;  // the O(δ³) term shifts the ratio by ~δ relative
  for (const Motion& dir : directions) {
    for (const glm::dvec3 pixel : {glm::dvec3(120, 90, 40), glm::dvec3(-80, 30, 150),
                                   glm::dvec3(10, -100, 400)}) {
      const auto J = scaleFactors(pixel.x, pixel.y, pixel.z, f, p0);
      const glm::dvec2 x0 = depthImageWarpPoint(pixel.x, pixel.y, pixel.z, f, p0);
      auto error = [&](double scale) {
        const Motion d = dir * scale;
        glm::dvec2 lin = x0;
        for (size_t k = 0; k < 6; ++k) {
          lin.x += J[k] * d.p[k];
          lin.y += J[6 + k] * d.p[k];
        }
        return glm::length(depthImageWarpPoint(pixel.x, pixel.y, pixel.z, f, p0 + d) - lin);
      };
      const double e1 = error(0.5), e2 = error(1.0);
      ASSERT_GT(e1, 0.0);
      EXPECT_NEAR(e2 / e1, 4.0, 4.0 * kRatioTol) << pixel.x << "," << pixel.y;
    }
  }
}

TEST(DepthImageWarp, SmallRotationErrorGrowsAsThetaSquared) {
  // The small-rotation operator (paper eq. 1) is I + [Ω]x: its error against the exact
  // rotation is O(θ²), so doubling θ multiplies it by ≈ 4.
  const double f = 277.128;
  constexpr double kRatioTol = 0.05;
  for (const glm::dvec3 axis : {glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1),
                                glm::normalize(glm::dvec3(0.2, 1, 0.6))}) {
    for (const glm::dvec3 pixel : {glm::dvec3(120, 90, 40), glm::dvec3(-80, 30, kInf)}) {
      auto error = [&](double theta) {
        const Motion p(glm::dvec3(0.3, -0.2, -1.0), theta * axis);
        return glm::length(depthImageWarpPoint(pixel.x, pixel.y, pixel.z, f, p) -
                           exactWarpPoint(pixel.x, pixel.y, pixel.z, f, p));
      };
      const double e1 = error(0.005), e2 = error(0.01);
      ASSERT_GT(e1, 0.0);
      EXPECT_NEAR(e2 / e1, 4.0, 4.0 * kRatioTol) << axis.x << axis.y << axis.z;
    }
  }
}

TEST(LinearizedFlow, DenseMatchesDoubleFormula) {
  const Intrinsics in = testIntrinsics();
  const std::vector<float> depth = randomDepth(in, 20, 3000, 41);
  const Motion p0(glm::dvec3(0.1, -0.2, -9.0), glm::dvec3(0.005, 0.02, 0.01));
  const Motion p = p0 * 1.7;
  const LinearizedFlow lf = linearize(in, depth, p0);
  EXPECT_EQ(lf.pixelCount(), size_t(in.pixelCount()));
  EXPECT_EQ(lf.bytes(), 48 * size_t(in.pixelCount()));
  FlowField flow;
  evaluate(lf, p, flow);
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const glm::dvec2 xy = imagePoint(in, k);
    const double Z = depth[k];
    const auto J = scaleFactors(xy.x, xy.y, Z, in.fx, p0);
    glm::dvec2 ref = pointFlow(xy.x, xy.y, Z, in.fx, p0);
    for (size_t d = 0; d < 6; ++d) {
      ref.x += J[d] * (p.p[d] - p0.p[d]);
      ref.y += J[6 + d] * (p.p[d] - p0.p[d]);
    }
    EXPECT_NEAR(flow.u[k], ref.x, kFloatTol) << k;
    EXPECT_NEAR(flow.v[k], ref.y, kFloatTol) << k;
  }
  // At p0 itself the linearized flow is the depth-image warp.
  FlowField di, lin;
  depthImageWarp(in, depth, p0, di);
  evaluate(lf, p0, lin);
  EXPECT_LT(maxAbsDiff(di, lin), kFloatTol);
}

// Per-frame motions of the paper's full flight (Table 2) at 30 fps: Ty 12.5 km/h, Tz 125 km/h,
// Rx 0.6, Ry 3, Rz 3 °/s, as point motion (opposite sign of the ego-motion). The depth range
// [300 m, 3 km] keeps the flows after 30 frames below ~30 px, where the float bound of the
// incremental forms is below 1e-4 px (depth_image_warp.h, linearized_flow.h).
Motion fullFlightStep() {
  const double dt = 1.0 / 30.0, deg = std::numbers::pi / 180.0;
  return Motion(glm::dvec3(0.0, -12.5 / 3.6 * dt, -125.0 / 3.6 * dt),
                glm::dvec3(-0.6 * deg * dt, -3.0 * deg * dt, -3.0 * deg * dt));
}

TEST(IncrementalDepthImageWarp, EqualsGeneralAfter30Frames) {
  const Intrinsics in = Intrinsics::fromHfov(160, 120, 60.0);
  const std::vector<float> depth = randomDepth(in, 300, 3000, 51);
  const Motion dp = fullFlightStep();
  const Motion pFirst = dp * 0.5;
  for (const Motion ddp : {Motion(), dp * (1.0 / 30.0)}) {
    IncrementalDepthImageWarp inc(in, depth, pFirst, dp, ddp);
    FlowField a, b;
    double worst = 0;
    for (int k = 0; k <= 30; ++k) {
      ASSERT_EQ(inc.frame(), k);
      inc.next(a);
      depthImageWarp(in, depth, inc.motionAt(k), b);
      worst = std::max(worst, maxAbsDiff(a, b));
    }
    EXPECT_LT(worst, kFloatTol);
    std::printf("incremental DI vs per-frame, 30 frames%s: max %.2g px\n",
                ddp == Motion() ? "" : " (accelerated)", worst);
    EXPECT_GT(std::abs(b.u[size_t(in.width) + 5]), 1.0);  // the test moves pixels by pixels
  }
}

TEST(IncrementalLinearizedFlow, EqualsGeneralAfter30Frames) {
  const Intrinsics in = Intrinsics::fromHfov(160, 120, 60.0);
  const std::vector<float> depth = randomDepth(in, 300, 3000, 61);
  const Motion dp = fullFlightStep();
  const LinearizedFlow lf = linearize(in, depth, dp * 15.0);
  for (const Motion ddp : {Motion(), dp * (1.0 / 30.0)}) {
    IncrementalLinearizedFlow inc(lf, Motion(), dp, ddp);
    FlowField a, b;
    double worst = 0;
    for (int k = 0; k <= 30; ++k) {
      inc.next(a);
      evaluate(lf, inc.motionAt(k), b);
      if (k == 0) {
        EXPECT_EQ(maxAbsDiff(a, b), 0.0);  // same float operations at frame 0
      }
      worst = std::max(worst, maxAbsDiff(a, b));
    }
    EXPECT_LT(worst, kFloatTol);
    std::printf("incremental LF vs general, 30 frames%s: max %.2g px\n",
                ddp == Motion() ? "" : " (accelerated)", worst);
  }
  EXPECT_EQ(IncrementalLinearizedFlow(lf, Motion(), dp, dp).motionAt(3), dp * 6.0);
}

TEST(FlowModels, BitIdenticalAcrossThreadCounts) {
  const Intrinsics in = Intrinsics::fromHfov(160, 120, 60.0);
  const std::vector<float> depth = randomDepth(in, 20, 3000, 71);
  const Motion p(glm::dvec3(0.3, -0.1, -2.0), glm::dvec3(0.003, 0.004, -0.002));
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    std::vector<FlowField> out(3);
    depthImageWarp(in, depth, p, out[0]);
    const LinearizedFlow lf = linearize(in, depth, p * 0.5);
    evaluate(lf, p, out[1]);
    IncrementalDepthImageWarp inc(in, depth, p, p);
    inc.next(out[2]);
    inc.next(out[2]);
    return out;
  };
  const auto one = run(1), two = run(2);
  ASSERT_EQ(one.size(), two.size());
  for (size_t m = 0; m < one.size(); ++m) {
    EXPECT_EQ(0, std::memcmp(one[m].u.data(), two[m].u.data(), one[m].u.size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(one[m].v.data(), two[m].v.data(), one[m].v.size() * sizeof(float)));
  }
}

TEST(FlowModels, OutputBuffersAreReusedWithoutStaleValues) {
  const Intrinsics in = testIntrinsics();
  const std::vector<float> depth = randomDepth(in, 20, 3000, 81);
  FlowField flow;
  flow.allocate(in.width, in.height, WithMask::kYes);
  depthImageWarp(in, depth, Motion::single(Motion::Wz, 0.01), flow);
  EXPECT_TRUE(flow.mask.empty());
  FlowField fresh;
  depthImageWarp(in, depth, Motion::single(Motion::Tx, 0.5), flow);
  depthImageWarp(in, depth, Motion::single(Motion::Tx, 0.5), fresh);
  EXPECT_EQ(maxAbsDiff(flow, fresh), 0.0);
}

TEST(FlowModels, ResetAndReuseEqualFreshObjects) {
  const Intrinsics in = testIntrinsics();
  const std::vector<float> depthA = randomDepth(in, 20, 3000, 91), depthB = randomDepth(in, 30, 900, 92);
  const Motion p0(glm::dvec3(0.1, 0.0, -1.0), glm::dvec3(0.001, 0.003, 0.0));
  const Motion dp = p0 * 0.1;
  LinearizedFlow reused = linearize(in, depthA, p0 * 3.0);
  linearize(in, depthB, p0, reused);
  const LinearizedFlow fresh = linearize(in, depthB, p0);
  EXPECT_EQ(reused.opx, fresh.opx);
  EXPECT_EQ(reused.dyWx, fresh.dyWx);
  EXPECT_EQ(reused.p0, p0);

  IncrementalDepthImageWarp di(in, depthA, p0, dp, dp);
  IncrementalLinearizedFlow lf(reused, p0 * 2.0, dp);
  FlowField a, b;
  for (int k = 0; k < 3; ++k) di.next(a), lf.next(a);
  di.reset(in, depthB, p0, dp);
  lf.reset(fresh, p0, dp, dp);
  IncrementalDepthImageWarp diFresh(in, depthB, p0, dp);
  IncrementalLinearizedFlow lfFresh(fresh, p0, dp, dp);
  for (int k = 0; k < 3; ++k) {
    di.next(a), diFresh.next(b);
    EXPECT_EQ(maxAbsDiff(a, b), 0.0);
    lf.next(a), lfFresh.next(b);
    EXPECT_EQ(maxAbsDiff(a, b), 0.0);
  }
  EXPECT_EQ(di.frame(), 3);
}

}  // namespace
}  // namespace warpcheck
