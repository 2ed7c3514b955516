#include <warpcheck/flow/linearized_flow.h>

#include <cmath>
#include <limits>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/linearized_rows.h>
#include <warpcheck/flow/vector_rows.h>

namespace warpcheck {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

/// The Jacobian of docs/design.md §3 plus the flow at p0 (x'(p0) − x, y'(p0) − y), in double.
struct PixelLinearization {
  std::array<double, 12> J;
  double u0, v0;
};

inline PixelLinearization linearizePixel(double x, double y, double Z, double f, const Motion& p0) {
  PixelLinearization r;
  if (!(Z > 0)) {
    r.J.fill(kNan);
    r.u0 = r.v0 = kNan;
    return r;
  }
  const double q = f / Z;  // = f/Z, 0 for sky: every translation factor vanishes
  const detail::WarpTerms<double> t = detail::warpTerms(x, y, q, f, p0.p.data());
  const double A = x + t.a, B = y + t.b, C = f + t.c;
  if (!(C > 0)) {
    r.J.fill(kNan);
    r.u0 = r.v0 = kNan;
    return r;
  }
  const double iC = 1.0 / C, iC2 = iC * iC, ff = f * f;
  // f q / C = f²/(Z C). Row x' then row y', columns Tx, Ty, Tz, Ωx, Ωy, Ωz (docs/design.md §3).
  r.J = {f * q * iC,      0.0,       -f * q * A * iC2, -f * A * y * iC2, ff * iC + f * A * x * iC2,
         -f * y * iC,     0.0,       f * q * iC,       -f * q * B * iC2, -ff * iC - f * B * y * iC2,
         f * B * x * iC2, f * x * iC};
  // Flow at p0 in the cancellation-free form u = N_u / C (depth_image_warp.h).
  r.u0 = t.nu * iC;
  r.v0 = t.nv * iC;
  return r;
}

}  // namespace

std::array<double, 12> scaleFactors(double x, double y, double Z, double f, const Motion& p0) {
  return linearizePixel(x, y, Z, f, p0).J;
}

namespace {

struct LinearizeConstants {
  float p[6];
  float f;
};

/// One row of linearize(): float and branch-free so it vectorises — the setup is part of the
/// linearized flow's cost at every refresh (docs/design.md §4 gain). Same formulas as
/// linearizePixel (double). The outputs are parameters, not locals: GCC honours `__restrict`
/// reliably only on parameters, and without it needs more alias checks than it will emit.
[[gnu::always_inline]] inline void linearizeRow(
    int width, float y, const LinearizeConstants& k, const float* __restrict z,
    const float* __restrict xc, float* __restrict opx, float* __restrict opy, float* __restrict xTx,
    float* __restrict xTz, float* __restrict xWx, float* __restrict xWy, float* __restrict xWz,
    float* __restrict yTy, float* __restrict yTz, float* __restrict yWx, float* __restrict yWy,
    float* __restrict yWz) {
  const float f = k.f, ff = f * f;
  const float p[6] = {k.p[0], k.p[1], k.p[2], k.p[3], k.p[4], k.p[5]};
  for (int i = 0; i < width; ++i) {
    const float x = xc[i];
    const float q = f / z[i];  // f/Z, 0 for sky: every translation factor vanishes
    const detail::WarpTerms<float> t = detail::warpTerms(x, y, q, f, p);
    const float A = x + t.a, B = y + t.b, C = f + t.c;
    const float iC = 1.0f / C, iC2 = iC * iC;
    const float fqC = f * q * iC, fAC2 = f * A * iC2, fBC2 = f * B * iC2, ffC = ff * iC;
    // docs/design.md §3 table; OP = x'(p0) − J p0 in flow form (x'(p0) − x = N_u / C).
    const float jxTx = fqC, jxTz = -q * fAC2, jxWx = -y * fAC2, jxWy = ffC + x * fAC2,
                jxWz = -f * y * iC;
    const float jyTy = fqC, jyTz = -q * fBC2, jyWx = -ffC - y * fBC2, jyWy = x * fBC2,
                jyWz = f * x * iC;
    const float ox =
        t.nu * iC - (jxTx * p[0] + jxTz * p[2] + jxWx * p[3] + jxWy * p[4] + jxWz * p[5]);
    const float oy =
        t.nv * iC - (jyTy * p[1] + jyTz * p[2] + jyWx * p[3] + jyWy * p[4] + jyWz * p[5]);
    const int32_t valid = detail::positiveMask(z[i]) & detail::positiveMask(C);
    opx[i] = detail::valueOrNan(ox, valid);
    opy[i] = detail::valueOrNan(oy, valid);
    xTx[i] = detail::valueOrNan(jxTx, valid);
    xTz[i] = detail::valueOrNan(jxTz, valid);
    xWx[i] = detail::valueOrNan(jxWx, valid);
    xWy[i] = detail::valueOrNan(jxWy, valid);
    xWz[i] = detail::valueOrNan(jxWz, valid);
    yTy[i] = detail::valueOrNan(jyTy, valid);
    yTz[i] = detail::valueOrNan(jyTz, valid);
    yWx[i] = detail::valueOrNan(jyWx, valid);
    yWy[i] = detail::valueOrNan(jyWy, valid);
    yWz[i] = detail::valueOrNan(jyWz, valid);
  }
}

}  // namespace

LinearizedFlow linearize(const Intrinsics& in, std::span<const float> depth, const Motion& p0) {
  LinearizedFlow lf;
  linearize(in, depth, p0, lf);
  return lf;
}

