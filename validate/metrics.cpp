#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <warpcheck/validate/metrics.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <cmath>
#include <limits>
#include <numbers>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <warpcheck/flow/linearized_rows.h>  // internal to the source tree, like vector_rows.h
#include <warpcheck/flow/vector_rows.h>  // the per-ISA row loops (internal to the source tree)
#include <warpcheck/raytrace/input_error.h>

#if defined(WARPCHECK_HAVE_LIBMVEC) && defined(WARPCHECK_VECTOR_ISA_DISPATCH)
#define WARPCHECK_VECTOR_ACOS 1
// glibc's libmvec, x86-64 vector function ABI: acos of 2 doubles (SSE) and of 4 (AVX2).
extern "C" __m128d _ZGVbN2v_acos(__m128d);
extern "C" __m256d _ZGVdN4v_acos(__m256d);
#endif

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

[[noreturn]] void throwBadMask(int width, std::span<const uint8_t> mask, long long idx) {
  throw InputError("", "mask at pixel (" + std::to_string(idx % width) + ", " +
                           std::to_string(idx / width) + ")",
                   "value " + std::to_string(int(mask[size_t(idx)])) +
                       " is not a PixelClass (0 visible .. 4 sky, docs/design.md §5)");
}

// ---- the pass over the pixels -----------------------------------------------------------------
//
// Per row: the pixels are classified once (setCode); then, for each comparison, rowErrors
// computes on every lane (vectorised by the compiler: no branch, every value computed and
// selected) the EPE, its terms in each set's sums, the AAE's cosine, and the statistics that do
// not depend on an order of addition (integer counts, maxima of bit patterns); libmvec turns
// the cosines into angles; sumRow adds the double sums serially in pixel order. Every double sum
// therefore has the operands and the order of the one-pixel-at-a-time loop it replaces
// (docs/design.md §8): a pixel outside a set adds +0.0, which leaves a sum of non-negative terms
// (never −0) unchanged bit for bit.

/// A pixel's sets (docs/design.md §4): outside both, `all` only, or `all` and `noc`.
enum SetCode : uint8_t { kOutside = 0, kAllOnly = 1, kAllAndNoc = 2 };

/// Doubles per libmvec call (the AVX2 variant's width); row buffers are padded to a multiple.
constexpr size_t kAcosLanes = 4;

/// Finite (not NaN, not ±inf), branch-free.
[[gnu::always_inline]] inline bool isFinite(double x) { return std::fabs(x) <= DBL_MAX; }

/// The row's set codes, class counts and first bad mask value, branch-free for the vectoriser
/// (a value outside 0..4 is in no class and no set; the row is then scanned for the first one).
[[gnu::always_inline]] inline detail::RowClasses classifyRow(size_t begin, size_t width,
                                                             std::span<const uint8_t> mask,
                                                             std::span<const float> baseDepth,
                                                             uint8_t* setCode) {
  const uint8_t* raw = mask.data() + begin;
  const float* depth = baseDepth.data() + begin;
  uint32_t visible = 0, occluded = 0, outOfFrame = 0, behind = 0, sky = 0, bad = 0;
  for (size_t i = 0; i < width; ++i) {
    const uint8_t m = raw[i];
    visible += m == uint8_t(PixelClass::Visible);
    occluded += m == uint8_t(PixelClass::Occluded);
    outOfFrame += m == uint8_t(PixelClass::OutOfFrame);
    behind += m == uint8_t(PixelClass::Behind);
    sky += m == uint8_t(PixelClass::Sky);
    bad += m > uint8_t(PixelClass::Sky);
    // `all`: finite base depth, in front of camera k; sky is excluded (no depth, docs/design.md §4).
    const bool inAll = (m < uint8_t(PixelClass::Behind)) & isFinite(depth[i]);
    const uint8_t inAllCode = m == uint8_t(PixelClass::Visible) ? kAllAndNoc : kAllOnly;
    setCode[i] = inAll ? inAllCode : uint8_t(kOutside);
  }
  detail::RowClasses row;
  row.counts = {visible, occluded, outOfFrame, behind, sky};
  for (size_t i = 0; bad > 0 && i < width; ++i)
    if (raw[i] > uint8_t(PixelClass::Sky)) {
      row.badMaskIndex = (long long)(begin + i);
      break;
    }
  return row;
}

/// One comparison's inputs at the start of a row.
struct RowFlows {
  const float *ut, *vt, *ue, *ve;
};

/// One comparison's per-pixel terms of a row in the `all` set: its EPE and angle (+0 outside it).
/// angleAll holds the cosines until the acos; it is padded to a multiple of kAcosLanes.
struct RowTerms {
  double *epeAll, *angleAll;
};


/// All lanes set when `b`, for masking bit patterns without a branch.
[[gnu::always_inline]] inline uint64_t laneMask(bool b) { return uint64_t(0) - uint64_t(b); }

