#include <warpcheck/validate/experiment/refresh_predictor.h>

#include <cmath>

#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/linearized_flow.h>

namespace warpcheck {

namespace {

/// ∂(A, B, C)/∂p: A, B, C of paper eq. 4 are affine in p = (Tx, Ty, Tz, Ωx, Ωy, Ωz).
struct AffineRows {
  std::array<double, 6> a, b, c;
};

AffineRows affineRows(double x, double y, double Z, double f) {
  const double fz = std::isinf(Z) ? 0.0 : f / Z;  // translation terms vanish for sky
  return {{fz, 0, 0, 0, f, -y}, {0, fz, 0, -f, 0, x}, {0, 0, fz, y, -x, 0}};
}

double dot6(const std::array<double, 6>& a, const Motion& p) {
  double s = 0;
  for (int i = 0; i < 6; ++i) s += a[size_t(i)] * p[i];
  return s;
}

}  // namespace

RefreshPredictor::RefreshPredictor(const Intrinsics& intr, std::span<const float> depth,
                                   const Motion& p0, int stride)
    : f_(intr.fx), p0_(p0) {
  for (int j = stride / 2; j < intr.height; j += stride) {
    for (int i = stride / 2; i < intr.width; i += stride) {
      const double Z = depth[size_t(j) * size_t(intr.width) + size_t(i)];
      if (!(Z > 0) || std::isinf(Z)) continue;  // the `all` set: finite depth only
      const double x = i + 0.5 - intr.cx, y = j + 0.5 - intr.cy;
      const glm::dvec2 w0 = depthImageWarpPoint(x, y, Z, f_, p0);
      const std::array<double, 12> J = scaleFactors(x, y, Z, f_, p0);
      if (!std::isfinite(w0.x) || !std::isfinite(J[0])) continue;  // behind at p0
      points_.push_back({x, y, Z, w0.x, w0.y, J});
      const AffineRows r = affineRows(x, y, Z, f_);
      const double A = dot6(r.a, p0) + x, B = dot6(r.b, p0) + y, C = dot6(r.c, p0) + f_;
      for (size_t jj = 0; jj < 6; ++jj) {
        for (size_t kk = 0; kk < 6; ++kk) {
          const double cc = 2.0 * r.c[jj] * r.c[kk] / (C * C * C);
          const double hx = f_ * (A * cc - (r.a[jj] * r.c[kk] + r.a[kk] * r.c[jj]) / (C * C));
          const double hy = f_ * (B * cc - (r.b[jj] * r.c[kk] + r.b[kk] * r.c[jj]) / (C * C));
          meanAbsHessianX_[jj * 6 + kk] += std::abs(hx);
          meanAbsHessianY_[jj * 6 + kk] += std::abs(hy);
        }
      }
    }
  }
  if (!points_.empty()) {
    for (size_t n = 0; n < 36; ++n) {
      meanAbsHessianX_[n] /= double(points_.size());
      meanAbsHessianY_[n] /= double(points_.size());
    }
  }
}

double RefreshPredictor::smallRotationTerm(const Motion& p) const {
  if (points_.empty()) return 0;
  const glm::dvec3 w = p.rotation();
  const glm::dmat3 half = 0.5 * skew(w) * skew(w);
  double sum = 0;
  for (const SamplePoint& s : points_) {
    const glm::dvec3 d = half * glm::dvec3(s.x / f_, s.y / f_, 1.0);
    sum += std::hypot(f_ * (d.x - s.x / f_ * d.z), f_ * (d.y - s.y / f_ * d.z));
  }
  return sum / double(points_.size());
}

ErrorPrediction RefreshPredictor::sample(const Motion& p) const {
  ErrorPrediction e;
  if (points_.empty()) return e;
  const Motion d = p - p0_;
  double sum = 0;
  for (const SamplePoint& s : points_) {
    const glm::dvec2 di = depthImageWarpPoint(s.x, s.y, s.Z, f_, p);
    double lx = s.warpedX0, ly = s.warpedY0;
    for (int n = 0; n < 6; ++n) {
      lx += s.J[size_t(n)] * d[n];
      ly += s.J[size_t(6 + n)] * d[n];
    }
    // A point behind the camera at p counts as an unbounded error: force a refresh.
    sum += std::isfinite(di.x) ? std::hypot(di.x - lx, di.y - ly) : 1e9;
  }
  e.linearizationPx = sum / double(points_.size());
  e.smallRotationPx = smallRotationTerm(p);
  return e;
}

ErrorPrediction RefreshPredictor::bound(const Motion& p) const {
  ErrorPrediction e;
  const Motion d = p - p0_;
  double q = 0;
  for (size_t j = 0; j < 6; ++j) {
    for (size_t k = 0; k < 6; ++k) {
      q += std::abs(d[int(j)]) * std::abs(d[int(k)]) *
           (meanAbsHessianX_[j * 6 + k] + meanAbsHessianY_[j * 6 + k]);
    }
  }
  e.linearizationPx = 0.5 * q;  // |EPE| ≤ |ex| + |ey|
  e.smallRotationPx = smallRotationTerm(p);
  return e;
}

}  // namespace warpcheck
