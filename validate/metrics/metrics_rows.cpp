#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <numbers>
#include <vector>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <warpcheck/flow/vector_rows.h>  // the per-ISA row loops (internal to the source tree)
#include <warpcheck/validate/metrics/metrics_internal.h>

#if defined(WARPCHECK_HAVE_LIBMVEC) && defined(WARPCHECK_VECTOR_ISA_DISPATCH)
#define WARPCHECK_VECTOR_ACOS 1
// glibc's libmvec, x86-64 vector function ABI: acos of 2 doubles (SSE) and of 4 (AVX2).
extern "C" __m128d _ZGVbN2v_acos(__m128d);
extern "C" __m256d _ZGVdN4v_acos(__m256d);
#endif

namespace warpcheck {
namespace metrics_internal {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// KITTI 2015 flow outlier (Menze & Geiger, CVPR 2015; KITTI scene-flow benchmark devkit): a
// pixel is correct when its EPE is < 3 px OR < 5 % of the true flow's magnitude.
constexpr double kFlAbsolutePx = 3.0;
constexpr double kFlRelative = 0.05;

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


/// Doubles per libmvec call (the AVX2 variant's width); row buffers are padded to a multiple.
constexpr size_t kAcosLanes = 4;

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
// call: libmvec's acos(1) is +0 (checked in tests/validate/metrics/test_metrics.cpp), so the angles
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


}  // namespace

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

}  // namespace metrics_internal
}  // namespace warpcheck