/// The EPE of each pixel of the row into `epe` (NaN where the pixel is not counted), its terms
/// and cosines into `t`, and the integer counters, maxima and smallest positive EPE of both
/// sets. Inside a set a non-finite truth counts as truth_missing, else a non-finite estimate as
/// missing (docs/metrics-notes.md).
[[gnu::always_inline]] inline void rowErrors(const RowFlows& f, const uint64_t* setCode,
                                             size_t width, double* epe, const RowTerms& t,
                                             detail::ComparisonPartial& p) {
  size_t count = 0, truthMissing = 0, missing = 0, over05 = 0, over1 = 0, over3 = 0;
  size_t nocCount = 0, nocTruthMissing = 0, nocMissing = 0, nocOver05 = 0, nocOver1 = 0,
         nocOver3 = 0;
  // Bit patterns of non-negative doubles order as the values; bits − 1 wraps a zero to the top.
  uint64_t maxBits = 0, nocMaxBits = 0, lowestPositiveBelow = ~uint64_t(0);
  for (size_t i = 0; i < width; ++i) {
    const double ut = f.ut[i], vt = f.vt[i], ue = f.ue[i], ve = f.ve[i];
    const bool inAll = setCode[i] != kOutside, inNoc = setCode[i] == kAllAndNoc;
    const bool truthOk = isFinite(ut) & isFinite(vt), estimateOk = isFinite(ue) & isFinite(ve);
    const bool counted = inAll & truthOk & estimateOk, countedNoc = counted & inNoc;
    const bool noTruth = inAll & !truthOk, noEstimate = inAll & truthOk & !estimateOk;
    const double du = ue - ut, dv = ve - vt;
    const double e = std::sqrt(du * du + dv * dv);
    // AAE (Barron et al. 1994; Baker et al. 2011 §4.1): the angle between the space-time
    // vectors (u, v, 1) and (u_gt, v_gt, 1), acos argument clamped against rounding.
    const double dot = ue * ut + ve * vt + 1.0;
    const double norms = std::sqrt((ue * ue + ve * ve + 1.0) * (ut * ut + vt * vt + 1.0));
    const double cosAngle = std::clamp(dot / norms, -1.0, 1.0);
    epe[i] = counted ? e : kNaN;
    t.epeAll[i] = counted ? e : 0.0;
    t.angleAll[i] = counted ? cosAngle : 1.0;  // acos(1) = +0
    const bool o05 = counted & (e > 0.5), o1 = counted & (e > 1.0), o3 = counted & (e > 3.0);
    count += counted;
    truthMissing += noTruth;
    missing += noEstimate;
    over05 += o05;
    over1 += o1;
    over3 += o3;
    nocCount += countedNoc;
    nocTruthMissing += noTruth & inNoc;
    nocMissing += noEstimate & inNoc;
    nocOver05 += o05 & inNoc;
    nocOver1 += o1 & inNoc;
    nocOver3 += o3 & inNoc;
    const uint64_t bits = std::bit_cast<uint64_t>(e);
    maxBits = std::max(maxBits, bits & laneMask(counted));
    nocMaxBits = std::max(nocMaxBits, bits & laneMask(countedNoc));
    lowestPositiveBelow = std::min(lowestPositiveBelow, (bits - 1) | laneMask(!counted));
  }
  p.all = {.count = count,
           .missing = missing,
           .truthMissing = truthMissing,
           .over05 = over05,
           .over1 = over1,
           .over3 = over3,
           .max = std::bit_cast<double>(maxBits)};
  p.noc = {.count = nocCount,
           .missing = nocMissing,
           .truthMissing = nocTruthMissing,
           .over05 = nocOver05,
           .over1 = nocOver1,
           .over3 = nocOver3,
           .max = std::bit_cast<double>(nocMaxBits)};
  p.all.lowestPositiveBits =
      lowestPositiveBelow == ~uint64_t(0) ? lowestPositiveBelow : lowestPositiveBelow + 1;
}

/// x[i] ← acos(x[i]) · 180/π for i < n (n a multiple of kAcosLanes).
using AcosDegreesFunction = void (*)(double* x, size_t n);

#if defined(WARPCHECK_VECTOR_ACOS)
void acosDegreesSse(double* x, size_t n) {
  const __m128d toDeg = _mm_set1_pd(kRadToDeg);
  for (size_t i = 0; i < n; i += 2)
    _mm_storeu_pd(x + i, _mm_mul_pd(_ZGVbN2v_acos(_mm_loadu_pd(x + i)), toDeg));
}

// Four cosines of exactly 1 (pixels outside the set, or an estimate equal to the truth) skip the
// call: libmvec's acos(1) is +0 (checked in tests/validate/test_metrics.cpp), so the angles
// and the sums are the same bit for bit.
WARPCHECK_TARGET_AVX2 void acosDegreesAvx2(double* x, size_t n) {
  const __m256d toDeg = _mm256_set1_pd(kRadToDeg), one = _mm256_set1_pd(1.0);
  for (size_t i = 0; i < n; i += 4) {
    const __m256d c = _mm256_loadu_pd(x + i);
    if (_mm256_movemask_pd(_mm256_cmp_pd(c, one, _CMP_EQ_OQ)) == 0xF) {
      _mm256_storeu_pd(x + i, _mm256_setzero_pd());
      continue;
    }
    _mm256_storeu_pd(x + i, _mm256_mul_pd(_ZGVdN4v_acos(c), toDeg));
  }
}
#else
void acosDegreesScalar(double* x, size_t n) {
  for (size_t i = 0; i < n; ++i) x[i] = std::acos(x[i]) * kRadToDeg;
}
#endif

