#include <warpcheck/validate/metrics.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <warpcheck/raytrace/input_error.h>

namespace warpcheck {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// KITTI 2015 flow outlier (Menze & Geiger, CVPR 2015; KITTI scene-flow benchmark devkit): a
// pixel is correct when its EPE is < 3 px OR < 5 % of the true flow's magnitude.
constexpr double kFlAbsolutePx = 3.0;
constexpr double kFlRelative = 0.05;
// Fixed pixel chunk for the image-space sums: the chunk layout depends on the image size only,
// never on the thread count, so the serial in-order sum of chunk partials is reproducible.
constexpr size_t kImageChunk = 4096;

std::string sizeText(size_t n) { return std::to_string(n); }

void requireSize(size_t got, size_t want, const char* what) {
  if (got != want)
    throw InputError("", what,
                     "has " + sizeText(got) + " values, expected " + sizeText(want) +
                         " (one per pixel of the truth flow)");
}

void validateInputs(const FlowField& truth, const FlowField& estimate,
                    std::span<const float> baseDepth, std::span<const uint8_t> mask) {
  if (truth.width < 0 || truth.height < 0)
    throw InputError("", "truth", "negative size " + std::to_string(truth.width) + "x" +
                                      std::to_string(truth.height));
  if (estimate.width != truth.width || estimate.height != truth.height)
    throw InputError("", "estimate",
                     "size " + std::to_string(estimate.width) + "x" +
                         std::to_string(estimate.height) + " differs from the truth's " +
                         std::to_string(truth.width) + "x" + std::to_string(truth.height));
  const size_t n = truth.pixelCount();
  requireSize(truth.u.size(), n, "truth.u");
  requireSize(truth.v.size(), n, "truth.v");
  requireSize(estimate.u.size(), n, "estimate.u");
  requireSize(estimate.v.size(), n, "estimate.v");
  requireSize(baseDepth.size(), n, "baseDepth");
  requireSize(mask.size(), n, "mask (PixelClass per pixel, docs/design.md §5)");
}

[[noreturn]] void throwBadMask(int width, std::span<const uint8_t> mask, long long idx) {
  throw InputError("", "mask at pixel (" + std::to_string(idx % width) + ", " +
                           std::to_string(idx / width) + ")",
                   "value " + std::to_string(int(mask[size_t(idx)])) +
                       " is not a PixelClass (0 visible .. 4 sky, docs/design.md §5)");
}

void countClass(MaskCounts& counts, PixelClass cls) {
  switch (cls) {
    case PixelClass::Visible: ++counts.visible; break;
    case PixelClass::Occluded: ++counts.occluded; break;
    case PixelClass::OutOfFrame: ++counts.outOfFrame; break;
    case PixelClass::Behind: ++counts.behind; break;
    case PixelClass::Sky: ++counts.sky; break;
  }
}

/// AAE term (Barron et al. 1994; Baker et al. 2011 §4.1): the angle between the space-time
/// vectors (u, v, 1) and (u_gt, v_gt, 1), acos argument clamped against rounding.
double angleDeg(double ue, double ve, double ut, double vt) {
  const double dot = ue * ut + ve * vt + 1.0;
  const double norms = std::sqrt((ue * ue + ve * ve + 1.0) * (ut * ut + vt * vt + 1.0));
  return std::acos(std::clamp(dot / norms, -1.0, 1.0)) * kRadToDeg;
}

void addError(detail::SetPartial& p, double epe, bool flOutlier, double angle, long long index) {
  ++p.count;
  p.sum += epe;
  p.sumSq += epe * epe;
  p.sumAngle += angle;
  p.over05 += epe > 0.5;
  p.over1 += epe > 1.0;
  p.over3 += epe > 3.0;
  p.fl += flOutlier;
  // Strict '>' keeps the first pixel in row-major order on ties.
  if (p.maxIndex < 0 || epe > p.max) {
    p.max = epe;
    p.maxIndex = index;
  }
}

/// One row: classify each pixel (docs/design.md §4 sets), compute EPE and angle, write the EPE of
/// counted pixels into `epe` (NaN otherwise), accumulate this row's partial sums.
detail::RowPartial processRow(int j, const FlowField& truth, const FlowField& estimate,
                              std::span<const float> baseDepth, std::span<const uint8_t> mask,
                              std::span<double> epe) {
  detail::RowPartial row;
  const size_t begin = size_t(j) * size_t(truth.width);
  for (size_t idx = begin; idx < begin + size_t(truth.width); ++idx) {
    epe[idx] = kNaN;
    const uint8_t raw = mask[idx];
    if (raw > uint8_t(PixelClass::Sky)) {
      if (row.badMaskIndex < 0) row.badMaskIndex = (long long)idx;
      continue;
    }
    const auto cls = PixelClass(raw);
    countClass(row.counts, cls);
    // `all`: finite base depth, in front of camera k; sky is excluded (no depth, docs/design.md §4).
    const bool inAll = std::isfinite(baseDepth[idx]) && cls != PixelClass::Behind &&
                       cls != PixelClass::Sky;
    if (!inAll) continue;
    const bool inNoc = cls == PixelClass::Visible;  // in frame and not occluded
    const double ut = truth.u[idx], vt = truth.v[idx];
    const double ue = estimate.u[idx], ve = estimate.v[idx];
    if (!std::isfinite(ut) || !std::isfinite(vt)) {
      ++row.all.truthMissing;
      row.noc.truthMissing += inNoc;
      continue;
    }
    if (!std::isfinite(ue) || !std::isfinite(ve)) {
      ++row.all.missing;
      row.noc.missing += inNoc;
      continue;
    }
    const double du = ue - ut, dv = ve - vt;
    const double e = std::sqrt(du * du + dv * dv);
    // |truth| is needed only past the absolute threshold (short-circuit saves a sqrt).
    const bool fl = e > kFlAbsolutePx && e > kFlRelative * std::sqrt(ut * ut + vt * vt);
    const double angle = angleDeg(ue, ve, ut, vt);
    epe[idx] = e;
    addError(row.all, e, fl, angle, (long long)idx);
    if (inNoc) addError(row.noc, e, fl, angle, (long long)idx);
  }
  return row;
}

void accumulate(detail::SetPartial& total, const detail::SetPartial& row) {
  total.count += row.count;
  total.missing += row.missing;
  total.truthMissing += row.truthMissing;
  total.over05 += row.over05;
  total.over1 += row.over1;
  total.over3 += row.over3;
  total.fl += row.fl;
  total.sum += row.sum;
  total.sumSq += row.sumSq;
  total.sumAngle += row.sumAngle;
  if (row.maxIndex >= 0 && (total.maxIndex < 0 || row.max > total.max)) {
    total.max = row.max;
    total.maxIndex = row.maxIndex;
  }
}

void accumulate(MaskCounts& total, const MaskCounts& row) {
  total.visible += row.visible;
  total.occluded += row.occluded;
  total.outOfFrame += row.outOfFrame;
  total.behind += row.behind;
  total.sky += row.sky;
}

/// Nearest-rank percentile (the smallest value with at least P % of the values at or below
/// it): rank ⌈P·N/100⌉ of the ascending order, computed in integers so no rounding enters.
size_t nearestRankIndex(int percent, size_t n) {
  const size_t rank = (size_t(percent) * n + 99) / 100;
  return std::max<size_t>(rank, 1) - 1;
}

/// p50/p95/p99 by nth_element: after selecting rank k95 every element before it is ≤ it and
/// every element after it ≥ it, so p99 is searched in the short upper tail and p50 in the
/// prefix (≈ 2 N work instead of 3 N). The selected values are order statistics, hence the same
/// whatever the algorithm's internal order (docs/design.md §8).
void fillPercentiles(std::vector<double>& values, FlowStats& stats) {
  const size_t n = values.size();
  if (n == 0) return;
  const size_t k50 = nearestRankIndex(50, n), k95 = nearestRankIndex(95, n),
               k99 = nearestRankIndex(99, n);
  const auto at = [&](size_t k) { return values.begin() + std::ptrdiff_t(k); };
  std::nth_element(values.begin(), at(k95), values.end());
  stats.p95Px = values[k95];
  if (k99 > k95) std::nth_element(at(k95 + 1), at(k99), values.end());
  stats.p99Px = values[k99];
  if (k50 < k95) std::nth_element(values.begin(), at(k50), at(k95));
  stats.p50Px = values[k50];
}

FlowStats finishStats(const detail::SetPartial& p, int width) {
  FlowStats s;
  s.count = p.count;
  s.missing = p.missing;
  s.truthMissing = p.truthMissing;
  if (p.count == 0) {
    s.meanPx = s.rmsPx = s.maxPx = s.p50Px = s.p95Px = s.p99Px = kNaN;
    s.over05Frac = s.over1Frac = s.over3Frac = s.flFrac = s.aaeDeg = kNaN;
    return s;
  }
  const double n = double(p.count);
  s.meanPx = p.sum / n;
  s.rmsPx = std::sqrt(p.sumSq / n);
  s.maxPx = p.max;
  s.maxI = int(p.maxIndex % width);
  s.maxJ = int(p.maxIndex / width);
  s.over05Frac = double(p.over05) / n;
  s.over1Frac = double(p.over1) / n;
  s.over3Frac = double(p.over3) / n;
  s.flFrac = double(p.fl) / n;
  s.aaeDeg = p.sumAngle / n;
  return s;
}

/// Copies the counted EPEs of each row into the compacted arrays at offsets fixed by the row
/// counts (prefix sums), in parallel; the arrays are identical to a serial row-major copy.
void compactErrors(const FlowField& truth, std::span<const uint8_t> mask, MetricsScratch& s) {
  const int width = truth.width, height = truth.height;
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j < r.end(); ++j) {
      size_t a = s.allOffset[size_t(j)], b = s.nocOffset[size_t(j)];
      const size_t begin = size_t(j) * size_t(width);
      for (size_t idx = begin; idx < begin + size_t(width); ++idx) {
        const double e = s.epe[idx];
        if (std::isnan(e)) continue;
        s.sortedAll[a++] = e;
        if (mask[idx] == uint8_t(PixelClass::Visible)) s.sortedNoc[b++] = e;
      }
    }
  });
}

}  // namespace

