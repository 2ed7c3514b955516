#pragma once
/// Internal (not installed): one row of the linearized flow's evaluation, shared by
/// linearized_flow.cpp and the metrics that evaluate it on the fly (validate/metrics/metrics.cpp), so
/// both compute the same floats. Inline for the per-ISA row loops of vector_rows.h.
#include <cstddef>

#include <warpcheck/flow/linearized_flow.h>

namespace warpcheck::detail {

/// u = base_u + J_x·m and v = base_v + J_y·m for one row, float (10 mul + 10 add per pixel).
/// `baseU`/`baseV` may be the OP arrays (general evaluation) or zero (increments).
[[gnu::always_inline]] inline void evaluateRow(const LinearizedFlow& lf, size_t row, int width,
                                               const float* m, const float* __restrict baseU,
                                               const float* __restrict baseV, float* __restrict u,
                                               float* __restrict v) {
  const float* __restrict xTx = lf.dxTx.data() + row;
  const float* __restrict xTz = lf.dxTz.data() + row;
  const float* __restrict xWx = lf.dxWx.data() + row;
  const float* __restrict xWy = lf.dxWy.data() + row;
  const float* __restrict xWz = lf.dxWz.data() + row;
  const float* __restrict yTy = lf.dyTy.data() + row;
  const float* __restrict yTz = lf.dyTz.data() + row;
  const float* __restrict yWx = lf.dyWx.data() + row;
  const float* __restrict yWy = lf.dyWy.data() + row;
  const float* __restrict yWz = lf.dyWz.data() + row;
  const float tx = m[0], ty = m[1], tz = m[2], wx = m[3], wy = m[4], wz = m[5];
  if (baseU) {
    for (int i = 0; i < width; ++i) {
      u[i] = baseU[i] + xTx[i] * tx + xTz[i] * tz + xWx[i] * wx + xWy[i] * wy + xWz[i] * wz;
      v[i] = baseV[i] + yTy[i] * ty + yTz[i] * tz + yWx[i] * wx + yWy[i] * wy + yWz[i] * wz;
    }
  } else {
    for (int i = 0; i < width; ++i) {
      u[i] = xTx[i] * tx + xTz[i] * tz + xWx[i] * wx + xWy[i] * wy + xWz[i] * wz;
      v[i] = yTy[i] * ty + yTz[i] * tz + yWx[i] * wx + yWy[i] * wy + yWz[i] * wz;
    }
  }
}

/// The motion as the six floats evaluateRow multiplies by.
inline void toFloat(const Motion& m, float* out) {
  for (size_t k = 0; k < 6; ++k) out[k] = float(m.p[k]);
}

}  // namespace warpcheck::detail
