#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/warps/image_metrics.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace warpcheck {

namespace {

constexpr int kRadius = kSsimWindow / 2;
/// Output rows per task of the SSIM filter: a band re-filters its 2 × kRadius border rows, so
/// wider bands waste less; fixed (not thread-dependent) so the sums are the same for any
/// thread count.
constexpr int kBandRows = 32;
/// The six Gaussian-weighted moments the SSIM of a window needs: Σw, Σw a, Σw b, Σw a², Σw b²,
/// Σw a b (w = Gaussian weight × not-a-hole).
constexpr int kMoments = 6;

/// 1-D taps of the 11×11 window: exp(−k² / 2σ²), k = −5 … 5, normalised to unit sum, so
/// that their outer product is the unit-sum 2-D Gaussian of Wang et al. 2004 §III-C.
std::array<double, kSsimWindow> gaussianTaps() {
  std::array<double, kSsimWindow> g{};
  double sum = 0;
  for (int k = 0; k < kSsimWindow; ++k) {
    const double d = k - kRadius;
    g[size_t(k)] = std::exp(-d * d / (2.0 * kSsimSigma * kSsimSigma));
    sum += g[size_t(k)];
  }
  for (double& v : g) v /= sum;
  return g;
}

/// SSIM of one window from its moments (eq. 13 of Wang et al. 2004); the weights of the
/// window's non-hole pixels sum to m[0], so dividing by it renormalises them to one.
double windowSsim(const std::array<double, kMoments>& m) {
  constexpr double c1 = (kSsimK1 * kSsimL) * (kSsimK1 * kSsimL);
  constexpr double c2 = (kSsimK2 * kSsimL) * (kSsimK2 * kSsimL);
  const double w = m[0];
  const double muA = m[1] / w, muB = m[2] / w;
  const double varA = m[3] / w - muA * muA, varB = m[4] / w - muB * muB;
  const double cov = m[5] / w - muA * muB;
  return ((2 * muA * muB + c1) * (2 * cov + c2)) /
         ((muA * muA + muB * muB + c1) * (varA + varB + c2));
}

/// The SSIM sums of the centre rows [y0, y1): rows y0 − 5 … y1 + 4 filtered horizontally
/// into `rows`, per class of pixel (its set; one class without sets), then each centre's window
/// vertically. sums[0]: windows of every non-hole pixel; sums[1 + s]: centres of set s with
/// windows of the non-hole pixels of set s only.
void ssimBand(std::span<const double> a, std::span<const double> b, int width, int y0, int y1,
              std::span<const uint8_t> holes, std::span<const uint8_t> sets, int classes,
              std::vector<std::pair<double, size_t>>& sums) {
  static const std::array<double, kSsimWindow> g = gaussianTaps();
  const int cols = width - 2 * kRadius;
  const int inRows = y1 - y0 + 2 * kRadius;
  const size_t plane = size_t(inRows) * size_t(cols);
  std::vector<double> rows(size_t(classes) * size_t(kMoments) * plane);
  auto at = [&](int cls, int moment, int r, int c) -> double& {
    return rows[(size_t(cls) * size_t(kMoments) + size_t(moment)) * plane +
                size_t(r) * size_t(cols) + size_t(c)];
  };
  std::vector<std::array<double, kMoments>> m(static_cast<size_t>(classes));
  for (int r = 0; r < inRows; ++r) {
    const size_t rowStart = size_t(y0 - kRadius + r) * size_t(width);
    for (int c = 0; c < cols; ++c) {
      std::fill(m.begin(), m.end(), std::array<double, kMoments>{});
      for (int k = 0; k < kSsimWindow; ++k) {
        const size_t idx = rowStart + size_t(c + k);
        if (!holes.empty() && holes[idx]) continue;
        std::array<double, kMoments>& mc = m[sets.empty() ? 0 : sets[idx]];
        const double w = g[size_t(k)], va = a[idx], vb = b[idx];
        mc[0] += w;
        mc[1] += w * va;
        mc[2] += w * vb;
        mc[3] += w * va * va;
        mc[4] += w * vb * vb;
        mc[5] += w * va * vb;
      }
      for (int cls = 0; cls < classes; ++cls) {
        for (int q = 0; q < kMoments; ++q) at(cls, q, r, c) = m[size_t(cls)][size_t(q)];
      }
    }
  }
  for (int y = y0; y < y1; ++y) {
    for (int c = 0; c < cols; ++c) {
      const size_t centre = size_t(y) * size_t(width) + size_t(c + kRadius);
      if (!holes.empty() && holes[centre]) continue;  // a hole has no SSIM
      for (int cls = 0; cls < classes; ++cls) {
        std::array<double, kMoments>& mc = m[size_t(cls)];
        mc = {};
        for (int k = 0; k < kSsimWindow; ++k) {
          for (int q = 0; q < kMoments; ++q) mc[size_t(q)] += g[size_t(k)] * at(cls, q, y - y0 + k, c);
        }
      }
      std::array<double, kMoments> all = m[0];
      for (int cls = 1; cls < classes; ++cls) {
        for (int q = 0; q < kMoments; ++q) all[size_t(q)] += m[size_t(cls)][size_t(q)];
      }
      sums[0].first += windowSsim(all);
      ++sums[0].second;
      if (sets.empty()) continue;
      auto& s = sums[size_t(1 + sets[centre])];
      s.first += windowSsim(m[sets[centre]]);
      ++s.second;
    }
  }
}

bool finite3(const float* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

double clamp01(float v) { return std::clamp(double(v), 0.0, 1.0); }

/// PSNR of a set from its squared-error sum over `samples` samples (metrics-notes.md).
void finishPsnr(ImageSetStats& s, double sumSq) {
  s.holeFrac = s.pixels == 0 ? NAN : double(s.holes) / double(s.pixels);
  const size_t samples = 3 * (s.pixels - s.holes);
  if (samples == 0) return;
  s.mse = sumSq / double(samples);
  s.psnrDb = s.mse == 0 ? std::numeric_limits<double>::infinity() : -10.0 * std::log10(s.mse);
}

}  // namespace

std::vector<uint8_t> imageHoles(const WarpedImage& image) {
  const size_t n = size_t(image.width) * size_t(image.height);
  const size_t ch = size_t(image.channels);
  std::vector<uint8_t> holes(n);
  for (size_t k = 0; k < n; ++k) {
    const float* p = &image.pixels[k * ch];
    // `!(alpha >= 0.5)` also makes a NaN alpha a hole.
    holes[k] = !finite3(p) || (ch == 4 && !(p[3] >= kHoleAlpha));
  }
  return holes;
}

std::vector<double> clampedLuminance(std::span<const float> rgb, int channels) {
  const size_t n = rgb.size() / size_t(channels);
  std::vector<double> y(n);
  for (size_t k = 0; k < n; ++k) {
    const float* p = &rgb[k * size_t(channels)];
    // BT.709 / sRGB primaries' luminance weights (ITU-R BT.709-6, item 3.2).
    y[k] =
        finite3(p) ? 0.2126 * clamp01(p[0]) + 0.7152 * clamp01(p[1]) + 0.0722 * clamp01(p[2]) : 0.0;
  }
  return y;
}

std::vector<std::pair<double, size_t>> ssimSums(std::span<const double> a,
                                                std::span<const double> b, int width, int height,
                                                std::span<const uint8_t> holes,
                                                std::span<const uint8_t> sets, int setCount) {
  const size_t n = size_t(width) * size_t(height);
  if (a.size() != n || b.size() != n || (!holes.empty() && holes.size() != n) ||
      (!sets.empty() && sets.size() != n)) {
    throw InputError("", "ssim",
                     fmt::format("buffers of {}, {}, {}, {} values for a {}x{} image", a.size(),
                                 b.size(), holes.size(), sets.size(), width, height));
  }
  if (!sets.empty()) {
    for (uint8_t v : sets) {
      if (v >= setCount) {
        throw InputError("", "ssim", fmt::format("set index {} of {} sets", int(v), setCount));
      }
    }
  }
  const int classes = sets.empty() ? 1 : setCount;
  std::vector<std::pair<double, size_t>> total(size_t(sets.empty() ? 1 : 1 + setCount),
                                               {0.0, size_t(0)});
  if (width < kSsimWindow || height < kSsimWindow) return total;
  const int firstRow = kRadius, endRow = height - kRadius;
  const int bands = (endRow - firstRow + kBandRows - 1) / kBandRows;
  std::vector<std::vector<std::pair<double, size_t>>> partials(size_t(bands), total);
  tbb::parallel_for(0, bands, [&](int band) {
    const int y0 = firstRow + band * kBandRows;
    ssimBand(a, b, width, y0, std::min(endRow, y0 + kBandRows), holes, sets, classes,
             partials[size_t(band)]);
  });
  for (const auto& p : partials) {  // serial, in band order (docs/design.md §8)
    for (size_t s = 0; s < total.size(); ++s) {
      total[s].first += p[s].first;
      total[s].second += p[s].second;
    }
  }
  return total;
}

double meanSsim(std::span<const double> a, std::span<const double> b, int width, int height) {
  const auto sums = ssimSums(a, b, width, height, {}, {}, 1);
  return sums[0].second == 0 ? NAN : sums[0].first / double(sums[0].second);
}

ImageMetrics compareImages(const WarpedImage& candidate, std::span<const float> targetRgb,
                           std::span<const uint8_t> covisible) {
  const size_t n = size_t(candidate.width) * size_t(candidate.height);
  if ((candidate.channels != 3 && candidate.channels != 4) ||
      candidate.pixels.size() != n * size_t(candidate.channels) || targetRgb.size() != 3 * n ||
      (!covisible.empty() && covisible.size() != n)) {
    throw InputError("", "warped image",
                     fmt::format("{}x{}x{} with {} samples against a target of {} samples and {} "
                                 "covisibility values",
                                 candidate.width, candidate.height, candidate.channels,
                                 candidate.pixels.size(), targetRgb.size(), covisible.size()));
  }
  const std::vector<uint8_t> holes = imageHoles(candidate);
  // Set index per pixel: 0 covisible, 1 disoccluded (only "all" without a split).
  std::vector<uint8_t> sets;
  if (!covisible.empty()) {
    sets.resize(n);
    for (size_t k = 0; k < n; ++k) sets[k] = covisible[k] ? 0 : 1;
  }
  ImageMetrics out;
  ImageSetStats* parts[3] = {&out.all, &out.covisible, &out.disoccluded};
  // Squared errors summed per row (rows in parallel), then rows in order: deterministic.
  const int width = candidate.width, height = candidate.height;
  std::vector<std::array<double, 3>> rowSq(static_cast<size_t>(height));
  std::vector<std::array<size_t, 6>> rowCounts(
      static_cast<size_t>(height));  // pixels, holes per set
  tbb::parallel_for(0, height, [&](int j) {
    std::array<double, 3> sq{};
    std::array<size_t, 6> counts{};
    for (int i = 0; i < width; ++i) {
      const size_t k = size_t(j) * size_t(width) + size_t(i);
      const int part = sets.empty() ? -1 : 1 + sets[k];
      for (int s : {0, part}) {
        if (s < 0) continue;
        ++counts[size_t(2 * s)];
        counts[size_t(2 * s + 1)] += holes[k];
      }
      if (holes[k]) continue;
      double d2 = 0;
      for (size_t c = 0; c < 3; ++c) {
        const double d = clamp01(candidate.pixels[k * size_t(candidate.channels) + c]) -
                         clamp01(targetRgb[3 * k + c]);
        d2 += d * d;
      }
      sq[0] += d2;
      if (part > 0) sq[size_t(part)] += d2;
    }
    rowSq[size_t(j)] = sq;
    rowCounts[size_t(j)] = counts;
  });
  std::array<double, 3> sumSq{};
  for (int j = 0; j < height; ++j) {
    for (size_t s = 0; s < 3; ++s) {
      sumSq[s] += rowSq[size_t(j)][s];
      parts[s]->pixels += rowCounts[size_t(j)][2 * s];
      parts[s]->holes += rowCounts[size_t(j)][2 * s + 1];
    }
  }
  for (size_t s = 0; s < 3; ++s) {
    if (s > 0 && sets.empty()) break;
    finishPsnr(*parts[s], sumSq[s]);
  }

  const std::vector<double> ya = clampedLuminance(candidate.pixels, candidate.channels);
  const std::vector<double> yb = clampedLuminance(targetRgb, 3);
  const auto ssim = ssimSums(ya, yb, width, height, holes, sets, 2);
  for (size_t p = 0; p < ssim.size(); ++p) {
    ImageSetStats& set = *parts[p];
    set.ssimPixels = ssim[p].second;
    set.ssim = set.ssimPixels == 0 ? NAN : ssim[p].first / double(set.ssimPixels);
  }
  return out;
}

}  // namespace warpcheck