FrameMetrics compareFlows(const FlowField& truth, const FlowField& estimate,
                          std::span<const float> baseDepth) {
  MetricsScratch scratch;
  return compareFlows(truth, estimate, baseDepth, truth.mask, scratch);
}

FrameMetrics compareFlows(const FlowField& truth, const FlowField& estimate,
                          std::span<const float> baseDepth, std::span<const uint8_t> mask,
                          MetricsScratch& s) {
  validateInputs(truth, estimate, baseDepth, mask);
  const int height = truth.height;
  s.epe.resize(truth.pixelCount());
  s.rows.assign(size_t(height), detail::RowPartial{});

  // Pass 1 (parallel over rows): each row's partial sums go to its own slot.
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j < r.end(); ++j)
      s.rows[size_t(j)] = processRow(j, truth, estimate, baseDepth, mask, s.epe);
  });

  // Serial reduction in row order: the floating-point sums are the same for any thread count.
  detail::RowPartial total;
  s.allOffset.resize(size_t(height));
  s.nocOffset.resize(size_t(height));
  for (size_t j = 0; j < s.rows.size(); ++j) {
    const detail::RowPartial& row = s.rows[j];
    if (row.badMaskIndex >= 0) throwBadMask(truth.width, mask, row.badMaskIndex);
    s.allOffset[j] = total.all.count;
    s.nocOffset[j] = total.noc.count;
    accumulate(total.all, row.all);
    accumulate(total.noc, row.noc);
    accumulate(total.counts, row.counts);
  }

  FrameMetrics m;
  m.all = finishStats(total.all, truth.width);
  m.noc = finishStats(total.noc, truth.width);
  m.counts = total.counts;

  s.sortedAll.resize(total.all.count);
  s.sortedNoc.resize(total.noc.count);
  compactErrors(truth, mask, s);
  tbb::parallel_invoke([&] { fillPercentiles(s.sortedAll, m.all); },
                       [&] { fillPercentiles(s.sortedNoc, m.noc); });
  return m;
}

