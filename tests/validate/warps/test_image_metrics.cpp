// Image metrics of `warpcheck validate --images` (validate/warps/image_metrics.h): SSIM against an
// independent, straightforward implementation of Wang et al. 2004 written here (direct 11×11
// sums with the two-pass variance), PSNR closed forms, holes, the covisible / disoccluded split
// and determinism across thread counts.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/warps/image_metrics.h>

#include <bit>
#include <cmath>
#include <random>
#include <vector>

namespace warpcheck {
namespace {

/// Wang et al. 2004 eq. (13) with the weighted statistics of §III-C, directly: for each pixel
/// whose whole 11×11 window lies inside the image, the 2-D Gaussian exp(−(dx² + dy²) / 2σ²)
/// over the window's non-hole pixels normalised to unit sum, μ = Σ w x, σ² = Σ w (x − μ)²,
/// σ_xy = Σ w (x − μ_x)(y − μ_y). Returns the mean over the non-hole centres.
double referenceSsim(const std::vector<double>& x, const std::vector<double>& y, int w, int h,
                     const std::vector<uint8_t>& holes = {}) {
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double sum = 0;
  int count = 0;
  for (int j = 5; j + 5 < h; ++j) {
    for (int i = 5; i + 5 < w; ++i) {
      const auto hole = [&](int a, int b) { return !holes.empty() && holes[size_t(b * w + a)]; };
      if (hole(i, j)) continue;
      double weights[11][11], total = 0;
      for (int dy = -5; dy <= 5; ++dy)
        for (int dx = -5; dx <= 5; ++dx) {
          const double g = hole(i + dx, j + dy) ? 0.0 : std::exp(-(dx * dx + dy * dy) / 4.5);
          weights[dy + 5][dx + 5] = g;
          total += g;
        }
      double mx = 0, my = 0;
      for (int dy = -5; dy <= 5; ++dy)
        for (int dx = -5; dx <= 5; ++dx) {
          const size_t k = size_t((j + dy) * w + i + dx);
          mx += weights[dy + 5][dx + 5] / total * x[k];
          my += weights[dy + 5][dx + 5] / total * y[k];
        }
      double vx = 0, vy = 0, cxy = 0;
      for (int dy = -5; dy <= 5; ++dy)
        for (int dx = -5; dx <= 5; ++dx) {
          const size_t k = size_t((j + dy) * w + i + dx);
          const double wt = weights[dy + 5][dx + 5] / total;
          vx += wt * (x[k] - mx) * (x[k] - mx);
          vy += wt * (y[k] - my) * (y[k] - my);
          cxy += wt * (x[k] - mx) * (y[k] - my);
        }
      sum += ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++count;
    }
  }
  return sum / count;
}

/// A random 23×17 luminance pair, the second a noisy, darkened copy of the first (so SSIM is
/// well inside (0, 1)).
struct RandomPair {
  int w = 23, h = 17;
  std::vector<double> a, b;
  RandomPair() {
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < w * h; ++k) {
      a.push_back(u(rng));
      b.push_back(std::clamp(0.6 * a.back() + 0.6 * (u(rng) - 0.5), 0.0, 1.0));
    }
  }
};

/// A W×H RGB(A) image of uniform random colours.
WarpedImage randomImage(int w, int h, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  WarpedImage im{w, h, channels, {}};
  for (int k = 0; k < w * h; ++k) {
    for (int c = 0; c < 3; ++c) im.pixels.push_back(u(rng));
    if (channels == 4) im.pixels.push_back(1.0f);
  }
  return im;
}

std::vector<float> rgbOf(const WarpedImage& im) {
  std::vector<float> rgb;
  for (size_t k = 0; k < im.pixels.size() / size_t(im.channels); ++k)
    for (size_t c = 0; c < 3; ++c) rgb.push_back(im.pixels[k * size_t(im.channels) + c]);
  return rgb;
}

TEST(ImageMetrics, SsimMatchesAStraightforwardImplementation) {
  const RandomPair p;
  const double ours = meanSsim(p.a, p.b, p.w, p.h);
  const double ref = referenceSsim(p.a, p.b, p.w, p.h);
  EXPECT_GT(ref, 0.1);
  EXPECT_LT(ref, 0.9);
  // Different algebra (one-pass moments vs two-pass sums) of the same double maths.
  EXPECT_NEAR(ours, ref, 1e-12);
  EXPECT_EQ(meanSsim(p.a, p.a, p.w, p.h), 1.0);
}

TEST(ImageMetrics, SsimWithHolesMatchesTheRenormalisedWindow) {
  const RandomPair p;
  std::vector<uint8_t> holes(size_t(p.w * p.h));
  for (size_t k = 0; k < holes.size(); k += 7) holes[k] = 1;
  const auto sums = ssimSums(p.a, p.b, p.w, p.h, holes, {}, 1);
  EXPECT_NEAR(sums[0].first / double(sums[0].second), referenceSsim(p.a, p.b, p.w, p.h, holes),
              1e-12);
  // Valid windows only: (23 − 10) × (17 − 10) centres, less the holes among them.
  size_t centres = 0;
  for (int j = 5; j < 12; ++j)
    for (int i = 5; i < 18; ++i) centres += holes[size_t(j * p.w + i)] == 0;
  EXPECT_EQ(sums[0].second, centres);
}

TEST(ImageMetrics, ImagesSmallerThanTheWindowHaveNoSsim) {
  const WarpedImage im = randomImage(10, 30, 3, 1);
  const ImageMetrics m = compareImages(im, rgbOf(im), {});
  EXPECT_TRUE(std::isnan(m.all.ssim));
  EXPECT_EQ(m.all.psnrDb, INFINITY);
}

TEST(ImageMetrics, IdenticalImagesGiveInfinitePsnrAndUnitSsim) {
  const WarpedImage im = randomImage(40, 30, 3, 2);
  const ImageMetrics m = compareImages(im, rgbOf(im), std::vector<uint8_t>(1200, 1));
  EXPECT_EQ(m.all.psnrDb, INFINITY);
  EXPECT_EQ(m.all.mse, 0.0);
  EXPECT_EQ(m.all.ssim, 1.0);
  EXPECT_EQ(m.all.holeFrac, 0.0);
  // Every pixel covisible: the disoccluded set is empty, its statistics NaN.
  EXPECT_EQ(m.covisible.pixels, 1200u);
  EXPECT_EQ(m.disoccluded.pixels, 0u);
  EXPECT_TRUE(std::isnan(m.disoccluded.psnrDb) && std::isnan(m.disoccluded.ssim) &&
              std::isnan(m.disoccluded.holeFrac));
}

TEST(ImageMetrics, ConstantErrorOfATenthIsTwentyDecibels) {
  WarpedImage im{16, 12, 3, std::vector<float>(16 * 12 * 3, 0.5f)};
  const std::vector<float> target(im.pixels.size(), 0.4f);
  const ImageMetrics m = compareImages(im, target, {});
  // MSE = (0.5f − 0.4f)² in double: PSNR = −20 log10(0.5f − 0.4f).
  EXPECT_DOUBLE_EQ(m.all.psnrDb, -20.0 * std::log10(double(0.5f) - double(0.4f)));
  EXPECT_NEAR(m.all.psnrDb, 20.0, 1e-5);
  // Clamped to [0, 1]: 3 vs 2 and +inf vs 1 are no error.
  WarpedImage bright{16, 12, 3, std::vector<float>(16 * 12 * 3, 3.0f)};
  bright.pixels[5] = INFINITY;
  EXPECT_EQ(compareImages(bright, std::vector<float>(bright.pixels.size(), 2.0f), {}).all.psnrDb,
            INFINITY);
}

TEST(ImageMetrics, HolesAreCountedAndExcluded) {
  WarpedImage im = randomImage(30, 20, 4, 3);
  const std::vector<float> target = rgbOf(im);
  // Alpha 0.49 and NaN alpha and a NaN colour are holes, with garbage colour that must not count.
  for (size_t k : {0u, 17u, 333u, 599u}) {
    im.pixels[4 * k] = 7.0f;
    im.pixels[4 * k + 1] = -3.0f;
    im.pixels[4 * k + 3] = 0.49f;
  }
  im.pixels[4 * 50 + 3] = NAN;
  im.pixels[4 * 60 + 1] = NAN;
  im.pixels[4 * 70 + 3] = 0.5f;  // not a hole: alpha ≥ 0.5
  const ImageMetrics m = compareImages(im, target, {});
  EXPECT_EQ(m.all.holes, 6u);
  EXPECT_DOUBLE_EQ(m.all.holeFrac, 6.0 / 600.0);
  EXPECT_EQ(m.all.psnrDb, INFINITY);
  EXPECT_EQ(m.all.ssim, 1.0);
  EXPECT_EQ(imageHoles(im)[50], 1);
  EXPECT_EQ(imageHoles(im)[70], 0);
}

TEST(ImageMetrics, AllIsThePixelWeightedMixOfCovisibleAndDisoccluded) {
  const WarpedImage a = randomImage(50, 40, 3, 4), b = randomImage(50, 40, 3, 5);
  std::vector<uint8_t> covisible(2000);
  for (size_t k = 0; k < covisible.size(); ++k) covisible[k] = (k % 50) < 35;  // a left band
  const ImageMetrics m = compareImages(a, rgbOf(b), covisible);
  EXPECT_EQ(m.covisible.pixels, 35u * 40u);
  EXPECT_EQ(m.disoccluded.pixels, 15u * 40u);
  const double nc = double(m.covisible.pixels), nd = double(m.disoccluded.pixels);
  EXPECT_NEAR(m.all.mse, (nc * m.covisible.mse + nd * m.disoccluded.mse) / (nc + nd), 1e-15);
  EXPECT_EQ(m.all.ssimPixels, m.covisible.ssimPixels + m.disoccluded.ssimPixels);
  // SSIM is not a mix: the split windows are weighted by the set (image_metrics.h).
  EXPECT_NEAR(m.all.ssim,
              meanSsim(clampedLuminance(a.pixels, 3), clampedLuminance(rgbOf(b), 3), 50, 40),
              1e-14);
  // Independent MSE of the covisible set.
  double sq = 0;
  const std::vector<float> tb = rgbOf(b);
  for (size_t k = 0; k < 2000; ++k) {
    if (!covisible[k]) continue;
    for (size_t c = 0; c < 3; ++c) {
      const double d = double(a.pixels[3 * k + c]) - double(tb[3 * k + c]);
      sq += d * d;
    }
  }
  // Summed in another order (per pixel, per row, then rows): equal to ~n ε relative.
  EXPECT_NEAR(m.covisible.mse, sq / (3.0 * nc), 1e-13);
}

TEST(ImageMetrics, BitIdenticalForAnyThreadCount) {
  const WarpedImage a = randomImage(333, 211, 4, 6), b = randomImage(333, 211, 3, 7);
  std::vector<uint8_t> covisible(size_t(333 * 211));
  for (size_t k = 0; k < covisible.size(); ++k) covisible[k] = (k * 2654435761u) % 5 != 0;
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    return compareImages(a, b.pixels, covisible);
  };
  const ImageMetrics one = run(1), two = run(2);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(std::bit_cast<uint64_t>(one.set(s).mse), std::bit_cast<uint64_t>(two.set(s).mse));
    EXPECT_EQ(std::bit_cast<uint64_t>(one.set(s).ssim), std::bit_cast<uint64_t>(two.set(s).ssim));
  }
}

