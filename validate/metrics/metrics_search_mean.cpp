#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <warpcheck/flow/linearized_rows.h>  // internal to the source tree, like vector_rows.h
#include <warpcheck/flow/vector_rows.h>  // the per-ISA row loops (internal to the source tree)
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/metrics/metrics_internal.h>

namespace warpcheck {
using namespace metrics_internal;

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

}  // namespace warpcheck