void linearize(const Intrinsics& in, std::span<const float> depth, const Motion& p0,
               LinearizedFlow& lf) {
  checkFlowModelInputs(in, depth.size());
  lf.intrinsics = in;
  lf.p0 = p0;
  const size_t n = size_t(in.pixelCount());
  for (auto* a : {&lf.opx, &lf.opy, &lf.dxTx, &lf.dxTz, &lf.dxWx, &lf.dxWy, &lf.dxWz, &lf.dyTy,
                  &lf.dyTz, &lf.dyWx, &lf.dyWy, &lf.dyWz}) {
    a->resize(n);  // no-op when reused at the same size: every value is overwritten below
  }
  std::vector<float> xs(size_t(in.width));
  for (int i = 0; i < in.width; ++i) xs[size_t(i)] = float(i + 0.5 - in.cx);
  LinearizeConstants k;
  for (size_t d = 0; d < 6; ++d) k.p[d] = float(p0.p[d]);
  k.f = float(in.fx);
  const int width = in.width;
  forEachRowVectorized(
      in.height, [&](int j) __attribute__((always_inline)) {
        const size_t row = size_t(j) * size_t(width);
        linearizeRow(width, float(j + 0.5 - in.cy), k, depth.data() + row, xs.data(),
                     lf.opx.data() + row, lf.opy.data() + row, lf.dxTx.data() + row,
                     lf.dxTz.data() + row, lf.dxWx.data() + row, lf.dxWy.data() + row,
                     lf.dxWz.data() + row, lf.dyTy.data() + row, lf.dyTz.data() + row,
                     lf.dyWx.data() + row, lf.dyWy.data() + row, lf.dyWz.data() + row);
      });
}

using detail::evaluateRow;
using detail::toFloat;

void evaluate(const LinearizedFlow& lf, const Motion& p, FlowField& out) {
  prepareFlowOutput(out, lf.intrinsics.width, lf.intrinsics.height);
  float m[6];
  toFloat(p, m);
  const int width = lf.intrinsics.width;
  forEachRowVectorized(
      lf.intrinsics.height, [&](int j) __attribute__((always_inline)) {
        const size_t row = size_t(j) * size_t(width);
        evaluateRow(lf, row, width, m, lf.opx.data() + row, lf.opy.data() + row, out.u.data() + row,
                    out.v.data() + row);
      });
}

IncrementalLinearizedFlow::IncrementalLinearizedFlow(const LinearizedFlow& lf, const Motion& pFirst,
                                                     const Motion& dp, const Motion& ddp) {
  reset(lf, pFirst, dp, ddp);
}

void IncrementalLinearizedFlow::reset(const LinearizedFlow& lf, const Motion& pFirst,
                                      const Motion& dp, const Motion& ddp) {
  width_ = lf.intrinsics.width;
  height_ = lf.intrinsics.height;
  pFirst_ = pFirst, dp_ = dp, ddp_ = ddp;
  accelerated_ = ddp != Motion();
  frame_ = 0;
  const size_t n = lf.pixelCount();
  u_.resize(n), v_.resize(n), du_.resize(n), dv_.resize(n);
  if (accelerated_) ddu_.resize(n), ddv_.resize(n);
  float first[6], step[6], accel[6];
  toFloat(pFirst, first);
  toFloat(dp, step);
  toFloat(ddp, accel);
  forEachRowVectorized(
      height_, [&](int j) __attribute__((always_inline)) {
        const size_t row = size_t(j) * size_t(width_);
        evaluateRow(lf, row, width_, first, lf.opx.data() + row, lf.opy.data() + row,
                    u_.data() + row, v_.data() + row);
        evaluateRow(lf, row, width_, step, nullptr, nullptr, du_.data() + row, dv_.data() + row);
        if (accelerated_) {
          evaluateRow(lf, row, width_, accel, nullptr, nullptr, ddu_.data() + row,
                      ddv_.data() + row);
        }
      });
}

Motion IncrementalLinearizedFlow::motionAt(int k) const {
  return pFirst_ + double(k) * dp_ + (0.5 * double(k) * double(k - 1)) * ddp_;
}

namespace {

/// Output frame k, then x̃_{k+1} = x̃_k + J Δp_k: two adds per pixel.
[[gnu::always_inline]] inline void copyAndStep(int n, float* __restrict u, float* __restrict v,
                                               const float* __restrict du,
                                               const float* __restrict dv, float* __restrict ou,
                                               float* __restrict ov) {
  for (int i = 0; i < n; ++i) {
    ou[i] = u[i];
    ov[i] = v[i];
    u[i] += du[i];
    v[i] += dv[i];
  }
}

/// Δx̃_{k+1} = Δx̃_k + J ddp (constant second difference).
[[gnu::always_inline]] inline void addInto(int n, float* __restrict a0, float* __restrict a1,
                                           const float* __restrict b0, const float* __restrict b1) {
  for (int i = 0; i < n; ++i) {
    a0[i] += b0[i];
    a1[i] += b1[i];
  }
}

}  // namespace

void IncrementalLinearizedFlow::next(FlowField& out) {
  prepareFlowOutput(out, width_, height_);
  const int width = width_;
  const bool accelerated = accelerated_;
  forEachRowVectorized(
      height_, [&](int j) __attribute__((always_inline)) {
        const size_t row = size_t(j) * size_t(width);
        copyAndStep(width, u_.data() + row, v_.data() + row, du_.data() + row, dv_.data() + row,
                    out.u.data() + row, out.v.data() + row);
        if (accelerated) {
          addInto(width, du_.data() + row, dv_.data() + row, ddu_.data() + row, ddv_.data() + row);
        }
      });
  ++frame_;
}

}  // namespace warpcheck
