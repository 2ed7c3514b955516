// Per-frame metrics (docs/design.md §4): hand-computed small fields, the published Fl and AAE
// definitions, set selection by mask and depth, missing values, thread-count determinism, PSNR.
#include <warpcheck/validate/metrics/metrics.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {
namespace {

// Sums of a handful of doubles: only the last bits of rounding may differ from the hand value.
constexpr double kTol = 1e-12;
// 0.1 is not representable in float; the rounded samples move the 20 dB PSNR by ~1e-6 dB.
constexpr double kPsnrTolDb = 1e-5;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

double deg(double radians) { return radians * 180.0 / std::numbers::pi; }

uint8_t cls(PixelClass c) { return uint8_t(c); }

/// Builds truth and estimate fields of size w×h from per-pixel (u, v) lists.
struct Case {
  FlowField truth, estimate;
  std::vector<float> depth;
  Case(int w, int h) : depth(size_t(w) * size_t(h), 10.0f) {
    truth.allocate(w, h, WithMask::kYes);
    estimate.allocate(w, h, WithMask::kNo);
  }
  void set(size_t idx, float ut, float vt, float ue, float ve, PixelClass c) {
    truth.u[idx] = ut;
    truth.v[idx] = vt;
    estimate.u[idx] = ue;
    estimate.v[idx] = ve;
    truth.mask[idx] = cls(c);
  }
  FrameMetrics run() const { return compareFlows(truth, estimate, depth); }
};

// A 3×2 field with one pixel of each interesting class (row-major idx = j·3 + i):
//   idx 0 Visible     truth (0,0)    est (3,4)     EPE 5   (Fl outlier: 5 > 3, 5 > 5 % of 0)
//   idx 1 Visible     truth (1,0)    est (1,0)     EPE 0
//   idx 2 Occluded    truth (2,0)    est (2,1)     EPE 1
//   idx 3 OutOfFrame  truth (0,-2)   est (0,-2.5)  EPE 0.5 (not > 0.5)
//   idx 4 Behind      truth (5,5)    est (0,0)     excluded from both sets
//   idx 5 Sky         depth +inf                   excluded from both sets
Case handCase() {
  Case c(3, 2);
  c.set(0, 0, 0, 3, 4, PixelClass::Visible);
  c.set(1, 1, 0, 1, 0, PixelClass::Visible);
  c.set(2, 2, 0, 2, 1, PixelClass::Occluded);
  c.set(3, 0, -2, 0, -2.5f, PixelClass::OutOfFrame);
  c.set(4, 5, 5, 0, 0, PixelClass::Behind);
  c.set(5, 0, 0, 0, 0, PixelClass::Sky);
  c.depth[5] = kInf;
  return c;
}

TEST(Metrics, HandComputedAllSet) {
  const FrameMetrics m = handCase().run();
  const FlowStats& s = m.all;  // EPEs {5, 0, 1, 0.5}
  EXPECT_EQ(s.count, 4u);
  EXPECT_EQ(s.missing, 0u);
  EXPECT_NEAR(s.meanPx, 6.5 / 4, kTol);
  EXPECT_NEAR(s.rmsPx, std::sqrt((25 + 0 + 1 + 0.25) / 4), kTol);
  EXPECT_EQ(s.maxPx, 5.0);
  EXPECT_EQ(s.maxI, 0);
  EXPECT_EQ(s.maxJ, 0);
  // Sorted {0, 0.5, 1, 5}; nearest rank ⌈P·4/100⌉: p50 → rank 2, p95/p99 → rank 4.
  EXPECT_EQ(s.p50Px, 0.5);
  EXPECT_EQ(s.p95Px, 5.0);
  EXPECT_EQ(s.p99Px, 5.0);
  EXPECT_EQ(s.over05Frac, 0.5);  // 5 and 1; 0.5 itself is not over
  EXPECT_EQ(s.over1Frac, 0.25);  // 1 itself is not over
  EXPECT_EQ(s.over3Frac, 0.25);
  EXPECT_EQ(s.flFrac, 0.25);
  // Angles of (u,v,1) vs (u_gt,v_gt,1): cos = (u·u_gt + v·v_gt + 1) / (|.|·|.|).
  const double a0 = deg(std::acos(1.0 / std::sqrt(26.0)));          // (3,4) vs (0,0)
  const double a2 = deg(std::acos(5.0 / std::sqrt(6.0 * 5.0)));     // (2,1) vs (2,0)
  const double a3 = deg(std::acos(6.0 / std::sqrt(7.25 * 5.0)));    // (0,-2.5) vs (0,-2)
  EXPECT_NEAR(s.aaeDeg, (a0 + 0 + a2 + a3) / 4, kTol);
}

TEST(Metrics, HandComputedNocSetAndCounts) {
  const FrameMetrics m = handCase().run();
  const FlowStats& s = m.noc;  // Visible only: EPEs {5, 0}
  EXPECT_EQ(s.count, 2u);
  EXPECT_NEAR(s.meanPx, 2.5, kTol);
  EXPECT_NEAR(s.rmsPx, std::sqrt(12.5), kTol);
  EXPECT_EQ(s.maxPx, 5.0);
  EXPECT_EQ(s.p50Px, 0.0);  // rank ⌈0.5·2⌉ = 1
  EXPECT_EQ(s.p95Px, 5.0);  // rank ⌈1.9⌉ = 2
  EXPECT_EQ(s.over05Frac, 0.5);
  EXPECT_EQ(s.flFrac, 0.5);
  EXPECT_NEAR(s.aaeDeg, deg(std::acos(1.0 / std::sqrt(26.0))) / 2, kTol);
  EXPECT_EQ(m.counts.visible, 2u);
  EXPECT_EQ(m.counts.occluded, 1u);
  EXPECT_EQ(m.counts.outOfFrame, 1u);
  EXPECT_EQ(m.counts.behind, 1u);
  EXPECT_EQ(m.counts.sky, 1u);
}

TEST(Metrics, KittiFlNeedsBothAbsoluteAndRelative) {
  // KITTI 2015: an outlier has EPE > 3 px AND EPE > 5 % of |truth|.
  Case c(4, 1);
  c.set(0, 100, 0, 104, 0, PixelClass::Visible);  // EPE 4 > 3 but 4 < 5 = 5 % of 100: inlier
  c.set(1, 100, 0, 106, 0, PixelClass::Visible);  // EPE 6 > 3 and > 5: outlier
  c.set(2, 0, 0, 2, 0, PixelClass::Visible);      // EPE 2 < 3: inlier though 100 % relative
  c.set(3, 0, 30, 0, 33.5f, PixelClass::Visible); // EPE 3.5 > 3 and > 1.5: outlier
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.flFrac, 0.5);
  EXPECT_EQ(m.all.over3Frac, 0.75);
}

