// Splatting (docs/design.md §3 "Splatting"): exact shifts, z-test, sky, determinism across thread
// counts, the 2x2 footprint, holes and input checks.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <limits>
#include <vector>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/splat.h>

namespace warpcheck {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

FlowField constantFlow(int w, int h, float u, float v) {
  FlowField f;
  f.allocate(w, h, WithMask::kNo);
  std::fill(f.u.begin(), f.u.end(), u);
  std::fill(f.v.begin(), f.v.end(), v);
  return f;
}

/// Distinct colours per pixel so a copied value identifies its source.
std::vector<float> rampImage(int w, int h) {
  std::vector<float> rgb(size_t(3 * w * h));
  for (size_t k = 0; k < size_t(w * h); ++k) {
    rgb[3 * k] = float(k);
    rgb[3 * k + 1] = float(k) + 0.25f;
    rgb[3 * k + 2] = -float(k);
  }
  return rgb;
}

TEST(Splat, ConstantFlowShiftsTheImageExactlyAndLeavesBorderHoles) {
  constexpr int kW = 12, kH = 9;
  const auto rgb = rampImage(kW, kH);
  const std::vector<float> depth(kW * kH, 5.0f);
  const SplatResult r = splat(kW, kH, rgb, constantFlow(kW, kH, 3.0f, -2.0f), depth);
  ASSERT_EQ(r.rgb.size(), rgb.size());
  for (int j = 0; j < kH; ++j) {
    for (int i = 0; i < kW; ++i) {
      const size_t t = size_t(j * kW + i);
      const int si = i - 3, sj = j + 2;  // target = source + (3, −2)
      const bool hole = si < 0 || sj >= kH;
      EXPECT_EQ(r.covered[t], hole ? 0 : 1) << i << "," << j;
      if (hole) {
        EXPECT_EQ(r.source[t], kNoSource);
        EXPECT_EQ(r.rgb[3 * t], 0.0f);
      } else {
        const size_t s = size_t(sj * kW + si);
        EXPECT_EQ(r.source[t], s);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(r.rgb[3 * t + c], rgb[3 * s + c]);
      }
    }
  }
  EXPECT_EQ(r.holeCount(), size_t(3 * kH + 2 * kW - 3 * 2));
}

TEST(Splat, FractionalFlowLandsOnThePixelContainingTheMovedCentre) {
  // Centres: 0.5 + 0.49 = 0.99 → pixel 0; 1.5 + 0.5 = 2.0 → pixel 2; 2.5 − 2.51 < 0 → dropped.
  FlowField f = constantFlow(3, 1, 0.0f, 0.0f);
  f.u = {0.49f, 0.5f, -2.51f};
  const std::vector<float> depth(3, 1.0f);
  const SplatResult r = splat(3, 1, {}, f, depth);
  EXPECT_TRUE(r.rgb.empty());
  EXPECT_EQ(r.source, (std::vector<uint32_t>{0u, kNoSource, 1u}));
  EXPECT_EQ(r.covered, (std::vector<uint8_t>{1, 0, 1}));
}

TEST(Splat, TwoSourcesOnOnePixelKeepTheNearer) {
  // Sources 0 and 5 of a 6x1 row both land on target pixel 5.
  FlowField f = constantFlow(6, 1, kNaN, kNaN);
  f.u[0] = 5.0f;
  f.v[0] = 0.0f;
  f.u[5] = 0.0f;
  f.v[5] = 0.0f;
  const auto rgb = rampImage(6, 1);
  std::vector<float> depth = {10.0f, 1, 1, 1, 1, 3.0f};
  EXPECT_EQ(splat(6, 1, rgb, f, depth).source[5], 5u);
  depth[0] = 2.0f;
  const SplatResult nearFirst = splat(6, 1, rgb, f, depth);
  EXPECT_EQ(nearFirst.source[5], 0u);
  EXPECT_EQ(nearFirst.rgb[3 * 5], rgb[0]);
  depth[0] = 3.0f;  // tie: the lower source index wins, whatever the schedule
  EXPECT_EQ(splat(6, 1, rgb, f, depth).source[5], 0u);
  // The target-view depth, when given, overrides the base depth in the z-test.
  const std::vector<float> targetDepth = {9.0f, 1, 1, 1, 1, 4.0f};
  SplatOptions options;
  options.targetDepth = targetDepth;
  EXPECT_EQ(splat(6, 1, rgb, f, depth, options).source[5], 5u);
  // Sky (+inf) loses to any surface; NaN flow pixels 1..4 were skipped.
  depth[0] = kInf;
  depth[5] = 1e30f;
  const SplatResult sky = splat(6, 1, rgb, f, depth);
  EXPECT_EQ(sky.source[5], 5u);
  EXPECT_EQ(sky.holeCount(), 5u);
  // A lone sky source still lands.
  f.u[5] = kNaN;
  EXPECT_EQ(splat(6, 1, rgb, f, depth).source[5], 0u);
}

TEST(Splat, NonPositiveOrNaNDepthSourcesAreSkipped) {
  FlowField f = constantFlow(4, 1, 0.0f, 0.0f);
  const std::vector<float> depth = {1.0f, 0.0f, -2.0f, kNaN};
  const SplatResult r = splat(4, 1, {}, f, depth);
  EXPECT_EQ(r.covered, (std::vector<uint8_t>{1, 0, 0, 0}));
}

TEST(Splat, BitIdenticalForOneAndTwoThreads) {
  // Many collisions: a converging flow field with pseudo-random depths and sub-pixel jitter.
  constexpr int kW = 173, kH = 91;
  FlowField f = constantFlow(kW, kH, 0.0f, 0.0f);
  std::vector<float> depth(kW * kH);
  for (int j = 0; j < kH; ++j) {
    for (int i = 0; i < kW; ++i) {
      const size_t s = size_t(j * kW + i);
      f.u[s] = 0.4f * float(kW / 2 - i) + 0.37f * float((s * 31) % 7);
      f.v[s] = 0.3f * float(kH / 2 - j) - 0.21f * float((s * 17) % 5);
      depth[s] = (s % 11 == 0) ? kInf : 1.0f + float((s * 7919) % 23);
    }
  }
  const auto rgb = rampImage(kW, kH);
  SplatOptions options;
  options.footprint2x2 = true;
  SplatResult one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = splat(kW, kH, rgb, f, depth, options);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = splat(kW, kH, rgb, f, depth, options);
  }
  EXPECT_EQ(one.source, two.source);
  EXPECT_EQ(one.covered, two.covered);
  EXPECT_EQ(one.rgb, two.rgb);
  EXPECT_GT(one.holeCount(), 0u);  // the flow converges, so the border empties
}