TEST(ImageMetrics, MismatchedSizesAreInputErrors) {
  const WarpedImage a = randomImage(8, 8, 3, 8);
  EXPECT_THROW(compareImages(a, std::vector<float>(3 * 63), {}), InputError);
  EXPECT_THROW(compareImages(a, rgbOf(a), std::vector<uint8_t>(10)), InputError);
}

TEST(ImageMetrics, SplitSsimWindowsStayInsideTheirSet) {
  // Exact on the covisible left band, garbage on the disoccluded right one: the covisible SSIM
  // is 1 (its windows near the boundary see only covisible pixels); before, windows straddling
  // the boundary gave 0.98.
  const WarpedImage target = randomImage(50, 40, 3, 6), garbage = randomImage(50, 40, 3, 7);
  std::vector<uint8_t> covisible(2000);
  WarpedImage warp = target;
  for (size_t k = 0; k < covisible.size(); ++k) {
    covisible[k] = (k % 50) < 30;
    if (!covisible[k]) {
      for (size_t c = 0; c < 3; ++c) warp.pixels[3 * k + c] = garbage.pixels[3 * k + c];
    }
  }
  const ImageMetrics m = compareImages(warp, rgbOf(target), covisible);
  EXPECT_EQ(m.covisible.mse, 0.0);
  EXPECT_EQ(m.covisible.ssim, 1.0);
  EXPECT_EQ(m.covisible.ssimPixels, size_t(30 - 5) * size_t(40 - 10));
  EXPECT_LT(m.disoccluded.ssim, 0.9);
  EXPECT_LT(m.all.ssim, 1.0);
  // The disoccluded set's windows likewise see only its own pixels: its SSIM is that of the
  // set's own pixels, the same whatever the covisible pixels hold.
  WarpedImage other = warp;
  for (size_t k = 0; k < covisible.size(); ++k) {
    if (covisible[k]) other.pixels[3 * k] = 0.0f;
  }
  EXPECT_EQ(compareImages(other, rgbOf(target), covisible).disoccluded.ssim, m.disoccluded.ssim);
}

}  // namespace
}  // namespace warpcheck