TEST(Metrics, AngularErrorKnownAngles) {
  Case c(1, 1);
  c.set(0, 0, 0, 1, 0, PixelClass::Visible);  // (1,0,1) vs (0,0,1): 45°
  EXPECT_NEAR(c.run().all.aaeDeg, 45.0, kTol);
  c.set(0, 0, 0, 0, -1, PixelClass::Visible);  // direction does not matter
  EXPECT_NEAR(c.run().all.aaeDeg, 45.0, kTol);
  c.set(0, 1, 0, -1, 0, PixelClass::Visible);  // (-1,0,1)·(1,0,1) = 0: 90°
  EXPECT_NEAR(c.run().all.aaeDeg, 90.0, kTol);
  // Identical large vectors: the cosine may round above 1; the clamp keeps acos finite.
  c.set(0, 1234.567f, -987.25f, 1234.567f, -987.25f, PixelClass::Visible);
  const double same = c.run().all.aaeDeg;
  EXPECT_TRUE(std::isfinite(same));
  EXPECT_NEAR(same, 0.0, 1e-5);  // acos near 1 resolves ~1e-8 rad
}

TEST(Metrics, DepthAndMaskSelectSets) {
  Case c(4, 1);
  c.set(0, 0, 0, 1, 0, PixelClass::Visible);
  c.set(1, 0, 0, 2, 0, PixelClass::Visible);
  c.depth[1] = kNaNf;  // no finite base depth: in neither set
  c.set(2, 0, 0, 4, 0, PixelClass::Occluded);
  c.set(3, 0, 0, 8, 0, PixelClass::Sky);  // sky with a (bogus) finite depth: still excluded
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.count, 2u);  // pixels 0 and 2
  EXPECT_NEAR(m.all.meanPx, 2.5, kTol);
  EXPECT_EQ(m.all.maxI, 2);
  EXPECT_EQ(m.noc.count, 1u);  // pixel 0
  EXPECT_EQ(m.noc.meanPx, 1.0);
  EXPECT_EQ(m.counts.visible, 2u);  // counts cover the whole frame, whatever the depth
  EXPECT_EQ(m.counts.sky, 1u);
}

TEST(Metrics, NonFiniteEstimateIsMissingNotAnError) {
  Case c(3, 1);
  c.set(0, 0, 0, 1, 0, PixelClass::Visible);
  c.set(1, 0, 0, kNaNf, 0, PixelClass::Visible);
  c.set(2, 0, 0, 0, kNaNf, PixelClass::Occluded);
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.count, 1u);
  EXPECT_EQ(m.all.missing, 2u);
  EXPECT_EQ(m.noc.missing, 1u);
  EXPECT_EQ(m.all.meanPx, 1.0);
  EXPECT_EQ(m.all.truthMissing, 0u);
  c.truth.u[0] = kNaNf;  // a non-finite truth is counted apart
  const FrameMetrics t = c.run();
  EXPECT_EQ(t.all.truthMissing, 1u);
  EXPECT_EQ(t.all.count, 0u);
  EXPECT_TRUE(std::isnan(t.all.meanPx));
  EXPECT_TRUE(std::isnan(t.all.p50Px));
  EXPECT_EQ(t.all.maxI, -1);
}

