#pragma once
// Internal to the metrics room (not installed): what the pass over the pixels, the percentile
// selection and the fused search mean share. One concept per file:
//   metrics.cpp              input checks, the batch's serial reduction, column names;
//   metrics_rows.cpp         per-pixel classification and the per-row sums (the pass);
//   metrics_percentiles.cpp  p50/p95/p99 by histogram and selection;
//   metrics_search_mean.cpp  the `all` mean EPE the refresh search evaluates on the fly;
//   metrics_image.cpp        image-space PSNR and hole fraction.
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>

#include <warpcheck/validate/metrics/metrics.h>

namespace warpcheck::metrics_internal {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string sizeText(size_t n) { return std::to_string(n); }

/// A pixel's sets (docs/design.md §4): outside both, `all` only, or `all` and `noc`.
enum SetCode : uint8_t { kOutside = 0, kAllOnly = 1, kAllAndNoc = 2 };

/// Finite (not NaN, not ±inf), branch-free.
[[gnu::always_inline]] inline bool isFinite(double x) { return std::fabs(x) <= DBL_MAX; }

/// Sizes of one comparison's inputs against the truth's (InputError naming the culprit).
void validateInputs(const FlowField& truth, const FlowField& estimate,
                    std::span<const float> baseDepth, std::span<const uint8_t> mask);

/// The InputError of a mask value outside 0..4 at pixel index `idx`.
[[noreturn]] void throwBadMask(int width, std::span<const uint8_t> mask, long long idx);

/// The whole pass (metrics_rows.cpp): every row's classes into s.rowClasses and s.setCode and,
/// per comparison, its row partials into s.rows and its per-pixel EPEs into s.epe.
void passOverRows(std::span<const FlowComparison> comparisons, std::span<const float> baseDepth,
                  std::span<const uint8_t> mask, MetricsScratch& s);

/// p50/p95/p99 of every comparison asking for percentiles (metrics_percentiles.cpp), from the
/// pass's per-pixel EPEs and set codes; lowestPositiveBits[c] is comparison c's smallest
/// positive EPE's bit pattern.
void selectPercentiles(std::span<const FlowComparison> comparisons, std::span<FrameMetrics> out,
                       MetricsScratch& s, std::span<const uint64_t> lowestPositiveBits);

}  // namespace warpcheck::metrics_internal
