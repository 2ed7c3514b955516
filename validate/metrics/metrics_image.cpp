#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/metrics/metrics_internal.h>

namespace warpcheck {
using namespace metrics_internal;

namespace {

// Fixed pixel chunk for the image-space sums: the chunk layout depends on the image size only,
// never on the thread count, so the serial in-order sum of chunk partials is reproducible.
constexpr size_t kImageChunk = 4096;

void requireImageSizes(std::span<const float> a, std::span<const float> b, int channels,
                       std::span<const uint8_t> coverage, std::span<const uint8_t> set) {
  if (channels <= 0)
    throw InputError("", "channels", "value " + std::to_string(channels) + " must be positive");
  const size_t pixels = coverage.size();
  if (a.size() != pixels * size_t(channels))
    throw InputError("", "imageA",
                     "has " + sizeText(a.size()) + " samples, expected " +
                         sizeText(pixels * size_t(channels)) + " (coverage pixels x channels)");
  if (b.size() != a.size())
    throw InputError("", "imageB",
                     "has " + sizeText(b.size()) + " samples, imageA has " + sizeText(a.size()));
  if (!set.empty() && set.size() != pixels)
    throw InputError("", "setMask",
                     "has " + sizeText(set.size()) + " values, coverageMask has " +
                         sizeText(pixels));
}

bool inSet(std::span<const uint8_t> set, size_t idx) { return set.empty() || set[idx] != 0; }

}  // namespace

double psnrCovered(std::span<const float> imageA, std::span<const float> imageB, int channels,
                   std::span<const uint8_t> coverageMask, std::span<const uint8_t> setMask) {
  requireImageSizes(imageA, imageB, channels, coverageMask, setMask);
  const size_t pixels = coverageMask.size();
  const size_t chunks = (pixels + kImageChunk - 1) / kImageChunk;
  struct Partial {
    double sumSq = 0;
    size_t samples = 0;
  };
  std::vector<Partial> partials(chunks);
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
    Partial p;
    const size_t end = std::min(pixels, (c + 1) * kImageChunk);
    for (size_t idx = c * kImageChunk; idx < end; ++idx) {
      if (coverageMask[idx] == 0 || !inSet(setMask, idx)) continue;
      for (size_t ch = idx * size_t(channels); ch < (idx + 1) * size_t(channels); ++ch) {
        // Linear values clamped to the displayable [0, 1], peak 1 (docs/metrics-notes.md).
        const double d = std::clamp(double(imageA[ch]), 0.0, 1.0) -
                         std::clamp(double(imageB[ch]), 0.0, 1.0);
        p.sumSq += d * d;
      }
      p.samples += size_t(channels);
    }
    partials[c] = p;
  });
  Partial total;
  for (const Partial& p : partials) {  // serial, in chunk order (docs/design.md §8)
    total.sumSq += p.sumSq;
    total.samples += p.samples;
  }
  if (total.samples == 0) return kNaN;
  const double mse = total.sumSq / double(total.samples);
  if (mse == 0) return std::numeric_limits<double>::infinity();
  return -10.0 * std::log10(mse);
}

double holeFraction(std::span<const uint8_t> coverageMask, std::span<const uint8_t> setMask) {
  if (!setMask.empty() && setMask.size() != coverageMask.size())
    throw InputError("", "setMask",
                     "has " + sizeText(setMask.size()) + " values, coverageMask has " +
                         sizeText(coverageMask.size()));
  size_t selected = 0, holes = 0;
  for (size_t idx = 0; idx < coverageMask.size(); ++idx) {
    if (!inSet(setMask, idx)) continue;
    ++selected;
    holes += coverageMask[idx] == 0;
  }
  return selected == 0 ? kNaN : double(holes) / double(selected);
}

}  // namespace warpcheck