TEST(Metrics, NearestRankPercentiles) {
  // EPEs 1..10 in scrambled order: rank ⌈P·10/100⌉ → p50 = 5, p95 = p99 = 10.
  Case c(10, 1);
  const int order[] = {7, 3, 10, 1, 9, 2, 6, 4, 8, 5};
  for (size_t k = 0; k < 10; ++k) c.set(k, 0, 0, float(order[k]), 0, PixelClass::Visible);
  FrameMetrics m = c.run();
  EXPECT_EQ(m.all.p50Px, 5.0);
  EXPECT_EQ(m.all.p95Px, 10.0);
  EXPECT_EQ(m.all.p99Px, 10.0);
  EXPECT_EQ(m.all.maxI, 2);
  // 1..200: p50 → rank 100, p95 → 190, p99 → 198.
  Case d(20, 10);
  for (size_t k = 0; k < 200; ++k)
    d.set(k, 0, 0, 0, float((k * 37) % 200 + 1), PixelClass::Visible);
  m = d.run();
  EXPECT_EQ(m.all.p50Px, 100.0);
  EXPECT_EQ(m.all.p95Px, 190.0);
  EXPECT_EQ(m.all.p99Px, 198.0);
}

TEST(Metrics, MaxTieKeepsFirstPixelInRowMajorOrder) {
  Case c(3, 3);
  for (size_t k = 0; k < 9; ++k) c.set(k, 0, 0, 1, 0, PixelClass::Visible);
  c.set(5, 0, 0, 2, 0, PixelClass::Visible);  // (2, 1)
  c.set(7, 0, 0, 0, 2, PixelClass::Visible);  // (1, 2), same EPE, later
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.maxI, 2);
  EXPECT_EQ(m.all.maxJ, 1);
}

TEST(Metrics, BadInputsThrowInputError) {
  Case c = handCase();
  c.truth.mask[3] = 7;
  EXPECT_THROW(c.run(), InputError);
  c = handCase();
  c.truth.mask.clear();
  EXPECT_THROW(c.run(), InputError);
  c = handCase();
  c.depth.pop_back();
  EXPECT_THROW(c.run(), InputError);
  c = handCase();
  c.estimate.allocate(2, 3, WithMask::kNo);
  EXPECT_THROW(c.run(), InputError);
}

/// A larger pseudo-random field (fixed LCG) with every class, NaNs and sky.
Case randomCase(int w, int h) {
  Case c(w, h);
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1.0p-53;
  };
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) {
    const double r = next();
    const auto pc = PixelClass(int(next() * 5));
    const float ut = float(20 * next() - 10), vt = float(20 * next() - 10);
    c.set(k, ut, vt, ut + float(8 * next() - 4) * float(r), vt + float(2 * next() - 1), pc);
    if (next() < 0.01) c.estimate.u[k] = kNaNf;
    if (pc == PixelClass::Sky) c.depth[k] = kInf;
  }
  return c;
}

std::vector<double> flatten(const FrameMetrics& m) {
  std::vector<double> out;
  for (auto& [name, value] : frameColumns("x", m)) out.push_back(value);
  for (const FlowStats* s : {&m.all, &m.noc})
    for (double v : {double(s->count), double(s->missing), double(s->truthMissing),
                     double(s->maxI), double(s->maxJ)})
      out.push_back(v);
  for (size_t v : {m.counts.visible, m.counts.occluded, m.counts.outOfFrame, m.counts.behind,
                   m.counts.sky})
    out.push_back(double(v));
  return out;
}

TEST(Metrics, BitIdenticalForOneAndTwoThreads) {
  const Case c = randomCase(257, 193);
  std::vector<double> one, two, reused;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = flatten(c.run());
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = flatten(c.run());
    MetricsScratch scratch;
    compareFlows(c.truth, c.estimate, c.depth, c.truth.mask, scratch);
    reused = flatten(compareFlows(c.truth, c.estimate, c.depth, c.truth.mask, scratch));
  }
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(one.data(), reused.data(), one.size() * sizeof(double)));
}

TEST(Metrics, MatchesSerialReferenceOnRandomField) {
  // Independent straightforward computation: full sort for the percentiles, one serial sum.
  const Case c = randomCase(64, 48);
  const FrameMetrics m = c.run();
  std::vector<double> errors;
  size_t missing = 0;
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) {
    const auto pc = PixelClass(c.truth.mask[k]);
    if (pc != PixelClass::Visible) continue;
    if (std::isnan(c.estimate.u[k])) {
      ++missing;
      continue;
    }
    errors.push_back(std::hypot(double(c.estimate.u[k]) - c.truth.u[k],
                                double(c.estimate.v[k]) - c.truth.v[k]));
  }
  std::sort(errors.begin(), errors.end());
  double sum = 0;
  for (double e : errors) sum += e;
  const size_t n = errors.size();
  EXPECT_EQ(m.noc.count, n);
  EXPECT_EQ(m.noc.missing, missing);
  EXPECT_NEAR(m.noc.meanPx, sum / double(n), kTol);
  EXPECT_NEAR(m.noc.maxPx, errors.back(), kTol);
  // hypot and sqrt(du²+dv²) may differ in the last bit; the rank chosen must not.
  EXPECT_NEAR(m.noc.p50Px, errors[(50 * n + 99) / 100 - 1], kTol);
  EXPECT_NEAR(m.noc.p95Px, errors[(95 * n + 99) / 100 - 1], kTol);
  EXPECT_NEAR(m.noc.p99Px, errors[(99 * n + 99) / 100 - 1], kTol);
}