namespace {

/// The `all` set's sum of EPEs over one row, in pixel order, with processRow's set rule and
/// finiteness tests; -1 in `badMask` marks a valid row.
struct RowSum {
  double sum = 0;
  size_t count = 0;
  long long badMaskIndex = -1;
};

RowSum rowSumAll(int j, const FlowField& truth, const FlowField& estimate,
                 std::span<const float> baseDepth) {
  RowSum row;
  const size_t begin = size_t(j) * size_t(truth.width);
  for (size_t idx = begin; idx < begin + size_t(truth.width); ++idx) {
    const uint8_t raw = truth.mask[idx];
    if (raw > uint8_t(PixelClass::Sky)) {
      if (row.badMaskIndex < 0) row.badMaskIndex = (long long)idx;
      continue;
    }
    const auto cls = PixelClass(raw);
    if (!std::isfinite(baseDepth[idx]) || cls == PixelClass::Behind || cls == PixelClass::Sky)
      continue;
    const double ut = truth.u[idx], vt = truth.v[idx];
    const double ue = estimate.u[idx], ve = estimate.v[idx];
    if (!std::isfinite(ut) || !std::isfinite(vt) || !std::isfinite(ue) || !std::isfinite(ve))
      continue;
    const double du = ue - ut, dv = ve - vt;
    row.sum += std::sqrt(du * du + dv * dv);
    ++row.count;
  }
  return row;
}

}  // namespace

