#include <warpcheck/validate/metrics/metrics.h>

#include <algorithm>
#include <cmath>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/metrics/metrics_internal.h>

namespace warpcheck {
namespace metrics_internal {
namespace {

void requireSize(size_t got, size_t want, const char* what) {
  if (got != want)
    throw InputError("", what,
                     "has " + sizeText(got) + " values, expected " + sizeText(want) +
                         " (one per pixel of the truth flow)");
}

}  // namespace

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

}  // namespace metrics_internal

using namespace metrics_internal;

namespace {

void validateBatch(std::span<const FlowComparison> comparisons, std::span<const float> baseDepth,
                   std::span<const uint8_t> mask, std::span<const FrameMetrics> out) {
  if (out.size() != comparisons.size())
    throw InputError("", "out",
                     "holds " + sizeText(out.size()) + " results for " +
                         sizeText(comparisons.size()) + " comparisons");
  for (size_t c = 0; c < comparisons.size(); ++c) {
    const FlowComparison& cmp = comparisons[c];
    if (cmp.reference == nullptr || cmp.estimate == nullptr)
      throw InputError("", "comparison " + sizeText(c), "has no reference or no estimate");
    validateInputs(*cmp.reference, *cmp.estimate, baseDepth, mask);
    const FlowField& first = *comparisons[0].reference;
    if (cmp.reference->width != first.width || cmp.reference->height != first.height)
      throw InputError("", "comparison " + sizeText(c) + " reference",
                       "size " + std::to_string(cmp.reference->width) + "x" +
                           std::to_string(cmp.reference->height) + " differs from the first's " +
                           std::to_string(first.width) + "x" + std::to_string(first.height));
  }
}

void accumulate(MaskCounts& total, const MaskCounts& row) {
  total.visible += row.visible;
  total.occluded += row.occluded;
  total.outOfFrame += row.outOfFrame;
  total.behind += row.behind;
  total.sky += row.sky;
}

/// Adds row j's partial; the maximum keeps the first row holding it (strict '>').
void accumulate(detail::SetPartial& total, const detail::SetPartial& row, size_t j,
                long long& maxRow) {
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
  total.lowestPositiveBits = std::min(total.lowestPositiveBits, row.lowestPositiveBits);
  if (row.count > 0 && (maxRow < 0 || row.max > total.max)) {
    total.max = row.max;
    maxRow = (long long)j;
  }
}

/// The first pixel of row `maxRow` whose EPE is the set's maximum: with the first row holding
/// it, the first in row-major order (the tie rule of docs/metrics-notes.md).
long long firstPixelOfMax(std::span<const double> epe, std::span<const uint8_t> setCode,
                          size_t width, long long maxRow, double max, bool noc) {
  if (maxRow < 0) return -1;
  const size_t begin = size_t(maxRow) * width;
  for (size_t idx = begin; idx < begin + width; ++idx)
    if (epe[idx] == max && (!noc || setCode[idx] == kAllAndNoc)) return (long long)idx;
  return -1;
}

FlowStats finishStats(const detail::SetPartial& p, int width, const FlowComparison& cmp) {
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
  s.aaeDeg = cmp.angle ? p.sumAngle / n : kNaN;
  if (!cmp.percentiles) s.p50Px = s.p95Px = s.p99Px = kNaN;
  return s;
}

}  // namespace

void compareFlowsBatch(std::span<const FlowComparison> comparisons,
                       std::span<const float> baseDepth, std::span<const uint8_t> mask,
                       std::span<FrameMetrics> out, MetricsScratch& s) {
  validateBatch(comparisons, baseDepth, mask, out);
  if (comparisons.empty()) return;
  const FlowField& frame = *comparisons[0].reference;
  const size_t width = size_t(frame.width), height = size_t(frame.height),
               pixels = frame.pixelCount(), count = comparisons.size();
  s.epe.resize(count * pixels);
  s.setCode.resize(pixels);
  s.rows.resize(height * count);
  s.rowClasses.resize(height);
  passOverRows(comparisons, baseDepth, mask, s);

  // Serial reduction in row order: the floating-point sums are the same for any thread count.
  MaskCounts counts;
  for (const detail::RowClasses& row : s.rowClasses) {
    if (row.badMaskIndex >= 0) throwBadMask(frame.width, mask, row.badMaskIndex);
    accumulate(counts, row.counts);
  }
  s.lowestPositiveBits.resize(count);
  for (size_t c = 0; c < count; ++c) {
    detail::ComparisonPartial total;
    long long allMaxRow = -1, nocMaxRow = -1;
    for (size_t j = 0; j < height; ++j) {
      const detail::ComparisonPartial& row = s.rows[j * count + c];
      accumulate(total.all, row.all, j, allMaxRow);
      accumulate(total.noc, row.noc, j, nocMaxRow);
    }
    const std::span<const double> epe(s.epe.data() + c * pixels, pixels);
    total.all.maxIndex = firstPixelOfMax(epe, s.setCode, width, allMaxRow, total.all.max, false);
    total.noc.maxIndex = firstPixelOfMax(epe, s.setCode, width, nocMaxRow, total.noc.max, true);
    out[c].all = finishStats(total.all, frame.width, comparisons[c]);
    out[c].noc = finishStats(total.noc, frame.width, comparisons[c]);
    out[c].counts = counts;
    s.lowestPositiveBits[c] = total.all.lowestPositiveBits;
  }
  selectPercentiles(comparisons, out, s, s.lowestPositiveBits);
}

FrameMetrics compareFlows(const FlowField& truth, const FlowField& estimate,
                          std::span<const float> baseDepth) {
  MetricsScratch scratch;
  return compareFlows(truth, estimate, baseDepth, truth.mask, scratch);
}

FrameMetrics compareFlows(const FlowField& truth, const FlowField& estimate,
                          std::span<const float> baseDepth, std::span<const uint8_t> mask,
                          MetricsScratch& s) {
  const FlowComparison comparison{&truth, &estimate};
  FrameMetrics m;
  compareFlowsBatch(std::span(&comparison, 1), baseDepth, mask, std::span(&m, 1), s);
  return m;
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

}  // namespace warpcheck