TEST(Metrics, ColumnNamesFollowTheCsvContract) {
  EXPECT_EQ(columnName("total", "noc", "mean_px"), "total_noc_mean_px");
  const FrameMetrics m = handCase().run();
  const auto stats = statColumns(m.all);
  const char* expected[] = {"mean_px",     "rms_px",     "max_px",     "p50_px",
                            "p95_px",      "p99_px",     "over05_frac", "over1_frac",
                            "over3_frac",  "fl_frac",    "aae_deg"};
  ASSERT_EQ(stats.size(), std::size(expected));
  for (size_t k = 0; k < stats.size(); ++k) EXPECT_EQ(stats[k].first, expected[k]);
  EXPECT_EQ(stats[0].second, m.all.meanPx);
  const auto cols = frameColumns("small_rotation", m);
  ASSERT_EQ(cols.size(), 22u);
  EXPECT_EQ(cols[0].first, "small_rotation_all_mean_px");
  EXPECT_EQ(cols[21].first, "small_rotation_noc_aae_deg");
  EXPECT_EQ(cols[11].second, m.noc.meanPx);
}

TEST(Metrics, PsnrOfKnownDifference) {
  const size_t pixels = 16;
  std::vector<float> a(pixels * 3, 0.3f), b(pixels * 3, 0.4f);
  std::vector<uint8_t> covered(pixels, 1);
  // Constant 0.1 error: MSE 0.01 → 10·log10(1/0.01) = 20 dB.
  EXPECT_NEAR(psnrCovered(a, b, 3, covered, {}), 20.0, kPsnrTolDb);
  // Uncovered or out-of-set pixels do not count, whatever their values.
  covered[3] = 0;
  a[3 * 3] = 100.0f;
  std::vector<uint8_t> set(pixels, 1);
  set[5] = 0;
  b[5 * 3 + 1] = -50.0f;
  EXPECT_NEAR(psnrCovered(a, b, 3, covered, set), 20.0, kPsnrTolDb);
  // Exact case: 0.5 vs 0.625 → MSE 1/64 → 10·log10(64) dB; values above 1 clamp to 1.
  std::fill(a.begin(), a.end(), 0.5f);
  std::fill(b.begin(), b.end(), 0.625f);
  EXPECT_NEAR(psnrCovered(a, b, 3, covered, set), 10.0 * std::log10(64.0), kTol);
  std::fill(a.begin(), a.end(), 1.5f);
  std::fill(b.begin(), b.end(), 1.0f);
  EXPECT_EQ(psnrCovered(a, b, 3, covered, set), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(psnrCovered(a, b, 3, std::vector<uint8_t>(pixels, 0), {})));
  EXPECT_THROW(psnrCovered(a, std::vector<float>(3), 3, covered, {}), InputError);
}

TEST(Metrics, HoleFraction) {
  const std::vector<uint8_t> covered = {1, 0, 1, 0, 1};
  EXPECT_EQ(holeFraction(covered, {}), 0.4);
  const std::vector<uint8_t> set = {1, 1, 1, 0, 0};
  EXPECT_EQ(holeFraction(covered, set), 1.0 / 3.0);
  EXPECT_TRUE(std::isnan(holeFraction(covered, std::vector<uint8_t>(5, 0))));
  EXPECT_THROW(holeFraction(covered, std::vector<uint8_t>(4, 1)), InputError);
}

}  // namespace
}  // namespace warpcheck

// ---- missing estimates: density, never a lower error (issue 11 item 5) ------------------

namespace warpcheck {
namespace {

// 4×2, every pixel Visible, truth (1, 0); the estimate is exact where given.
Case densityCase() {
  Case c(4, 2);
  for (size_t i = 0; i < 8; ++i) c.set(i, 1, 0, 1, 0, PixelClass::Visible);
  return c;
}

TEST(MetricsDensity, AllNaNEstimateHasDensityZeroAndUnknownError) {
  Case c = densityCase();
  for (size_t i = 0; i < 8; ++i) c.estimate.u[i] = kNaNf;
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.count, 0u);
  EXPECT_EQ(m.all.missing, 8u);
  EXPECT_EQ(estimateDensity(m.all), 0.0);
  EXPECT_TRUE(estimateMissing(m.all));
  EXPECT_TRUE(std::isnan(m.all.meanPx));  // reported as missing, not as 0 px
}

TEST(MetricsDensity, HalfTheImageNaNHasDensityOneHalf) {
  Case c = densityCase();
  for (size_t i = 0; i < 4; ++i) c.estimate.v[i] = kNaNf;  // the top row
  const FrameMetrics m = c.run();
  EXPECT_EQ(estimateDensity(m.all), 0.5);
  EXPECT_EQ(estimateDensity(m.noc), 0.5);
  EXPECT_FALSE(estimateMissing(m.all));
  EXPECT_EQ(m.all.meanPx, 0.0);  // over the estimated half only, read with its density
}

TEST(MetricsDensity, InfiniteEstimateAtVisiblePixelsCountsAsMissing) {
  Case c = densityCase();
  c.estimate.u[1] = kInf;
  c.estimate.u[6] = -kInf;
  c.estimate.v[7] = kInf;
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.missing, 3u);
  EXPECT_EQ(estimateDensity(m.all), 5.0 / 8.0);
  EXPECT_EQ(m.all.maxPx, 0.0);
}

