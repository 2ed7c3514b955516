#include <warpcheck/flow/motion.h>

#include <algorithm>
#include <cmath>

namespace warpcheck {

namespace {

// Below these angles the closed forms lose digits to cancellation ((θ − sin θ)/θ³ and
// 1 − (θ/2)cot(θ/2)) or divide by ~0, so their Taylor series are used instead. Series are
// truncated where the next term is below 1e-15 relative at the threshold.
constexpr double kSeriesAngleSO3 = 1e-3;  // sin θ/θ, (1 − cos θ)/θ²: next term θ⁶/5040
constexpr double kSeriesAngleV = 0.1;     // (θ − sin θ)/θ³, d(θ) of V⁻¹: next term ~θ⁸/4e7
// logSO3 switches to the symmetric-part axis extraction when cos θ < this (θ > 120°): there
// sin θ is small and the antisymmetric part alone fixes the axis poorly; 1 − cos θ ≥ 1.5 keeps
// the symmetric extraction well conditioned.
constexpr double kNearPiCos = -0.5;

/// sin θ/θ and (1 − cos θ)/θ² of Rodrigues' formula.
void rodriguesCoefficients(double theta, double& a, double& b) {
  const double t2 = theta * theta;
  if (theta < kSeriesAngleSO3) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    const double s = std::sin(0.5 * theta);
    b = 2.0 * s * s / t2;  // = (1 − cos θ)/θ² without the cancellation of 1 − cos θ
  }
}

/// (θ − sin θ)/θ³, the W² coefficient of V.
double vCoefficient(double theta) {
  const double t2 = theta * theta;
  if (theta < kSeriesAngleV) {
    return 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0;
  }
  return (theta - std::sin(theta)) / (t2 * theta);
}

/// (1 − (θ/2) cot(θ/2))/θ², the W² coefficient of V⁻¹ = I − W/2 + d W².
double vInverseCoefficient(double theta) {
  const double t2 = theta * theta;
  if (theta < kSeriesAngleV) {
    return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0;
  }
  const double half = 0.5 * theta;
  return (1.0 - half * std::cos(half) / std::sin(half)) / t2;
}

/// vee(R − Rᵀ) = 2 sin θ n. glm is column-major: R_ij = R[j][i].
glm::dvec3 antisymmetricVee(const glm::dmat3& R) {
  return {R[1][2] - R[2][1], R[2][0] - R[0][2], R[0][1] - R[1][0]};
}

}  // namespace

const char* motionParameterName(int index) {
  static constexpr const char* kNames[6] = {"Tx", "Ty", "Tz", "Rx", "Ry", "Rz"};
  return (index >= 0 && index < 6) ? kNames[index] : "?";
}

glm::dmat3 skew(const glm::dvec3& w) {
  // Columns of [[0, −w3, w2], [w3, 0, −w1], [−w2, w1, 0]].
  return glm::dmat3(glm::dvec3(0.0, w.z, -w.y), glm::dvec3(-w.z, 0.0, w.x),
                    glm::dvec3(w.y, -w.x, 0.0));
}

glm::dmat3 expSO3(const glm::dvec3& w) {
  const double theta = std::sqrt(glm::dot(w, w));
  double a, b;
  rodriguesCoefficients(theta, a, b);
  const glm::dmat3 W = skew(w);
  return glm::dmat3(1.0) + a * W + b * (W * W);
}

glm::dvec3 logSO3(const glm::dmat3& R) {
  const double c = std::clamp(0.5 * (R[0][0] + R[1][1] + R[2][2] - 1.0), -1.0, 1.0);
  const glm::dvec3 vee = antisymmetricVee(R);
  const double s = 0.5 * std::sqrt(glm::dot(vee, vee));
  const double theta = std::atan2(s, c);
  if (c > kNearPiCos) {
    // w = θ/(2 sin θ) · vee; θ/sin θ → 1 + θ²/6 near 0 (exactly 0 for R = I).
    const double ratio = theta < kSeriesAngleSO3 ? 1.0 + theta * theta / 6.0 : theta / s;
    return 0.5 * ratio * vee;
  }
  // Near π: (R + Rᵀ)/2 − cos θ I = (1 − cos θ) n nᵀ. Take the column with the largest
  // diagonal entry (≥ (1 − c)/3) and fix the sign of n by vee = 2 sin θ n.
  const double oneMinusC = 1.0 - c;
  glm::dmat3 B = 0.5 * (R + glm::transpose(R));
  for (int i = 0; i < 3; ++i) B[i][i] -= c;
  int k = 0;
  for (int i = 1; i < 3; ++i) {
    if (B[i][i] > B[k][k]) k = i;
  }
  const double nk = std::sqrt(std::max(B[k][k], 0.0) / oneMinusC);
  glm::dvec3 n = B[k] / (oneMinusC * nk);  // column k of B is (1 − c) n_k n
  n = glm::normalize(n);
  if (glm::dot(n, vee) < 0.0) n = -n;
  return theta * n;
}

glm::dmat4 expSE3(const glm::dvec3& v, const glm::dvec3& w) {
  const double theta = std::sqrt(glm::dot(w, w));
  double a, b;
  rodriguesCoefficients(theta, a, b);
  const glm::dmat3 W = skew(w);
  const glm::dmat3 W2 = W * W;
  const glm::dmat3 R = glm::dmat3(1.0) + a * W + b * W2;
  const glm::dmat3 V = glm::dmat3(1.0) + b * W + vCoefficient(theta) * W2;
  glm::dmat4 m(R);
  m[3] = glm::dvec4(V * v, 1.0);
  return m;
}

Twist logSE3(const glm::dmat4& transform) {
  const glm::dmat3 R(transform);
  const glm::dvec3 w = logSO3(R);
  const double theta = std::sqrt(glm::dot(w, w));
  const glm::dmat3 W = skew(w);
  const glm::dmat3 Vinv = glm::dmat3(1.0) - 0.5 * W + vInverseCoefficient(theta) * (W * W);
  return Twist{Vinv * glm::dvec3(transform[3]), w};
}

glm::dmat4 rigidInverse(const glm::dmat4& transform) {
  const glm::dmat3 Rt = glm::transpose(glm::dmat3(transform));
  glm::dmat4 m(Rt);
  m[3] = glm::dvec4(-(Rt * glm::dvec3(transform[3])), 1.0);
  return m;
}

glm::dmat4 targetFromBase(const glm::dmat4& worldFromBase, const glm::dmat4& worldFromTarget) {
  return rigidInverse(worldFromTarget) * worldFromBase;
}

Motion motionFromTransform(const glm::dmat4& targetFromBaseTransform) {
  return Motion(glm::dvec3(targetFromBaseTransform[3]),
                logSO3(glm::dmat3(targetFromBaseTransform)));
}

glm::dmat4 transformFromMotion(const Motion& motion) {
  glm::dmat4 m(expSO3(motion.rotation()));
  m[3] = glm::dvec4(motion.translation(), 1.0);
  return m;
}

}  // namespace warpcheck