/// libmvec's acos for the ISA. The AVX-512 kernels use the AVX2 variant too, so the AAE is the
/// same on every CPU with AVX2 (docs/metrics-notes.md "Angular error" gives the measured cost
/// and accuracy of each).
AcosDegreesFunction acosDegreesFunction(VectorIsa isa) {
#if defined(WARPCHECK_VECTOR_ACOS)
  return isa == VectorIsa::Sse2 ? acosDegreesSse : acosDegreesAvx2;
#else
  (void)isa;
  return acosDegreesScalar;
#endif
}

/// The double sums of a row, serially in pixel order; a `noc` term is the `all` one where the
/// pixel is in `noc` and +0 elsewhere, selected here rather than stored by rowErrors.
template <bool kAngle>
[[gnu::always_inline]] inline void sumRow(const RowTerms& t, const uint64_t* setCode, size_t width,
                                          detail::ComparisonPartial& p) {
  double sum = 0, sumSq = 0, sumAngle = 0, nocSum = 0, nocSumSq = 0, nocSumAngle = 0;
  for (size_t i = 0; i < width; ++i) {
    const bool inNoc = setCode[i] == kAllAndNoc;
    const double e = t.epeAll[i], eNoc = inNoc ? e : 0.0;
    sum += e;
    sumSq += e * e;
    nocSum += eNoc;
    nocSumSq += eNoc * eNoc;
    if constexpr (kAngle) {
      sumAngle += t.angleAll[i];
      nocSumAngle += inNoc ? t.angleAll[i] : 0.0;
    }
  }
  p.all.sum = sum;
  p.all.sumSq = sumSq;
  p.all.sumAngle = sumAngle;
  p.noc.sum = nocSum;
  p.noc.sumSq = nocSumSq;
  p.noc.sumAngle = nocSumAngle;
}

/// KITTI Fl of a row: |truth| is needed only past the absolute threshold, so rows without an
/// EPE > 3 px skip this (rowErrors counted them in over3).
[[gnu::always_inline]] inline void flRow(const RowFlows& f, const uint64_t* setCode,
                                         const RowTerms& t, size_t width,
                                         detail::ComparisonPartial& p) {
  for (size_t i = 0; i < width; ++i) {
    const double e = t.epeAll[i];
    if (!(e > kFlAbsolutePx)) continue;
    const double ut = f.ut[i], vt = f.vt[i];
    const bool outlier = e > kFlRelative * std::sqrt(ut * ut + vt * vt);
    p.all.fl += outlier;
    p.noc.fl += outlier & (setCode[i] == kAllAndNoc);
  }
}

/// Row buffers, one set per thread and reused across ranges and calls: allocating them per TBB
/// range cost about 8 % of a 320-wide frame's pass. A row writes them before it reads them, so
/// nothing carries from one row (or call) to the next.
struct RowBuffers {
  std::vector<double> epeAll, angleAll;
  // The row's set codes widened to 64 bits for the per-comparison loops: with a byte among its
  // inputs the vectoriser processes 64 pixels per AVX-512 step and spills most of its registers;
  // with floats the narrowest, 16.
  std::vector<uint64_t> setCode;
  RowTerms terms(size_t width) {
    setCode.resize(width);
    epeAll.resize(width);
    // Padded to whole libmvec calls; the padding lanes' angles are computed and never summed.
    angleAll.resize((width + kAcosLanes - 1) / kAcosLanes * kAcosLanes, 1.0);
    return {epeAll.data(), angleAll.data()};
  }
  static RowBuffers& ofThisThread() {
    thread_local RowBuffers buffers;
    return buffers;
  }
};