TEST(MetricsDensity, EmptySetHasNoDensityAndNoMissingEstimate) {
  Case c = densityCase();
  for (size_t i = 0; i < 8; ++i) c.truth.mask[i] = cls(PixelClass::Sky);
  const FrameMetrics m = c.run();
  EXPECT_TRUE(std::isnan(estimateDensity(m.all)));
  EXPECT_FALSE(estimateMissing(m.all));
}

TEST(MetricsMeanOnly, BitIdenticalToCompareFlowsAllMean) {
  // The search's mean-only path must give the very double compareFlows gives (same sums in the
  // same order), on every class, NaN estimates and sky, for one and two threads.
  const Case c = randomCase(257, 193);
  const double full = c.run().all.meanPx;
  MetricsScratch scratch;
  double one = 0, two = 0;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = meanEndpointErrorAll(c.truth, c.estimate, c.depth, scratch);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = meanEndpointErrorAll(c.truth, c.estimate, c.depth, scratch);
  }
  EXPECT_EQ(0, std::memcmp(&full, &one, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&full, &two, sizeof(double)));
}

TEST(MetricsMeanOnly, HandCaseEmptySetAndBadMask) {
  Case c = handCase();
  MetricsScratch scratch;
  // all set: idx 0..3 with EPEs 5, 0, 1, 0.5.
  EXPECT_DOUBLE_EQ(meanEndpointErrorAll(c.truth, c.estimate, c.depth, scratch), 6.5 / 4);
  for (float& z : c.depth) z = kInf;
  EXPECT_TRUE(std::isnan(meanEndpointErrorAll(c.truth, c.estimate, c.depth, scratch)));
  c = handCase();
  c.truth.mask[4] = 9;
  EXPECT_THROW(meanEndpointErrorAll(c.truth, c.estimate, c.depth, scratch), InputError);
}

}  // namespace
}  // namespace warpcheck

// ---- compareFlowsBatch: every comparison of a frame in one pass (docs/design.md §4, §7) -----

#include <warpcheck/flow/vector_isa.h>

#include <array>
#include <bit>
#include <random>

namespace warpcheck {
namespace {

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// A second estimate for randomCase: the first one shifted, with its own holes and exact ties.
FlowField otherEstimate(const Case& c) {
  FlowField e = c.estimate;
  for (size_t k = 0; k < e.pixelCount(); ++k) {
    if (k % 7 == 0) e.u[k] = c.truth.u[k] + 1.0f;  // EPE exactly 1: ties across the frame
    if (k % 11 == 0) e.v[k] = kNaNf;
    if (k % 13 == 0) e.u[k] = c.truth.u[k], e.v[k] = c.truth.v[k];  // EPE 0
  }
  return e;
}

struct BatchCase {
  Case c = randomCase(257, 193);
  FlowField second = otherEstimate(c);
  // The linearization shape too: an estimate as the reference, judged on the truth's mask.
  std::array<FlowComparison, 3> comparisons{
      {{&c.truth, &c.estimate}, {&c.estimate, &second}, {&c.truth, &second}}};
  // The comparisons point into this object: a copy would point into the original.
  BatchCase() = default;
  BatchCase(const BatchCase&) = delete;
  BatchCase& operator=(const BatchCase&) = delete;