// The z-test by its definition, one source at a time: a target pixel shows the source of the
// smallest depth landing on it, the lowest index among equal depths (2x2 footprint).
std::vector<uint32_t> nearestSources(int w, int h, const FlowField& f,
                                     const std::vector<float>& depth) {
  std::vector<uint32_t> winner(size_t(w) * size_t(h), kNoSource);
  for (int j = 0; j < f.height; ++j) {
    for (int i = 0; i < f.width; ++i) {
      const uint32_t s = uint32_t(j * f.width + i);
      if (!(depth[s] > 0.0f)) continue;
      const double x = i + 0.5 + double(f.u[s]), y = j + 0.5 + double(f.v[s]);
      if (!(x >= 0 && x < w && y >= 0 && y < h)) continue;
      for (int dy = 0; dy < 2 && int(y) + dy < h; ++dy) {
        for (int dx = 0; dx < 2 && int(x) + dx < w; ++dx) {
          uint32_t& t = winner[size_t(int(y) + dy) * size_t(w) + size_t(int(x) + dx)];
          if (t == kNoSource || depth[s] < depth[t] || (depth[s] == depth[t] && s < t)) t = s;
        }
      }
    }
  }
  return winner;
}

TEST(Splat, EveryBandCountGivesTheNearestSource) {
  // The sources compete in bands of rows, one key buffer per band (at most one band per
  // thread): 1 to 4 bands, and an odd height that no band count divides.
  constexpr int kW = 67, kH = 53;
  FlowField f = constantFlow(kW, kH, 0.0f, 0.0f);
  std::vector<float> depth(kW * kH);
  for (int j = 0; j < kH; ++j) {
    for (int i = 0; i < kW; ++i) {
      const size_t s = size_t(j * kW + i);
      // Rows fold onto each other across band borders; a few equal depths tie.
      f.u[s] = 0.5f * float(kW / 2 - i) + 0.29f * float((s * 13) % 5);
      f.v[s] = float(kH / 3 - j) * ((j % 2) ? 0.9f : -0.6f);
      depth[s] = (s % 13 == 0) ? kInf : (s % 17 == 0) ? -1.0f : 2.0f + float((s * 104729) % 7);
    }
  }
  SplatOptions options;
  options.footprint2x2 = true;
  const std::vector<uint32_t> expected = nearestSources(kW, kH, f, depth);
  size_t covered = 0;
  for (uint32_t t : expected) covered += t != kNoSource;
  ASSERT_GT(covered, size_t(kW * kH / 3));
  for (int threads : {1, 2, 3, 4, 7}) {
    tbb::task_arena arena(threads);
    SplatResult r;
    arena.execute([&] { r = splat(kW, kH, {}, f, depth, options); });
    EXPECT_EQ(r.source, expected) << threads << " threads";
  }
}