/// The whole pass: every row's classes and, per comparison, its partial sums and EPEs.
void passOverRows(std::span<const FlowComparison> comparisons, std::span<const float> baseDepth,
                  std::span<const uint8_t> mask, MetricsScratch& s) {
  const FlowField& frame = *comparisons[0].reference;
  const size_t width = size_t(frame.width), pixels = frame.pixelCount(), count = comparisons.size();
  const VectorIsa isa = activeVectorIsa();
  const AcosDegreesFunction acosDegrees = acosDegreesFunction(isa);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, frame.height), [&](const tbb::blocked_range<int>& r) {
        RowBuffers& buf = RowBuffers::ofThisThread();
        const RowTerms t = buf.terms(width);
        const auto row = [&](int j) __attribute__((always_inline)) {
          const size_t begin = size_t(j) * width;
          uint8_t* frameSetCode = s.setCode.data() + begin;
          s.rowClasses[size_t(j)] = classifyRow(begin, width, mask, baseDepth, frameSetCode);
          uint64_t* setCode = buf.setCode.data();
          for (size_t i = 0; i < width; ++i) setCode[i] = frameSetCode[i];
          for (size_t c = 0; c < count; ++c) {
            const FlowComparison& cmp = comparisons[c];
            const RowFlows f{cmp.reference->u.data() + begin, cmp.reference->v.data() + begin,
                             cmp.estimate->u.data() + begin, cmp.estimate->v.data() + begin};
            detail::ComparisonPartial p;
            rowErrors(f, setCode, width, s.epe.data() + c * pixels + begin, t, p);
            if (cmp.angle) {
              acosDegrees(t.angleAll, buf.angleAll.size());
              sumRow<true>(t, setCode, width, p);
            } else {
              sumRow<false>(t, setCode, width, p);
            }
            if (p.all.over3 > 0) flRow(f, setCode, t, width, p);
            s.rows[size_t(j) * count + c] = p;
          }
        };
        detail::rowsWith(isa, row, r.begin(), r.end());
      });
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

// ---- percentiles by selection -----------------------------------------------------------------
//
// Nearest rank (docs/metrics-notes.md): the value of rank ⌈P·N/100⌉. EPEs are non-negative
// doubles, whose IEEE bit patterns order as the values do. A histogram over at most
// kHistogramBins bins of the patterns (zeros in bin 0, the range from the smallest positive
// pattern to the largest split evenly; both known from the pass) tells which bin holds each
// rank, and only that bin's values are selected exactly (std::nth_element). One histogram pass
// over the comparison's per-pixel EPEs serves both sets (noc ⊂ all share the bins; a pixel not
// counted goes to a discard bin). An order statistic is a value, so neither the bins, the pixel
// chunks nor the order of the values change the result (docs/design.md §8).

constexpr size_t kHistogramBins = 4096;
constexpr size_t kDiscardBin = kHistogramBins;  // pixels not counted (NaN EPE)
constexpr size_t kBinSlots = kHistogramBins + 1;
constexpr size_t kRanks = 3;  // p50, p95, p99
constexpr size_t kSets = 2;   // all, noc
// Pixel chunks per comparison for the histogram and gather passes: two, so that one comparison
// alone also keeps two threads busy. The result does not depend on it.
constexpr size_t kChunks = 2;
// One histogram serves both sets: a bin's `all` count in the low 32 bits, its `noc` count in the
// high 32 bits (≤ 2^26 pixels, no carry), so each pixel costs one increment instead of two.
constexpr uint64_t kAllCount = 1, kNocCount = uint64_t(1) << 32;
// Each pixel's bin is computed once, in a loop the compiler vectorises, and kept as a 16-bit key
// (the bin, 13 bits, and whether the pixel is in `noc`); the histogram and the gather read keys.
constexpr uint16_t kNocKey = 0x8000, kBinOfKey = 0x1FFF;
static_assert(kDiscardBin <= kBinOfKey);
// Keys per step of the vectorised loops (the gather looks pixel by pixel only into a block
// holding a target key).
constexpr size_t kKeyBlock = 32;

/// Nearest-rank percentile (the smallest value with at least P % of the values at or below
/// it): rank ⌈P·N/100⌉ of the ascending order, computed in integers so no rounding enters.
size_t nearestRankIndex(int percent, size_t n) {
  const size_t rank = (size_t(percent) * n + 99) / 100;
  return std::max<size_t>(rank, 1) - 1;
}

/// The bin of an EPE's bit pattern: 0 for zero, 1 + (bits − lowest) >> shift up to the largest,
/// kDiscardBin above it (NaN: not counted).
struct Binning {
  uint64_t lowest = 0;   ///< bit pattern of the smallest positive value
  uint64_t highest = 0;  ///< bit pattern of the largest value
  int shift = 0;
  size_t bin(double v) const {
    const uint64_t bits = std::bit_cast<uint64_t>(v);
    if (bits > highest) return kDiscardBin;
    return bits == 0 ? 0 : 1 + size_t((bits - lowest) >> shift);
  }
  /// bin() without a branch, for the vectorised key loop.
  [[gnu::always_inline]] uint16_t key(double v, bool inNoc) const {
    const uint64_t bits = std::bit_cast<uint64_t>(v);
    const uint64_t inRange = 1 + ((bits - lowest) >> shift);
    const uint64_t b = bits > highest ? kDiscardBin : bits == 0 ? 0 : inRange;
    return uint16_t(b | (inNoc ? kNocKey : 0));
  }
};

Binning binningFor(uint64_t lowestPositiveBits, double maxValue) {
  Binning b{lowestPositiveBits, std::bit_cast<uint64_t>(maxValue), 0};
  const uint64_t span = b.highest - b.lowest;
  while ((span >> b.shift) >= kHistogramBins - 1) ++b.shift;
  return b;
}