  std::vector<FrameMetrics> batch() const {
    std::vector<FrameMetrics> out(comparisons.size());
    MetricsScratch scratch;
    compareFlowsBatch(comparisons, c.depth, c.truth.mask, out, scratch);
    return out;
  }
};

std::vector<double> flattenAll(const std::vector<FrameMetrics>& ms) {
  std::vector<double> out;
  for (const FrameMetrics& m : ms) {
    const std::vector<double> one = flatten(m);
    out.insert(out.end(), one.begin(), one.end());
  }
  return out;
}

TEST(MetricsBatch, EqualsOneCallPerComparisonBitForBit) {
  const BatchCase b;
  const std::vector<FrameMetrics> batch = b.batch();
  MetricsScratch scratch;
  for (size_t k = 0; k < b.comparisons.size(); ++k) {
    const FlowComparison& cmp = b.comparisons[k];
    const FrameMetrics single =
        compareFlows(*cmp.reference, *cmp.estimate, b.c.depth, b.c.truth.mask, scratch);
    EXPECT_TRUE(sameBits(flatten(batch[k]), flatten(single))) << "comparison " << k;
  }
  EXPECT_GT(batch[1].all.truthMissing, 0u);  // the estimate as reference has holes
}

TEST(MetricsBatch, BitIdenticalForOneAndTwoThreadsAndReusedScratch) {
  const BatchCase b;
  std::vector<double> one, two, reused;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = flattenAll(b.batch());
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = flattenAll(b.batch());
    std::vector<FrameMetrics> out(b.comparisons.size());
    MetricsScratch scratch;
    compareFlowsBatch(b.comparisons, b.c.depth, b.c.truth.mask, out, scratch);
    compareFlowsBatch(b.comparisons, b.c.depth, b.c.truth.mask, out, scratch);
    reused = flattenAll(out);
  }
  EXPECT_TRUE(sameBits(one, two));
  EXPECT_TRUE(sameBits(one, reused));
}

TEST(MetricsBatch, StatisticsNotAskedForAreNaNAndTheRestUnchanged) {
  BatchCase b;
  const std::vector<FrameMetrics> full = b.batch();
  b.comparisons[0].percentiles = false;
  b.comparisons[1].angle = false;
  const std::vector<FrameMetrics> partial = b.batch();
  for (const FlowStats* s : {&partial[0].all, &partial[0].noc}) {
    EXPECT_TRUE(std::isnan(s->p50Px) && std::isnan(s->p95Px) && std::isnan(s->p99Px));
    EXPECT_FALSE(std::isnan(s->aaeDeg));
  }
  for (const FlowStats* s : {&partial[1].all, &partial[1].noc}) {
    EXPECT_TRUE(std::isnan(s->aaeDeg));
    EXPECT_FALSE(std::isnan(s->p95Px));
  }
  // Everything else bit for bit as with every statistic asked for.
  std::vector<FrameMetrics> masked = full;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (FlowStats* s : {&masked[0].all, &masked[0].noc}) s->p50Px = s->p95Px = s->p99Px = nan;
  for (FlowStats* s : {&masked[1].all, &masked[1].noc}) s->aaeDeg = nan;
  EXPECT_TRUE(sameBits(flattenAll(masked), flattenAll(partial)));
}

TEST(MetricsBatch, BadInputsThrowInputError) {
  BatchCase b;
  std::vector<FrameMetrics> out(b.comparisons.size());
  MetricsScratch scratch;
  std::vector<FrameMetrics> tooFew(1);
  EXPECT_THROW(compareFlowsBatch(b.comparisons, b.c.depth, b.c.truth.mask, tooFew, scratch),
               InputError);
  b.comparisons[2].estimate = nullptr;
  EXPECT_THROW(compareFlowsBatch(b.comparisons, b.c.depth, b.c.truth.mask, out, scratch),
               InputError);
  FlowField transposed;
  transposed.allocate(193, 257, WithMask::kNo);  // the same pixel count, another shape
  b.comparisons[2] = {&transposed, &transposed};
  EXPECT_THROW(compareFlowsBatch(b.comparisons, b.c.depth, b.c.truth.mask, out, scratch),
               InputError);
  BatchCase badMask;
  badMask.c.truth.mask[12345] = 5;
  EXPECT_THROW(compareFlowsBatch(badMask.comparisons, badMask.c.depth, badMask.c.truth.mask, out,
                                 scratch),
               InputError);
}

// ---- percentiles by selection against a full sort --------------------------------------------

/// A w×h frame whose EPE at pixel k is exactly |values[k]| (truth 0, estimate (value, 0): the
/// double sqrt of an exact square), every third pixel Occluded (in `all`, not in `noc`).
Case epeCase(const std::vector<float>& values, int w) {
  const int h = int(values.size()) / w;
  Case c(w, h);
  for (size_t k = 0; k < values.size(); ++k)
    c.set(k, 0, 0, values[k], 0, k % 3 == 1 ? PixelClass::Occluded : PixelClass::Visible);
  return c;
}

/// Nearest rank of the ascending std::sort, the definition in docs/metrics-notes.md.
double sortedRank(std::vector<double> v, int percent) {
  std::sort(v.begin(), v.end());
  const size_t rank = std::max<size_t>((size_t(percent) * v.size() + 99) / 100, 1);
  return v[rank - 1];
}

void expectPercentilesOfFullSort(const Case& c, const char* what) {
  const FrameMetrics m = c.run();
  std::vector<double> all, noc;
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) {
    const double e = std::fabs(double(c.estimate.u[k]));
    all.push_back(e);
    if (PixelClass(c.truth.mask[k]) == PixelClass::Visible) noc.push_back(e);
  }
  for (auto [stats, values] : {std::pair{&m.all, &all}, std::pair{&m.noc, &noc}}) {
    EXPECT_EQ(stats->p50Px, sortedRank(*values, 50)) << what;
    EXPECT_EQ(stats->p95Px, sortedRank(*values, 95)) << what;
    EXPECT_EQ(stats->p99Px, sortedRank(*values, 99)) << what;
  }
}

