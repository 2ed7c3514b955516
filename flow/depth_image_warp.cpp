#include <warpcheck/flow/depth_image_warp.h>

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/vector_rows.h>

namespace warpcheck {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

using detail::positiveMask;
using detail::valueOrNan;

using detail::WarpTerms;
using detail::warpTerms;

/// Image-plane x of every column's pixel centre (docs/design.md §2: x = i + 0.5 − cx).
std::vector<float> columnCoordinates(const Intrinsics& in) {
  std::vector<float> xs(size_t(in.width));
  for (int i = 0; i < in.width; ++i) xs[size_t(i)] = float(i + 0.5 - in.cx);
  return xs;
}

/// One row of the per-frame warp (x = xc[i], y), flow u, v out.
[[gnu::always_inline]] inline void warpRow(int width, float f, float y, const float* p,
                                           const float* __restrict z, const float* __restrict xc,
                                           float* __restrict u, float* __restrict v) {
  for (int i = 0; i < width; ++i) {
    const float q = f / z[i];
    const WarpTerms<float> t = warpTerms(xc[i], y, q, f, p);
    const float C = f + t.c;
    // Bad depth or behind the camera: a NaN reciprocal makes both flow components NaN.
    const float r = valueOrNan(1.0f / C, positiveMask(z[i]) & positiveMask(C));
    u[i] = t.nu * r;
    v[i] = t.nv * r;
  }
}

}  // namespace

void checkFlowModelInputs(const Intrinsics& in, size_t depthCount) {
  if (in.fx != in.fy) {
    throw InputError("", "intrinsics",
                     fmt::format("fx = {} differs from fy = {}; the depth-image warp and the "
                                 "linearized flow need one focal length (paper eq. 2)",
                                 in.fx, in.fy));
  }
  if (in.width < 1 || in.height < 1 || !(in.fx > 0) || !std::isfinite(in.fx)) {
    throw InputError("", "intrinsics",
                     fmt::format("invalid intrinsics {}x{}, f = {}", in.width, in.height, in.fx));
  }
  if (depthCount != size_t(in.pixelCount())) {
    throw InputError("", "depth",
                     fmt::format("{} depth values for a {}x{} image ({} pixels)", depthCount,
                                 in.width, in.height, in.pixelCount()));
  }
}

void prepareFlowOutput(FlowField& out, int width, int height) {
  const size_t n = size_t(width) * size_t(height);
  if (out.width == width && out.height == height && out.u.size() == n && out.v.size() == n) {
    out.mask.clear();  // every u, v value is overwritten; skip the NaN fill of allocate()
    return;
  }
  out.allocate(width, height, WithMask::kNo);
}

glm::dvec2 depthImageWarpPoint(double x, double y, double Z, double f, const Motion& p) {
  if (!(Z > 0)) return {kNan, kNan};
  const double q = f / Z;  // 0 for Z = +inf: translation terms vanish
  const WarpTerms<double> t = warpTerms(x, y, q, f, p.p.data());
  const double C = f + t.c;
  if (!(C > 0)) return {kNan, kNan};
  return {f * (x + t.a) / C, f * (y + t.b) / C};
}

void depthImageWarp(const Intrinsics& in, std::span<const float> depth, const Motion& motion,
                    FlowField& out) {
  checkFlowModelInputs(in, depth.size());
  prepareFlowOutput(out, in.width, in.height);
  const std::vector<float> xs = columnCoordinates(in);
  const float f = float(in.fx);
  float p[6];
  for (size_t k = 0; k < 6; ++k) p[k] = float(motion.p[k]);
  const int width = in.width;
  forEachRowVectorized(
      in.height, [&](int j) __attribute__((always_inline)) {
        const size_t row = size_t(j) * size_t(width);
        warpRow(width, f, float(j + 0.5 - in.cy), p, depth.data() + row, xs.data(),
                out.u.data() + row, out.v.data() + row);
      });
}

namespace {

/// (N_u, N_v, c) of one row at motion m (linear in m). Invalid depth gives NaN state.
[[gnu::always_inline]] inline void initialTerms(int width, float y, float f, const float* m,
                                                const float* __restrict z,
                                                const float* __restrict xc, float* __restrict nu,
                                                float* __restrict nv, float* __restrict c) {
  for (int i = 0; i < width; ++i) {
    const float q = valueOrNan(f / z[i], positiveMask(z[i]));
    const WarpTerms<float> t = warpTerms(xc[i], y, q, f, m);
    nu[i] = t.nu, nv[i] = t.nv, c[i] = t.c;
  }
}

}  // namespace

