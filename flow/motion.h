#pragma once
/// Rigid motion between two camera frames and the SE(3)/SO(3) maps behind it (docs/design.md §3).
///
/// Convention (read this before using any flow model):
/// - `targetFromBase(pose_b, pose_k) = inverse(pose_k) · pose_b` maps a static point from
///   camera-b to camera-k coordinates: P_k = R P_b + t.
/// - The paper's motion parameters are this *point* motion, p = (Tx, Ty, Tz, Ωx, Ωy, Ωz) with
///   T = t and Ω = log(R) (rotation vector, radians), in the base camera's OpenCV axes
///   (x right, y down, z forward).
/// - Camera paths are given as the camera's *ego-motion* (body-frame velocities). The point
///   motion is its inverse: flying forward (ego tz > 0) gives Tz < 0; to first order each
///   ego-motion DOF maps to the point-motion parameter of the same axis with the opposite sign.
#include <glm/glm.hpp>

#include <array>

namespace warpcheck {

/// The six point-motion parameters of docs/design.md §3, in the order (Tx, Ty, Tz, Ωx, Ωy, Ωz):
/// metres and radians, for the motion from a base frame to a target frame.
struct Motion {
  std::array<double, 6> p{0, 0, 0, 0, 0, 0};

  /// Indices into `p` (docs/design.md §3 order).
  enum Index : int { Tx = 0, Ty = 1, Tz = 2, Wx = 3, Wy = 4, Wz = 5 };

  Motion() = default;
  explicit Motion(const std::array<double, 6>& values) : p(values) {}
  Motion(const glm::dvec3& translation, const glm::dvec3& rotation)
      : p{translation.x, translation.y, translation.z, rotation.x, rotation.y, rotation.z} {}
  /// A motion along one parameter only (e.g. `Motion::single(Motion::Tz, -1.5)`).
  static Motion single(int index, double value) {
    Motion m;
    m.p[size_t(index)] = value;
    return m;
  }

  double& operator[](int i) { return p[size_t(i)]; }
  double operator[](int i) const { return p[size_t(i)]; }
  double tx() const { return p[0]; }
  double ty() const { return p[1]; }
  double tz() const { return p[2]; }
  double wx() const { return p[3]; }
  double wy() const { return p[4]; }
  double wz() const { return p[5]; }
  /// T = t of P_k = R P_b + t, metres.
  glm::dvec3 translation() const { return {p[0], p[1], p[2]}; }
  /// Ω = log(R), rotation vector in radians.
  glm::dvec3 rotation() const { return {p[3], p[4], p[5]}; }

  Motion& operator+=(const Motion& o) {
    for (size_t i = 0; i < 6; ++i) p[i] += o.p[i];
    return *this;
  }
  Motion& operator-=(const Motion& o) {
    for (size_t i = 0; i < 6; ++i) p[i] -= o.p[i];
    return *this;
  }
  Motion& operator*=(double s) {
    for (double& v : p) v *= s;
    return *this;
  }
  friend Motion operator+(Motion a, const Motion& b) { return a += b; }
  friend Motion operator-(Motion a, const Motion& b) { return a -= b; }
  friend Motion operator-(Motion a) { return a *= -1.0; }
  friend Motion operator*(Motion a, double s) { return a *= s; }
  friend Motion operator*(double s, Motion a) { return a *= s; }
  friend bool operator==(const Motion&, const Motion&) = default;
};

/// Names of the six parameters in docs/design.md §3 order: "Tx", "Ty", "Tz", "Rx", "Ry", "Rz"
/// (the paper's table labels; Rx is Ωx).
const char* motionParameterName(int index);

/// Skew-symmetric matrix [w]x with [w]x v = w × v.
glm::dmat3 skew(const glm::dvec3& w);

/// Rodrigues' formula R = exp([w]x); Taylor series near |w| = 0, so exact to rounding for any w.
glm::dmat3 expSO3(const glm::dvec3& w);

/// Rotation vector w with exp([w]x) = R and |w| in [0, π]. Robust near 0 (Taylor) and near π
/// (axis from the symmetric part of R, sign from the antisymmetric part). R must be a rotation
/// (orthonormal to ~1e-9); the result for |w| = π is either of the two equivalent vectors.
glm::dvec3 logSO3(const glm::dmat3& R);

/// A twist (v, w) of se(3): linear part v (metres) and angular part w (radians), in the
/// frame on whose right the exponential is multiplied.
struct Twist {
  glm::dvec3 v{0.0}, w{0.0};
};

/// exp of the twist [[w]x, v; 0, 0]: [[R, V v], [0, 1]] with R = exp([w]x) and
/// V = I + (1 − cos θ)/θ² [w]x + (θ − sin θ)/θ³ [w]x² (θ = |w|; series near 0).
glm::dmat4 expSE3(const glm::dvec3& v, const glm::dvec3& w);
inline glm::dmat4 expSE3(const Twist& twist) { return expSE3(twist.v, twist.w); }

/// Inverse of expSE3 for a rigid 4x4 matrix (rotation angle in [0, π]).
Twist logSE3(const glm::dmat4& transform);

/// Inverse of a rigid transform [R t; 0 1] as [Rᵀ −Rᵀt; 0 1] (exact structure, no general
/// 4x4 inversion).
glm::dmat4 rigidInverse(const glm::dmat4& transform);

/// G = inverse(worldFromTarget) · worldFromBase: maps camera-b points to camera-k points,
/// P_k = R P_b + t (docs/design.md §3).
glm::dmat4 targetFromBase(const glm::dmat4& worldFromBase, const glm::dmat4& worldFromTarget);

/// The paper's motion parameters of a relative transform: T = t, Ω = logSO3(R) (not the SE(3)
/// log: the depth-image warp applies the translation after the rotation, paper eq. 1).
Motion motionFromTransform(const glm::dmat4& targetFromBase);

/// Inverse of motionFromTransform: [[expSO3(Ω), T], [0, 1]].
glm::dmat4 transformFromMotion(const Motion& motion);

}  // namespace warpcheck