TEST(MetricsPercentiles, EqualAFullSortOnHardDistributions) {
  std::mt19937 rng(7);
  const size_t n = 240 * 101;
  std::vector<float> v(n);
  auto fill = [&](auto value) {
    for (float& x : v) x = float(value());
  };
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  fill([&] { return 5 * unit(rng); });
  expectPercentilesOfFullSort(epeCase(v, 240), "uniform");
  fill([&] { return std::floor(5 * unit(rng)) * 0.25; });  // five values, heavy ties
  expectPercentilesOfFullSort(epeCase(v, 240), "ties");
  fill([&] { return unit(rng) < 0.97 ? 0.0 : unit(rng); });  // p50 and p95 are zero
  expectPercentilesOfFullSort(epeCase(v, 240), "zeros");
  fill([&] { return 0.0; });
  expectPercentilesOfFullSort(epeCase(v, 240), "all zero");
  fill([&] { return 1.5; });
  expectPercentilesOfFullSort(epeCase(v, 240), "single value");
  fill([&] { return std::ldexp(unit(rng), int(200 * unit(rng)) - 120); });  // 1e-36 .. 1e24
  expectPercentilesOfFullSort(epeCase(v, 240), "wide range");
  // One huge outlier: the bins are coarse and nearly every value shares the first one.
  fill([&] { return 1.0 + 1e-3 * unit(rng); });
  v[4321] = 3e38f;
  expectPercentilesOfFullSort(epeCase(v, 240), "one bin");
  fill([&] { return unit(rng) < 0.5 ? -1.0 : unit(rng); });  // negative u: EPE is |u|
  expectPercentilesOfFullSort(epeCase(v, 240), "signs");
  expectPercentilesOfFullSort(epeCase({2.5f}, 1), "one pixel");
  expectPercentilesOfFullSort(epeCase({0.0f, 3.0f}, 2), "two pixels");
}

/// As expectPercentilesOfFullSort, for estimates with holes: the sort sees only the finite
/// values (a non-finite estimate is `missing`, outside every statistic).
void expectPercentilesOfFiniteValues(const Case& c, const char* what) {
  const FrameMetrics m = c.run();
  std::vector<double> all, noc;
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) {
    if (!std::isfinite(c.estimate.u[k])) continue;
    const double e = std::fabs(double(c.estimate.u[k]));
    all.push_back(e);
    if (PixelClass(c.truth.mask[k]) == PixelClass::Visible) noc.push_back(e);
  }
  ASSERT_EQ(m.all.count, all.size()) << what;
  ASSERT_EQ(m.noc.count, noc.size()) << what;
  for (auto [stats, values] : {std::pair{&m.all, &all}, std::pair{&m.noc, &noc}}) {
    if (values->empty()) continue;
    for (int percent : {50, 95, 99}) {
      const double got = percent == 50 ? stats->p50Px : percent == 95 ? stats->p95Px : stats->p99Px;
      const double want = sortedRank(*values, percent);
      EXPECT_EQ(std::bit_cast<uint64_t>(got), std::bit_cast<uint64_t>(want))
          << what << " p" << percent << ": " << got << " vs " << want;
    }
  }
}

TEST(MetricsPercentiles, EqualASortOfTheFiniteValuesOnAdversarialInputs) {
  constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
  constexpr float kInff = std::numeric_limits<float>::infinity();
  constexpr float kTiny = std::numeric_limits<float>::denorm_min();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const size_t n = 240 * 37;
  std::vector<float> v(n);
  auto fill = [&](auto value) {
    for (float& x : v) x = float(value());
  };
  fill([] { return 0.75; });  // every value equal
  expectPercentilesOfFiniteValues(epeCase(v, 240), "all equal");
  fill([&] {  // holes of every kind among the values
    const double r = unit(rng);
    return r < 0.1 ? kNaNf : r < 0.15 ? kInff : r < 0.2 ? -kInff : 3 * unit(rng);
  });
  expectPercentilesOfFiniteValues(epeCase(v, 240), "NaN and inf present");
  fill([] { return kNaNf; });
  v[5000] = 2.25f;  // one finite value: every percentile is it
  expectPercentilesOfFiniteValues(epeCase(v, 240), "one finite value");
  fill([&] {  // float subnormals (EPEs down to 1.4e-45) beside zeros and normal values
    const double r = unit(rng);
    return r < 0.3 ? kTiny * float(1 + int(100 * unit(rng))) : r < 0.5 ? 0.0 : unit(rng);
  });
  expectPercentilesOfFiniteValues(epeCase(v, 240), "subnormals");
  fill([&] { return unit(rng) < 0.6 ? -0.0 : unit(rng); });  // −0 gives the EPE +0
  expectPercentilesOfFiniteValues(epeCase(v, 240), "negative zero");
  fill([&] { return unit(rng) < 0.5 ? kTiny : 3e38; });  // the widest range of patterns
  expectPercentilesOfFiniteValues(epeCase(v, 240), "subnormal to 3e38");
}

TEST(MetricsPercentiles, EmptySetsAreNaN) {
  Case c = epeCase(std::vector<float>(600, 1.0f), 30);
  for (size_t k = 0; k < 600; ++k)
    if (k % 3 != 1) c.truth.mask[k] = cls(PixelClass::Sky);  // noc empty, all = the occluded
  const FrameMetrics m = c.run();
  EXPECT_EQ(m.all.count, 200u);
  EXPECT_EQ(m.all.p99Px, 1.0);
  EXPECT_EQ(m.noc.count, 0u);
  EXPECT_TRUE(std::isnan(m.noc.p50Px) && std::isnan(m.noc.p95Px) && std::isnan(m.noc.p99Px));
}

// ---- the angular error: libmvec's acos against std::acos -------------------------------------

