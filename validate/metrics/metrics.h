#pragma once
/// Per-frame flow metrics (docs/design.md §4) and the CSV column names they go under (docs/design.md §5).
///
/// Definitions, sets and the determinism argument are written out in docs/metrics-notes.md.
/// In short: endpoint error EPE = |estimate − truth| in pixels per pixel; `all` = finite base
/// depth and in front of camera k (the paper's set), `noc` = all ∩ in frame ∩ not occluded;
/// every reduction is bit-identical for any TBB thread count.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <warpcheck/flow/flow_field.h>

namespace warpcheck {

struct LinearizedFlow;
struct Motion;

/// Statistics of the endpoint errors of one pixel set (docs/design.md §4). Every `_px` value is in
/// pixels; `_frac` values are shares of `count`. With count == 0 every statistic is NaN and
/// max_i = max_j = -1.
struct FlowStats {
  size_t count = 0;          ///< pixels in the set with a finite truth and a finite estimate
  size_t missing = 0;        ///< pixels in the set whose ESTIMATE is non-finite (excluded)
  size_t truthMissing = 0;  ///< pixels in the set whose TRUTH is non-finite (excluded)
  double meanPx = 0;        ///< mean EPE — the paper's "MSE" (eq. 11, a per-pixel mean, §3)
  double rmsPx = 0;         ///< sqrt(mean EPE²)
  double maxPx = 0;         ///< largest EPE (first pixel in row-major order on ties)
  int maxI = -1, maxJ = -1;  ///< column i and row j of maxPx
  double p50Px = 0, p95Px = 0, p99Px = 0;  ///< nearest-rank percentiles of the EPEs
  double over05Frac = 0, over1Frac = 0, over3Frac = 0;  ///< share with EPE > 0.5 / 1 / 3 px
  double flFrac = 0;   ///< KITTI 2015 Fl: share with EPE > 3 px AND EPE > 5 % of |truth|
  double aaeDeg = 0;   ///< mean angle between (u,v,1) and (u_gt,v_gt,1) (Barron et al. 1994)
};

/// Density of an estimate on a pixel set (KITTI's "density"): the share of the set's pixels with
/// a finite truth that have a finite estimate, count / (count + missing). NaN when there is no
/// such pixel. Error statistics cover only the estimated pixels, so they are read with it: a
/// missing estimate is reported as missing, never as a zero error.
inline double estimateDensity(const FlowStats& s) {
  const size_t judged = s.count + s.missing;
  return judged == 0 ? std::numeric_limits<double>::quiet_NaN() : double(s.count) / double(judged);
}

/// Whether the set had pixels to judge but the estimate covered none of them: its statistics are
/// NaN because the estimate is missing, not because the set is empty.
inline bool estimateMissing(const FlowStats& s) { return s.count == 0 && s.missing > 0; }

/// Pixels of the frame per mask class (docs/design.md §5 mask values), over the whole frame.
struct MaskCounts {
  size_t visible = 0, occluded = 0, outOfFrame = 0, behind = 0, sky = 0;
};

/// Metrics of one comparison in one frame: both pixel sets and the class counts.
struct FrameMetrics {
  FlowStats all, noc;
  MaskCounts counts;
};

namespace detail {
/// One row's partial sums for one pixel set of one comparison; rows are reduced serially in row
/// order so the result does not depend on how TBB splits the rows (docs/design.md §8).
struct SetPartial {
  size_t count = 0, missing = 0, truthMissing = 0, over05 = 0, over1 = 0, over3 = 0, fl = 0;
  double sum = 0, sumSq = 0, sumAngle = 0, max = 0;
  long long maxIndex = -1;  ///< row-major pixel index of `max` (of the frame's total only)
  uint64_t lowestPositiveBits = ~uint64_t(0);  ///< bit pattern of the smallest EPE > 0 (`all`)
};
struct ComparisonPartial {
  SetPartial all, noc;
};
/// What a row contributes independently of the comparisons: its class counts and mask check.
struct RowClasses {
  MaskCounts counts;
  long long badMaskIndex = -1;  ///< first pixel of the row with a mask value outside 0..4
};
}  // namespace detail

/// Reusable buffers so that repeated calls at one resolution do not allocate.
struct MetricsScratch {
  std::vector<double> epe;       ///< per comparison and pixel; NaN where the pixel is not counted
  std::vector<uint8_t> setCode;  ///< per pixel: outside, `all` only, `all` and `noc`
  std::vector<detail::ComparisonPartial> rows;  ///< per row and comparison (row-major)
  std::vector<detail::RowClasses> rowClasses;   ///< per row
  std::vector<uint64_t> lowestPositiveBits;     ///< per comparison: the percentiles' bin range
  std::vector<uint64_t> histograms;  ///< per comparison and pixel chunk: `all` | `noc` << 32
  std::vector<uint16_t> binKeys;     ///< per comparison and pixel: the percentile bin | noc flag
  std::vector<uint8_t> binTargets;  ///< per comparison, set and bin: 1 + the rank gathered there
  std::vector<std::vector<double>> candidates;  ///< the values of the bins holding the ranks
};

/// One comparison of a batch: `estimate` judged against `reference` (the "truth" of the single
/// comparison). The flags say which of the two costly statistics are asked for; a statistic
/// not asked for is NaN and its work is skipped (docs/design.md §4, §7).
struct FlowComparison {
  const FlowField* reference = nullptr;
  const FlowField* estimate = nullptr;
  bool percentiles = true;  ///< p50/p95/p99
  bool angle = true;        ///< aae_deg
};

/// All `comparisons` of one frame in one pass over the pixels: each pixel is classified once
/// (mask class, base depth) and every comparison's statistics are taken from it. out[c] is,
/// bit for bit, compareFlows(*comparisons[c].reference, *comparisons[c].estimate, baseDepth,
/// mask, scratch) for the statistics asked for. Every reference must have the size of the first;
/// `mask` and `baseDepth` one value per pixel. Throws InputError as compareFlows does (the
/// reference named "truth"), and when `out` does not hold one FrameMetrics per comparison.
void compareFlowsBatch(std::span<const FlowComparison> comparisons,
                       std::span<const float> baseDepth, std::span<const uint8_t> mask,
                       std::span<FrameMetrics> out, MetricsScratch& scratch);

/// Compares `estimate` against `truth` at the base frame. The pixel classes come from
/// `truth.mask` (required: one PixelClass per pixel). `baseDepth` is the base frame's depth Z
/// (docs/design.md §2), one value per pixel; a non-finite depth takes the pixel out of both sets.
/// Throws InputError when sizes disagree, the mask is missing or holds a value outside 0..4.
FrameMetrics compareFlows(const FlowField& truth, const FlowField& estimate,
                          std::span<const float> baseDepth);

/// As above with the pixel classes given explicitly — for comparisons whose reference is not
/// the ground truth (`linearization` = depth-image warp vs linearized flow, docs/design.md §4) and
/// therefore carries no visibility; pass the ground truth's mask.
FrameMetrics compareFlows(const FlowField& truth, const FlowField& estimate,
                          std::span<const float> baseDepth, std::span<const uint8_t> mask,
                          MetricsScratch& scratch);

/// compareFlows(truth, estimate, baseDepth).all.meanPx alone, bit for bit (the same per-row sums
/// in the same order), without the other statistics, the EPE buffer or the percentiles: for
/// callers that use only the mean, such as the longest-interval search. NaN on an empty set.
/// Throws InputError as compareFlows does.
double meanEndpointErrorAll(const FlowField& truth, const FlowField& estimate,
                            std::span<const float> baseDepth, MetricsScratch& scratch);

/// meanEndpointErrorAll(truth, F, baseDepth) with F = evaluate(lf, p), bit for bit, without
/// writing F: each row of the linearized flow is evaluated into a row buffer (the same floats as
/// evaluate()) and its end-point errors summed at once. For the longest-interval search, which
/// needs only this mean of each frame. Throws InputError as meanEndpointErrorAll does, and when
/// lf's size differs from the truth's.
double meanEndpointErrorAllLinearized(const FlowField& truth, const LinearizedFlow& lf,
                                      const Motion& p, std::span<const float> baseDepth,
                                      MetricsScratch& scratch);

/// The statistic names of the CSV contract, in column order (docs/design.md §5).
inline constexpr std::string_view kStatNames[] = {
    "mean_px",   "rms_px",      "max_px",     "p50_px",     "p95_px",  "p99_px",
    "over05_frac", "over1_frac", "over3_frac", "fl_frac",    "aae_deg"};

/// The pixel-set names of the CSV contract (docs/design.md §5).
inline constexpr std::string_view kSetNames[] = {"all", "noc"};

/// (name, value) for each statistic of `stats`, in kStatNames order.
std::vector<std::pair<std::string, double>> statColumns(const FlowStats& stats);

/// The CSV column `<comparison>_<set>_<stat>`, e.g. `total_noc_mean_px` (docs/design.md §5).
std::string columnName(std::string_view comparison, std::string_view set, std::string_view stat);

/// All 22 columns of one comparison: the `all` set's statistics, then the `noc` set's, each
/// named by columnName().
std::vector<std::pair<std::string, double>> frameColumns(std::string_view comparison,
                                                         const FrameMetrics& metrics);

/// PSNR in dB between two images of `channels` interleaved linear-RGB(-like) floats per pixel,
/// over the pixels with coverageMask != 0 (something was splatted there) and setMask != 0 (an
/// empty setMask selects every pixel). Values are clamped to [0, 1] and the peak is 1:
/// PSNR = 10 log10(1 / MSE), MSE over the selected pixels and all channels. Returns +inf when
/// the images agree on the selection, NaN when nothing is selected; a NaN sample gives NaN.
/// Throws InputError when sizes disagree.
double psnrCovered(std::span<const float> imageA, std::span<const float> imageB, int channels,
                   std::span<const uint8_t> coverageMask, std::span<const uint8_t> setMask);

/// Share of the set pixels (setMask != 0; empty = every pixel) that nothing covered
/// (coverageMask == 0). NaN when the set is empty. Throws InputError when sizes disagree.
double holeFraction(std::span<const uint8_t> coverageMask, std::span<const uint8_t> setMask);

}  // namespace warpcheck