TEST(Splat, TwoByTwoFootprintFillsATwofoldStretchWithoutHoles) {
  // Source (i, j) moves its centre to (2i + 0.5, 2j + 0.5): a 2x magnification of an 8x6 image
  // into 16x12. Alone it covers only even (i, j) (3/4 holes); the footprint fills the rest.
  constexpr int kW = 8, kH = 6;
  FlowField f = constantFlow(kW, kH, 0.0f, 0.0f);
  for (int j = 0; j < kH; ++j) {
    for (int i = 0; i < kW; ++i) {
      f.u[size_t(j * kW + i)] = float(i);
      f.v[size_t(j * kW + i)] = float(j);
    }
  }
  const auto rgb = rampImage(kW, kH);
  const std::vector<float> depth(kW * kH, 7.0f);
  EXPECT_EQ(splat(2 * kW, 2 * kH, rgb, f, depth).holeCount(), size_t(3 * kW * kH));
  SplatOptions options;
  options.footprint2x2 = true;
  const SplatResult r = splat(2 * kW, 2 * kH, rgb, f, depth, options);
  EXPECT_EQ(r.holeCount(), 0u);
  for (int tj = 0; tj < 2 * kH; ++tj) {
    for (int ti = 0; ti < 2 * kW; ++ti) {
      EXPECT_EQ(r.source[size_t(tj * 2 * kW + ti)], size_t((tj / 2) * kW + ti / 2));
    }
  }
}

TEST(Splat, SplatIntoAReusedResultEqualsAFreshSplat) {
  constexpr int kW = 9, kH = 7;
  const auto rgb = rampImage(kW, kH);
  const std::vector<float> depth(kW * kH, 2.0f);
  const FlowField f = constantFlow(kW, kH, -1.5f, 2.25f);
  const SplatResult fresh = splat(kW, kH, rgb, f, depth);
  SplatResult reused;
  splatInto(reused, kW, kH, rgb, constantFlow(kW, kH, 0.0f, 0.0f), depth);  // full coverage
  splatInto(reused, kW, kH, rgb, f, depth);                                 // then with holes
  EXPECT_EQ(reused.source, fresh.source);
  EXPECT_EQ(reused.covered, fresh.covered);
  EXPECT_EQ(reused.rgb, fresh.rgb);
  EXPECT_GT(reused.holeCount(), 0u);
}

TEST(Splat, RejectsSizeMismatches) {
  const FlowField f = constantFlow(4, 3, 0.0f, 0.0f);
  const std::vector<float> depth(12, 1.0f), shortDepth(11, 1.0f), rgb(35, 0.0f);
  EXPECT_THROW(splat(4, 3, {}, f, shortDepth), InputError);
  EXPECT_THROW(splat(4, 3, rgb, f, depth), InputError);
  EXPECT_THROW(splat(0, 3, {}, f, depth), InputError);
  SplatOptions options;
  options.targetDepth = shortDepth;
  EXPECT_THROW(splat(4, 3, {}, f, depth, options), InputError);
}

}  // namespace
}  // namespace warpcheck