IncrementalDepthImageWarp::IncrementalDepthImageWarp(const Intrinsics& in,
                                                     std::span<const float> depth,
                                                     const Motion& pFirst, const Motion& dp,
                                                     const Motion& ddp) {
  reset(in, depth, pFirst, dp, ddp);
}

void IncrementalDepthImageWarp::reset(const Intrinsics& in, std::span<const float> depth,
                                      const Motion& pFirst, const Motion& dp, const Motion& ddp) {
  checkFlowModelInputs(in, depth.size());
  intrinsics_ = in;
  pFirst_ = pFirst, dp_ = dp, ddp_ = ddp;
  accelerated_ = ddp != Motion();
  frame_ = 0;
  const size_t n = size_t(in.pixelCount());
  // resize() keeps the buffers of an equal-sized previous sequence (no refill, no page faults).
  nu_.resize(n), nv_.resize(n), c_.resize(n);
  dnu_.resize(n), dnv_.resize(n), dc_.resize(n);
  if (accelerated_) ddnu_.resize(n), ddnv_.resize(n), ddc_.resize(n);
  float p[6], d[6], dd[6];
  for (size_t k = 0; k < 6; ++k) {
    p[k] = float(pFirst.p[k]), d[k] = float(dp.p[k]), dd[k] = float(ddp.p[k]);
  }
  const float f = float(in.fx);
  const std::vector<float> xs = columnCoordinates(in);
  const int width = in.width;
  const bool accelerated = accelerated_;
  // Initial state and deltas: the terms are linear in p, so the delta of a frame step is the
  // terms evaluated at dp (resp. ddp) itself. Float, like the per-frame warp.
  forEachRowVectorized(
      in.height, [&](int j) __attribute__((always_inline)) {
        const float y = float(j + 0.5 - in.cy);
        const size_t row = size_t(j) * size_t(width);
        initialTerms(width, y, f, p, depth.data() + row, xs.data(), nu_.data() + row,
                     nv_.data() + row, c_.data() + row);
        initialTerms(width, y, f, d, depth.data() + row, xs.data(), dnu_.data() + row,
                     dnv_.data() + row, dc_.data() + row);
        if (accelerated) {
          initialTerms(width, y, f, dd, depth.data() + row, xs.data(), ddnu_.data() + row,
                       ddnv_.data() + row, ddc_.data() + row);
        }
      });
}

Motion IncrementalDepthImageWarp::motionAt(int k) const {
  return pFirst_ + double(k) * dp_ + (0.5 * double(k) * double(k - 1)) * ddp_;
}

namespace {

/// Frame k from the state (u = N_u / (f + c)), then the state stepped to frame k + 1.
[[gnu::always_inline]] inline void writeAndStep(int n, float f, float* __restrict nu,
                                                float* __restrict nv, float* __restrict c,
                                                const float* __restrict dnu,
                                                const float* __restrict dnv,
                                                const float* __restrict dc, float* __restrict u,
                                                float* __restrict v) {
  for (int i = 0; i < n; ++i) {
    const float C = f + c[i];
    const float r = valueOrNan(1.0f / C, positiveMask(C));  // behind the camera → NaN flow
    u[i] = nu[i] * r;
    v[i] = nv[i] * r;
    nu[i] += dnu[i];
    nv[i] += dnv[i];
    c[i] += dc[i];
  }
}

/// a += b for three arrays (the second difference under acceleration).
[[gnu::always_inline]] inline void addInto(int n, float* __restrict a0, float* __restrict a1,
                                           float* __restrict a2, const float* __restrict b0,
                                           const float* __restrict b1, const float* __restrict b2) {
  for (int i = 0; i < n; ++i) {
    a0[i] += b0[i];
    a1[i] += b1[i];
    a2[i] += b2[i];
  }
}

}  // namespace

void IncrementalDepthImageWarp::next(FlowField& out) {
  prepareFlowOutput(out, intrinsics_.width, intrinsics_.height);
  const float f = float(intrinsics_.fx);
  const int width = intrinsics_.width;
  const bool accelerated = accelerated_;
  forEachRowVectorized(
      intrinsics_.height, [&](int j) __attribute__((always_inline)) {
        const size_t row = size_t(j) * size_t(width);
        writeAndStep(width, f, nu_.data() + row, nv_.data() + row, c_.data() + row,
                     dnu_.data() + row, dnv_.data() + row, dc_.data() + row, out.u.data() + row,
                     out.v.data() + row);
        if (accelerated) {
          addInto(width, dnu_.data() + row, dnv_.data() + row, dc_.data() + row, ddnu_.data() + row,
                  ddnv_.data() + row, ddc_.data() + row);
        }
      });
  ++frame_;
}

}  // namespace warpcheck