/// Where a rank lies: its bin and its rank among the bin's values.
struct RankInBin {
  size_t bin = 0, rank = 0;
};

/// The count of `set` in a packed bin.
uint64_t setCount(uint64_t packed, size_t set) {
  return set == 0 ? packed & 0xFFFFFFFFu : packed >> 32;
}

/// The bins of the ascending `ranks` in one scan of the cumulative counts.
void locateRanks(const uint64_t* histogram, size_t set, const size_t (&ranks)[kRanks],
                 RankInBin (&where)[kRanks]) {
  size_t below = 0, q = 0;
  for (size_t bin = 0; q < kRanks; ++bin) {
    const size_t inBin = setCount(histogram[bin], set);
    for (; q < kRanks && ranks[q] < below + inBin; ++q) where[q] = {bin, ranks[q] - below};
    below += inBin;
  }
}

/// The keys the gather pass looks for: per set the bins of its ranks (a slot no key can hold
/// when unused). An `all` target matches the bin whatever the noc flag, a `noc` one only with it.
struct GatherTargets {
  uint16_t all[kRanks], noc[kRanks];
  GatherTargets() {
    std::fill(std::begin(all), std::end(all), uint16_t(0xFFFF));
    std::fill(std::begin(noc), std::end(noc), uint16_t(0xFFFF));
  }
};

/// Whether any of the kKeyBlock keys is a target; branch-free so that the compiler vectorises it.
/// The targets are copied first: the keys could otherwise alias them and block the vectoriser.
[[gnu::always_inline]] inline bool blockHits(const uint16_t* keys, const GatherTargets& targets) {
  const GatherTargets t = targets;
  uint16_t hit = 0;
  for (size_t k = 0; k < kKeyBlock; ++k) {
    const uint16_t key = keys[k], bin = key & kBinOfKey;
    hit |= uint16_t((bin == t.all[0]) | (bin == t.all[1]) | (bin == t.all[2]) |
                    (key == t.noc[0]) | (key == t.noc[1]) | (key == t.noc[2]));
  }
  return hit != 0;
}

/// One comparison's selection state between the passes.
struct Selection {
  FlowStats* stats[kSets] = {nullptr, nullptr};  ///< null: the set needs no percentiles
  Binning binning;
  RankInBin where[kSets][kRanks];
  GatherTargets targets;
  size_t targetCount[kSets] = {0, 0};
  bool gather = false;
};

class PercentileSelector {
 public:
  PercentileSelector(std::span<const FlowComparison> comparisons, std::span<FrameMetrics> out,
                     MetricsScratch& s)
      : s_(s),
        count_(comparisons.size()),
        pixels_(comparisons[0].reference->pixelCount()),
        isa_(activeVectorIsa()),
        selections_(count_) {
    for (size_t c = 0; c < count_; ++c) {
      if (!comparisons[c].percentiles || out[c].all.count == 0) continue;
      selections_[c].stats[0] = &out[c].all;
      if (out[c].noc.count > 0) selections_[c].stats[1] = &out[c].noc;
    }
    s_.histograms.resize(2 * count_ * kChunks * kBinSlots);  // the second half: odd pixels
    s_.binKeys.resize(count_ * pixels_);
    s_.binTargets.assign(count_ * kSets * kBinSlots, 0);
    s_.candidates.resize(count_ * kChunks * kSets * kRanks);
  }

  void run(std::span<const uint64_t> lowestPositiveBits) {
    for (size_t c = 0; c < count_; ++c) {
      Selection& sel = selections_[c];
      if (sel.stats[0] != nullptr)
        sel.binning = binningFor(lowestPositiveBits[c], sel.stats[0]->maxPx);
    }
    forEachChunk([&](size_t c, size_t chunk) { histogram(c, chunk); });
    for (size_t c = 0; c < count_; ++c) locate(c);
    forEachChunk([&](size_t c, size_t chunk) { gather(c, chunk); });
    tbb::parallel_for(size_t(0), count_, [&](size_t c) { select(c); });
  }

 private:
  template <class F>
  void forEachChunk(F&& f) {
    tbb::parallel_for(size_t(0), count_ * kChunks, [&](size_t task) {
      const size_t c = task / kChunks;
      if (selections_[c].stats[0] != nullptr) f(c, task % kChunks);
    });
  }

  size_t chunkBegin(size_t chunk) const { return pixels_ * chunk / kChunks; }
  uint64_t* histogramOf(size_t c, size_t chunk) {
    return s_.histograms.data() + (c * kChunks + chunk) * kBinSlots;
  }
  uint8_t* targetsOf(size_t c, size_t set) {
    return s_.binTargets.data() + (c * kSets + set) * kBinSlots;
  }
  const double* epeOf(size_t c) const { return s_.epe.data() + c * pixels_; }
  uint16_t* keysOf(size_t c) { return s_.binKeys.data() + c * pixels_; }
  std::vector<double>& candidatesOf(size_t c, size_t chunk, size_t set, size_t q) {
    return s_.candidates[((c * kChunks + chunk) * kSets + set) * kRanks + q];
  }