double meanEndpointErrorAll(const FlowField& truth, const FlowField& estimate,
                            std::span<const float> baseDepth, MetricsScratch& s) {
  validateInputs(truth, estimate, baseDepth, truth.mask);
  const int height = truth.height;
  // Row partials in the scratch's row slots (only .all.sum/.count used), summed serially in
  // row order exactly as compareFlows does: the same double additions in the same order.
  s.rows.resize(size_t(height));
  std::vector<long long> badMask(size_t(height), -1);
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j < r.end(); ++j) {
      const RowSum row = rowSumAll(j, truth, estimate, baseDepth);
      s.rows[size_t(j)].all.sum = row.sum;
      s.rows[size_t(j)].all.count = row.count;
      badMask[size_t(j)] = row.badMaskIndex;
    }
  });
  double sum = 0;
  size_t count = 0;
  for (size_t j = 0; j < size_t(height); ++j) {
    if (badMask[j] >= 0) throwBadMask(truth.width, truth.mask, badMask[j]);
    sum += s.rows[j].all.sum;
    count += s.rows[j].all.count;
  }
  return count == 0 ? kNaN : sum / double(count);
}

std::vector<std::pair<std::string, double>> statColumns(const FlowStats& st) {
  const double values[] = {st.meanPx,     st.rmsPx,     st.maxPx,     st.p50Px,
                           st.p95Px,      st.p99Px,     st.over05Frac, st.over1Frac,
                           st.over3Frac,  st.flFrac,    st.aaeDeg};
  static_assert(std::size(values) == std::size(kStatNames));
  std::vector<std::pair<std::string, double>> columns;
  columns.reserve(std::size(values));
  for (size_t k = 0; k < std::size(values); ++k)
    columns.emplace_back(std::string(kStatNames[k]), values[k]);
  return columns;
}

std::string columnName(std::string_view comparison, std::string_view set, std::string_view stat) {
  std::string name;
  name.reserve(comparison.size() + set.size() + stat.size() + 2);
  name.append(comparison).append("_").append(set).append("_").append(stat);
  return name;
}

std::vector<std::pair<std::string, double>> frameColumns(std::string_view comparison,
                                                         const FrameMetrics& metrics) {
  std::vector<std::pair<std::string, double>> columns;
  const FlowStats* sets[] = {&metrics.all, &metrics.noc};
  for (size_t k = 0; k < std::size(sets); ++k)
    for (auto& [stat, value] : statColumns(*sets[k]))
      columns.emplace_back(columnName(comparison, kSetNames[k], stat), value);
  return columns;
}

namespace {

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