// The AAE with the vector acos against the same sum with std::acos, on a random field: each
// angle is within a few ulp of std::acos (libmvec states ≤ 4 ulp for acos), so the mean of
// angles below 180° is within 4 · 180 · 2^-52 ≈ 1.6e-13 degrees plus the rounding of the sums;
// measured on the paper run: ≤ 3.6e-15 deg, 4.8e-16 relative (docs/metrics-notes.md).
constexpr double kAaeTolDeg = 1e-12;

double stdAcosAaeNoc(const Case& c) {
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) {
    if (PixelClass(c.truth.mask[k]) != PixelClass::Visible || std::isnan(c.estimate.u[k])) continue;
    const double ue = c.estimate.u[k], ve = c.estimate.v[k], ut = c.truth.u[k], vt = c.truth.v[k];
    const double dot = ue * ut + ve * vt + 1.0;
    const double norms = std::sqrt((ue * ue + ve * ve + 1.0) * (ut * ut + vt * vt + 1.0));
    sum += std::acos(std::clamp(dot / norms, -1.0, 1.0)) * (180.0 / std::numbers::pi);
    ++n;
  }
  return sum / double(n);
}

TEST(MetricsAngle, VectorAcosWithinTheStatedBoundOfStdAcos) {
  const Case c = randomCase(257, 193);
  EXPECT_NEAR(c.run().noc.aaeDeg, stdAcosAaeNoc(c), kAaeTolDeg);
}

TEST(MetricsAngle, KnownAnglesOverAWholeFrame) {
  // (1,0,1)·(0,1,1) = 1, |.|·|.| = 2: 60° at every pixel of a frame wide enough for the vector
  // path and its row tail (37 = 9·4 + 1).
  Case c(37, 11);
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) c.set(k, 0, 1, 1, 0, PixelClass::Visible);
  EXPECT_NEAR(c.run().all.aaeDeg, 60.0, kAaeTolDeg);
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) c.set(k, 1, 0, -1, 0, PixelClass::Visible);
  EXPECT_NEAR(c.run().all.aaeDeg, 90.0, kAaeTolDeg);  // (−1,0,1)·(1,0,1) = 0
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) c.set(k, 0, 0, 0, 0, PixelClass::Visible);
  EXPECT_EQ(c.run().all.aaeDeg, 0.0);  // acos(1) is exactly 0
}

TEST(MetricsAngle, TheVectorAcosOfOneIsPositiveZero) {
  // The acos skips four cosines of exactly 1 and writes +0 instead: valid only because the
  // vector acos of 1 is +0. Here one pixel of each group of four has cosine 1 and is the `noc`
  // set alone (the other three, at 60°, are occluded), so libmvec computes it and noc's AAE is
  // that angle bit for bit.
  Case c(8, 3);
  for (size_t k = 0; k < c.truth.pixelCount(); ++k) {
    if (k % 4 == 0) c.set(k, 0.5f, -2, 0.5f, -2, PixelClass::Visible);
    else c.set(k, 0, 1, 1, 0, PixelClass::Occluded);
  }
  for (VectorIsa isa : {VectorIsa::Sse2, VectorIsa::Avx2, VectorIsa::Avx512}) {
    if (!vectorIsaAvailable(isa)) continue;
    ScopedVectorIsa scoped(isa);
    const FrameMetrics m = c.run();
    EXPECT_EQ(m.noc.count, 6u);
    EXPECT_EQ(std::bit_cast<uint64_t>(m.noc.aaeDeg), 0u) << vectorIsaName(isa);
    EXPECT_NEAR(m.all.aaeDeg, 0.75 * 60.0, kAaeTolDeg) << vectorIsaName(isa);
  }
}

TEST(MetricsAngle, OnlyTheAngleDependsOnTheVectorIsa) {
  // Every statistic but the AAE is the same double on SSE2, AVX2 and AVX-512 (IEEE operations
  // only); the AAE is the same wherever AVX2 runs, as both wide kernels use libmvec's AVX2 acos.
  const BatchCase b;
  const auto withIsa = [&](VectorIsa isa) {
    ScopedVectorIsa scoped(isa);
    return b.batch();
  };
  const auto withoutAngle = [](std::vector<FrameMetrics> ms) {
    for (FrameMetrics& m : ms) m.all.aaeDeg = m.noc.aaeDeg = 0;
    return flattenAll(ms);
  };
  const std::vector<FrameMetrics> sse2 = withIsa(VectorIsa::Sse2);
  for (VectorIsa isa : {VectorIsa::Avx2, VectorIsa::Avx512}) {
    if (!vectorIsaAvailable(isa)) continue;
    const std::vector<FrameMetrics> wide = withIsa(isa);
    EXPECT_TRUE(sameBits(withoutAngle(sse2), withoutAngle(wide))) << vectorIsaName(isa);
    for (size_t c = 0; c < wide.size(); ++c) {
      EXPECT_NEAR(sse2[c].all.aaeDeg, wide[c].all.aaeDeg, kAaeTolDeg) << vectorIsaName(isa);
    }
  }
  if (vectorIsaAvailable(VectorIsa::Avx512)) {
    EXPECT_TRUE(
        sameBits(flattenAll(withIsa(VectorIsa::Avx2)), flattenAll(withIsa(VectorIsa::Avx512))));
  }
}

}  // namespace
}  // namespace warpcheck