  void histogram(size_t c, size_t chunk) {
    const size_t begin = chunkBegin(chunk), end = chunkBegin(chunk + 1);
    writeKeys(c, begin, end);
    uint64_t* h = histogramOf(c, chunk);
    std::fill(h, h + kBinSlots, uint64_t(0));
    const uint16_t* keys = keysOf(c);
    // Neighbouring pixels often share a bin: two copies, for even and odd pixels, halve the
    // chains of increments of one counter (each waits for the previous store).
    uint64_t* odd = histogramOf(c, chunk) + count_ * kChunks * kBinSlots;
    std::fill(odd, odd + kBinSlots, uint64_t(0));
    const auto add = [&](uint64_t* into, uint16_t key) __attribute__((always_inline)) {
      into[key & kBinOfKey] += kAllCount | (key & kNocKey ? kNocCount : 0);
    };
    size_t idx = begin;
    for (; idx + 1 < end; idx += 2) {
      add(h, keys[idx]);
      add(odd, keys[idx + 1]);
    }
    if (idx < end) add(h, keys[idx]);
    for (size_t k = 0; k < kBinSlots; ++k) h[k] += odd[k];
  }

  /// Every pixel's key of [begin, end), vectorised in blocks of kKeyBlock.
  void writeKeys(size_t c, size_t begin, size_t end) {
    const Binning binning = selections_[c].binning;
    const double* epe = epeOf(c);
    const uint8_t* setCode = s_.setCode.data();
    uint16_t* keys = keysOf(c);
    const auto block = [&](size_t first, size_t last) __attribute__((always_inline)) {
      for (size_t idx = first; idx < last; ++idx)
        keys[idx] = binning.key(epe[idx], setCode[idx] == kAllAndNoc);
    };
    const size_t blocks = (end - begin) / kKeyBlock;
    detail::rowsWith(
        isa_,
        [&](int b) __attribute__((always_inline)) {
          const size_t first = begin + size_t(b) * kKeyBlock;
          block(first, first + kKeyBlock);
        },
        0, int(blocks));
    block(begin + blocks * kKeyBlock, end);
  }

  /// Merges the chunks' histograms and finds each rank's bin; a rank in the zero bin, or in a
  /// bin of a single bit pattern, is known without selection. The other bins become the gather
  /// pass's intervals.
  void locate(size_t c) {
    Selection& sel = selections_[c];
    if (sel.stats[0] == nullptr) return;
    uint64_t* merged = histogramOf(c, 0);
    for (size_t chunk = 1; chunk < kChunks; ++chunk) {
      const uint64_t* h = histogramOf(c, chunk);
      for (size_t k = 0; k < kBinSlots; ++k) merged[k] += h[k];
    }
    for (size_t set = 0; set < kSets; ++set) {
      FlowStats* stats = sel.stats[set];
      if (stats == nullptr) continue;
      const size_t n = stats->count;
      const size_t ranks[kRanks] = {nearestRankIndex(50, n), nearestRankIndex(95, n),
                                    nearestRankIndex(99, n)};
      double* results[kRanks] = {&stats->p50Px, &stats->p95Px, &stats->p99Px};
      locateRanks(merged, set, ranks, sel.where[set]);
      for (size_t q = 0; q < kRanks; ++q) {
        const RankInBin w = sel.where[set][q];
        if (w.bin == 0) {
          *results[q] = 0.0;
        } else if (sel.binning.shift == 0) {
          *results[q] = std::bit_cast<double>(sel.binning.lowest + (w.bin - 1));
        } else if (targetsOf(c, set)[w.bin] == 0) {
          targetsOf(c, set)[w.bin] = uint8_t(q + 1);  // the first rank in the bin gathers
          uint16_t* slots = set == 0 ? sel.targets.all : sel.targets.noc;
          slots[sel.targetCount[set]++] = uint16_t(w.bin | (set == 0 ? 0 : kNocKey));
          sel.gather = true;
        }
      }
    }
  }

  void gather(size_t c, size_t chunk) {
    const Selection& sel = selections_[c];
    if (!sel.gather) return;
    for (size_t set = 0; set < kSets; ++set)
      for (size_t q = 0; q < kRanks; ++q) candidatesOf(c, chunk, set, q).clear();
    const uint16_t* keys = keysOf(c);
    const size_t begin = chunkBegin(chunk), end = chunkBegin(chunk + 1);
    const size_t blocks = (end - begin) / kKeyBlock;
    const auto block = [&](int b) __attribute__((always_inline)) {
      const size_t first = begin + size_t(b) * kKeyBlock;
      if (blockHits(keys + first, sel.targets)) [[unlikely]]
        gatherPixels(c, chunk, first, first + kKeyBlock);
    };
    detail::rowsWith(isa_, block, 0, int(blocks));
    gatherPixels(c, chunk, begin + blocks * kKeyBlock, end);
  }

  /// The pixels of [begin, end) whose bin holds a rank into that rank's candidates.
  void gatherPixels(size_t c, size_t chunk, size_t begin, size_t end) {
    const uint8_t* allTargets = targetsOf(c, 0);
    const uint8_t* nocTargets = targetsOf(c, 1);
    const double* epe = epeOf(c);
    const uint16_t* keys = keysOf(c);
    for (size_t idx = begin; idx < end; ++idx) {
      const uint16_t key = keys[idx], bin = key & kBinOfKey;
      if (const uint8_t t = allTargets[bin]) candidatesOf(c, chunk, 0, t - 1u).push_back(epe[idx]);
      if (const uint8_t t = key & kNocKey ? nocTargets[bin] : 0)
        candidatesOf(c, chunk, 1, t - 1u).push_back(epe[idx]);
    }
  }

  /// nth_element within the bin holding each rank, on the candidates of every chunk.
  void select(size_t c) {
    Selection& sel = selections_[c];
    if (!sel.gather) return;
    for (size_t set = 0; set < kSets; ++set) {
      FlowStats* stats = sel.stats[set];
      if (stats == nullptr) continue;
      double* results[kRanks] = {&stats->p50Px, &stats->p95Px, &stats->p99Px};
      uint8_t* targets = targetsOf(c, set);
      for (size_t q = 0; q < kRanks; ++q) {
        const RankInBin w = sel.where[set][q];
        if (w.bin == 0 || sel.binning.shift == 0) continue;
        const size_t owner = targets[w.bin] - 1u;
        std::vector<double>& values = candidatesOf(c, 0, set, owner);
        if (owner == q) {
          for (size_t chunk = 1; chunk < kChunks; ++chunk) {
            const std::vector<double>& more = candidatesOf(c, chunk, set, owner);
            values.insert(values.end(), more.begin(), more.end());
          }
        }
        const auto nth = values.begin() + std::ptrdiff_t(w.rank);
        std::nth_element(values.begin(), nth, values.end());
        *results[q] = *nth;
      }
    }
  }

  MetricsScratch& s_;
  size_t count_, pixels_;
  VectorIsa isa_;
  std::vector<Selection> selections_;
};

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
  PercentileSelector(comparisons, out, s).run(s.lowestPositiveBits);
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

namespace {

/// One row's share of the `all` set's mean end-point error; badMaskIndex ≥ 0 marks a mask value
/// outside 0..4.
struct RowSum {
  double sum = 0;
  size_t count = 0;
  long long badMaskIndex = -1;
};

/// The `all` set's EPE terms of a row into `terms` (the EPE where the pixel is counted, +0
/// elsewhere: a sum of non-negative terms is never −0, so +0 leaves it unchanged) and its count,
/// with compareFlows' set rule and finiteness tests, branch-free for the vectoriser.
[[gnu::always_inline]] inline RowSum rowTermsAll(size_t begin, size_t width, const FlowField& truth,
                                                const float* ue, const float* ve,
                                                std::span<const float> baseDepth, double* terms) {
  const float *ut = truth.u.data() + begin, *vt = truth.v.data() + begin;
  const uint8_t* mask = truth.mask.data() + begin;
  const float* depth = baseDepth.data() + begin;
  size_t count = 0, badMask = 0;
  for (size_t i = 0; i < width; ++i) {
    // `all`: a mask value below Behind (visible, occluded, out of frame) and a finite depth.
    const bool inAll = (mask[i] < uint8_t(PixelClass::Behind)) & isFinite(depth[i]);
    const bool counted = inAll & isFinite(ut[i]) & isFinite(vt[i]) & isFinite(ue[i]) &
                         isFinite(ve[i]);
    const double du = double(ue[i]) - double(ut[i]), dv = double(ve[i]) - double(vt[i]);
    const double e = std::sqrt(du * du + dv * dv);
    terms[i] = counted ? e : 0.0;
    count += counted;
    badMask += mask[i] > uint8_t(PixelClass::Sky);
  }
  RowSum row;
  row.count = count;
  if (badMask > 0)
    for (size_t i = 0; i < width && row.badMaskIndex < 0; ++i)
      if (mask[i] > uint8_t(PixelClass::Sky)) row.badMaskIndex = (long long)(begin + i);
  return row;
}

// Rows whose serial sums run side by side: each row's sum is still one chain in pixel order,
// but four independent chains keep the adder busy where one would wait on its latency.
constexpr size_t kRowsAtOnce = 4;

/// sums[k] += terms[k][i] for i in pixel order, for `rows` ≤ kRowsAtOnce rows.
[[gnu::always_inline]] inline void sumRowsInPixelOrder(double* const* terms, size_t rows,
                                                       size_t width, double* sums) {
  if (rows == kRowsAtOnce) {
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    for (size_t i = 0; i < width; ++i) {
      s0 += terms[0][i];
      s1 += terms[1][i];
      s2 += terms[2][i];
      s3 += terms[3][i];
    }
    sums[0] = s0, sums[1] = s1, sums[2] = s2, sums[3] = s3;
    return;
  }
  for (size_t k = 0; k < rows; ++k) {
    double sum = 0;
    for (size_t i = 0; i < width; ++i) sum += terms[k][i];
    sums[k] = sum;
  }
}

/// Row buffers of meanEndpointErrorAllOf, per thread as RowBuffers: kRowsAtOnce rows of terms
/// and of estimate u, v.
struct MeanRowBuffers {
  std::vector<double> terms;
  std::vector<float> u, v;
  static MeanRowBuffers& ofThisThread(size_t width) {
    thread_local MeanRowBuffers buffers;
    buffers.terms.resize(kRowsAtOnce * width);
    buffers.u.resize(kRowsAtOnce * width);
    buffers.v.resize(kRowsAtOnce * width);
    return buffers;
  }
};

/// The `all` set's mean end-point error of `truth` against the estimate whose row j
/// estimateRow(j, u, v) returns as (u, v) pointers, filling the row buffers u, v if it needs
/// them. Row partials summed serially in row order, exactly as compareFlows does.
template <class EstimateRow>
double meanEndpointErrorAllOf(const FlowField& truth, std::span<const float> baseDepth,
                              MetricsScratch& s, const EstimateRow& estimateRow) {
  const size_t width = size_t(truth.width), height = size_t(truth.height);
  s.rows.resize(height);  // only .all.sum, .all.count and .all.maxIndex (the bad mask) used
  const VectorIsa isa = activeVectorIsa();
  const int groups = int((height + kRowsAtOnce - 1) / kRowsAtOnce);
  tbb::parallel_for(tbb::blocked_range<int>(0, groups), [&](const tbb::blocked_range<int>& r) {
    MeanRowBuffers& buf = MeanRowBuffers::ofThisThread(width);
    const auto group = [&](int g) __attribute__((always_inline)) {
      const size_t first = size_t(g) * kRowsAtOnce;
      const size_t rows = std::min(kRowsAtOnce, height - first);
      double* terms[kRowsAtOnce];
      for (size_t k = 0; k < rows; ++k) {
        const size_t j = first + k;
        const auto [ue, ve] =
            estimateRow(int(j), buf.u.data() + k * width, buf.v.data() + k * width);
        terms[k] = buf.terms.data() + k * width;
        const RowSum row = rowTermsAll(j * width, width, truth, ue, ve, baseDepth, terms[k]);
        s.rows[j].all.count = row.count;
        s.rows[j].all.maxIndex = row.badMaskIndex;
      }
      double sums[kRowsAtOnce];
      sumRowsInPixelOrder(terms, rows, width, sums);
      for (size_t k = 0; k < rows; ++k) s.rows[first + k].all.sum = sums[k];
    };
    detail::rowsWith(isa, group, r.begin(), r.end());
  });
  double sum = 0;
  size_t count = 0;
  for (const detail::ComparisonPartial& row : std::span(s.rows).first(height)) {
    if (row.all.maxIndex >= 0) throwBadMask(truth.width, truth.mask, row.all.maxIndex);
    sum += row.all.sum;
    count += row.all.count;
  }
  return count == 0 ? kNaN : sum / double(count);
}

}  // namespace

double meanEndpointErrorAll(const FlowField& truth, const FlowField& estimate,
                            std::span<const float> baseDepth, MetricsScratch& s) {
  validateInputs(truth, estimate, baseDepth, truth.mask);
  const size_t width = size_t(truth.width);
  return meanEndpointErrorAllOf(
      truth, baseDepth, s, [&](int j, float*, float*) __attribute__((always_inline)) {
        const size_t begin = size_t(j) * width;
        return std::pair(estimate.u.data() + begin, estimate.v.data() + begin);
      });
}

double meanEndpointErrorAllLinearized(const FlowField& truth, const LinearizedFlow& lf,
                                      const Motion& p, std::span<const float> baseDepth,
                                      MetricsScratch& s) {
  validateInputs(truth, truth, baseDepth, truth.mask);  // the truth's own sizes
  if (lf.intrinsics.width != truth.width || lf.intrinsics.height != truth.height ||
      lf.pixelCount() != truth.pixelCount())
    throw InputError("", "linearized flow",
                     "size " + std::to_string(lf.intrinsics.width) + "x" +
                         std::to_string(lf.intrinsics.height) + " differs from the truth's " +
                         std::to_string(truth.width) + "x" + std::to_string(truth.height));
  float m[6];
  detail::toFloat(p, m);
  const size_t width = size_t(truth.width);
  return meanEndpointErrorAllOf(
      truth, baseDepth, s, [&](int j, float* u, float* v) __attribute__((always_inline)) {
        const size_t begin = size_t(j) * width;
        // evaluate()'s row, the same floats, into the row buffers instead of a flow field.
        detail::evaluateRow(lf, begin, truth.width, m, lf.opx.data() + begin,
                            lf.opy.data() + begin, u, v);
        return std::pair<const float*, const float*>(u, v);
      });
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
