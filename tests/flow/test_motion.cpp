// Motion parameters and the SO(3)/SE(3) maps (docs/design.md §3): closed forms, an independent
// matrix-exponential series, and round trips at random angles, near 0 and near π.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {
namespace {

// Round trips of well-conditioned maps lose only a few ulps per matrix product.
constexpr double kRoundTripTol = 1e-12;
// Near π the axis comes from the symmetric part, whose rounding error (~eps) is amplified by
// at most 1/(1 − cos θ) ≤ 1 there; a few ulps of the π-sized vector.
constexpr double kNearPiTol = 1e-9;
// The 4x4 Taylor series with scaling and squaring is accurate to ~1e-14 for |ξ| ≤ 4.
constexpr double kSeriesTol = 1e-11;

double maxAbsDiff(const glm::dmat4& a, const glm::dmat4& b) {
  double worst = 0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) worst = std::max(worst, std::abs(a[c][r] - b[c][r]));
  return worst;
}
double maxAbsDiff(const glm::dmat3& a, const glm::dmat3& b) {
  return maxAbsDiff(glm::dmat4(a), glm::dmat4(b));
}
double maxAbsDiff(const glm::dvec3& a, const glm::dvec3& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

glm::dvec3 randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return glm::normalize(glm::dvec3(n(rng), n(rng), n(rng)));
}

/// Independent matrix exponential: scaling and squaring of a 30-term Taylor series.
glm::dmat4 seriesExp(const glm::dmat4& M) {
  int squarings = 0;
  glm::dmat4 scaled = M;
  while (maxAbsDiff(scaled, glm::dmat4(0.0)) > 0.25) {
    scaled = 0.5 * scaled;
    ++squarings;
  }
  glm::dmat4 sum(1.0), term(1.0);
  for (int k = 1; k <= 30; ++k) {
    term = term * scaled * (1.0 / k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

glm::dmat4 twistMatrix(const glm::dvec3& v, const glm::dvec3& w) {
  glm::dmat4 m(skew(w));
  m[3][3] = 0.0;
  m[3] = glm::dvec4(v, 0.0);
  return m;
}

TEST(Motion, ArithmeticAndAccessors) {
  const Motion a(std::array<double, 6>{1, 2, 3, 4, 5, 6});
  const Motion b = Motion::single(Motion::Tz, 10.0);
  const Motion s = a + b, d = a - b, m = 2.0 * a;
  EXPECT_EQ(s.tz(), 13.0);
  EXPECT_EQ(d.tz(), -7.0);
  EXPECT_EQ(m.wz(), 12.0);
  EXPECT_EQ((a * 0.5).wx(), 2.0);
  EXPECT_EQ(a.translation(), glm::dvec3(1, 2, 3));
  EXPECT_EQ(a.rotation(), glm::dvec3(4, 5, 6));
  EXPECT_EQ((-a)[Motion::Ty], -2.0);
  EXPECT_STREQ(motionParameterName(Motion::Wx), "Rx");
}

TEST(Motion, SkewIsCrossProduct) {
  const glm::dvec3 w(0.3, -1.2, 2.5), v(-0.7, 0.4, 1.1);
  EXPECT_LT(maxAbsDiff(skew(w) * v, glm::cross(w, v)), kRoundTripTol);
}

TEST(Motion, ExpSO3ClosedFormAboutZ) {
  // A rotation about +z by θ maps x to (cos θ, sin θ, 0).
  const double theta = 0.7;
  const glm::dmat3 R = expSO3({0, 0, theta});
  EXPECT_LT(maxAbsDiff(R * glm::dvec3(1, 0, 0), glm::dvec3(std::cos(theta), std::sin(theta), 0)),
            kRoundTripTol);
  EXPECT_LT(maxAbsDiff(R * glm::dvec3(0, 0, 1), glm::dvec3(0, 0, 1)), kRoundTripTol);
}

TEST(Motion, ExpSO3MatchesSeriesAndIsRotation) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 w = angle(rng) * randomUnit(rng);
    const glm::dmat3 R = expSO3(w);
    EXPECT_LT(maxAbsDiff(glm::dmat4(R), seriesExp(twistMatrix(glm::dvec3(0.0), w))), kSeriesTol);
    EXPECT_LT(maxAbsDiff(glm::transpose(R) * R, glm::dmat3(1.0)), kRoundTripTol);
    EXPECT_NEAR(glm::determinant(R), 1.0, kRoundTripTol);
  }
}

TEST(Motion, LogSO3RoundTripRandom) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> angle(0.0, std::numbers::pi - 1e-3);
  for (int i = 0; i < 500; ++i) {
    const glm::dvec3 w = angle(rng) * randomUnit(rng);
    EXPECT_LT(maxAbsDiff(logSO3(expSO3(w)), w), kRoundTripTol) << i;
  }
}

TEST(Motion, LogSO3NearZero) {
  std::mt19937_64 rng(3);
  EXPECT_EQ(logSO3(glm::dmat3(1.0)), glm::dvec3(0.0));
  for (double theta : {1e-15, 1e-12, 1e-9, 1e-6, 9.99e-4, 1e-3, 1.01e-3, 1e-2}) {
    const glm::dvec3 w = theta * randomUnit(rng);
    const glm::dvec3 back = logSO3(expSO3(w));
    // Relative to θ: tiny rotations keep their relative precision.
    EXPECT_LT(maxAbsDiff(back, w), 1e-9 * theta + 1e-16) << theta;
  }
}

TEST(Motion, LogSO3NearPi) {
  std::mt19937_64 rng(4);
  const double pi = std::numbers::pi;
  for (double gap : {1e-2, 1e-4, 1e-6, 1e-9, 1e-12}) {
    const glm::dvec3 w = (pi - gap) * randomUnit(rng);
    EXPECT_LT(maxAbsDiff(logSO3(expSO3(w)), w), kNearPiTol) << gap;
  }
  // Exactly π: w and −w are the same rotation; either is a correct answer.
  const glm::dvec3 w = pi * randomUnit(rng);
  const glm::dvec3 back = logSO3(expSO3(w));
  EXPECT_LT(std::min(maxAbsDiff(back, w), maxAbsDiff(back, -w)), kNearPiTol);
  EXPECT_LT(maxAbsDiff(expSO3(back), expSO3(w)), kNearPiTol);
  // Across the switch between the two branches (cos θ = −0.5, θ = 120°).
  for (double theta : {2 * pi / 3 - 1e-9, 2 * pi / 3, 2 * pi / 3 + 1e-9}) {
    const glm::dvec3 u = theta * randomUnit(rng);
    EXPECT_LT(maxAbsDiff(logSO3(expSO3(u)), u), kRoundTripTol) << theta;
  }
}

TEST(Motion, ExpSE3ClosedFormScrew) {
  // Body velocity v = x̂ while turning about ẑ by θ: the origin moves along the arc
  // (sin θ/θ, (1 − cos θ)/θ, 0) (∫ R(s) v ds).
  const double theta = 1.1;
  const glm::dmat4 m = expSE3({1, 0, 0}, {0, 0, theta});
  EXPECT_LT(maxAbsDiff(glm::dvec3(m[3]),
                       glm::dvec3(std::sin(theta) / theta, (1 - std::cos(theta)) / theta, 0)),
            kRoundTripTol);
  EXPECT_EQ(m[3][3], 1.0);
}

TEST(Motion, ExpSE3MatchesSeries) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(0.0, 3.0), speed(-2.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 w = angle(rng) * randomUnit(rng);
    const glm::dvec3 v(speed(rng), speed(rng), speed(rng));
    EXPECT_LT(maxAbsDiff(expSE3(v, w), seriesExp(twistMatrix(v, w))), kSeriesTol) << i;
  }
  // Near zero rotation the series branch of V must agree too.
  for (double theta : {0.0, 1e-8, 1e-4, 0.0999, 0.1, 0.1001}) {
    const glm::dvec3 w = theta * randomUnit(rng), v(0.3, -1.5, 2.0);
    EXPECT_LT(maxAbsDiff(expSE3(v, w), seriesExp(twistMatrix(v, w))), kSeriesTol) << theta;
  }
}

TEST(Motion, SE3RoundTrips) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> speed(-50.0, 50.0);
  const double pi = std::numbers::pi;
  std::uniform_real_distribution<double> angle(0.0, pi - 1e-3);
  auto check = [&](double theta, double tol) {
    const glm::dvec3 w = theta * randomUnit(rng);
    const glm::dvec3 v(speed(rng), speed(rng), speed(rng));
    const Twist back = logSE3(expSE3(v, w));
    EXPECT_LT(maxAbsDiff(back.w, w), tol) << theta;
    EXPECT_LT(maxAbsDiff(back.v, v), tol * 50) << theta;  // v is up to 50 m
  };
  for (int i = 0; i < 300; ++i) check(angle(rng), kRoundTripTol);
  for (double theta : {0.0, 1e-12, 1e-6, 1e-3, 0.0999, 0.1, 0.1001}) check(theta, kRoundTripTol);
  for (double gap : {1e-3, 1e-6, 1e-9}) check(pi - gap, kNearPiTol);
}

TEST(Motion, TargetFromBaseMapsStaticPoints) {
  const glm::dmat4 base = poseFromHeadingPitchRoll({3000, 3000, 250}, 30, -8, 2);
  const glm::dmat4 target = poseFromHeadingPitchRoll({3010, 2995, 251}, 33, -7, -1);
  const glm::dmat4 G = targetFromBase(base, target);
  const glm::dvec4 world(3100, 3150, 180, 1);
  const glm::dvec4 pb = glm::inverse(base) * world, pk = glm::inverse(target) * world;
  const glm::dvec3 mapped = glm::dvec3(G * pb);
  EXPECT_LT(maxAbsDiff(mapped, glm::dvec3(pk)), 1e-9);  // metres at ~200 m range

  const Motion p = motionFromTransform(G);
  EXPECT_EQ(p.translation(), glm::dvec3(G[3]));
  // P_k = R P_b + t with R = exp(Ω), T = t.
  const glm::dvec3 viaMotion = expSO3(p.rotation()) * glm::dvec3(pb) + p.translation();
  EXPECT_LT(maxAbsDiff(viaMotion, glm::dvec3(pk)), 1e-9);
  EXPECT_LT(maxAbsDiff(transformFromMotion(p), G), kRoundTripTol * 100);
}

TEST(Motion, ForwardFlightGivesNegativeTz) {
  // The camera moves 2 m along its own +z (forward): static points come 2 m closer.
  const glm::dmat4 base = poseFromHeadingPitchRoll({0, 0, 100}, 45, -10, 0);
  glm::dmat4 forward(1.0);
  forward[3] = glm::dvec4(0, 0, 2, 1);
  const Motion p = motionFromTransform(targetFromBase(base, base * forward));
  EXPECT_NEAR(p.tz(), -2.0, kRoundTripTol * 100);
  EXPECT_NEAR(p.tx(), 0.0, kRoundTripTol * 100);
  EXPECT_NEAR(glm::length(p.rotation()), 0.0, kRoundTripTol);
  // Ego yaw to the right (about camera +y) appears as point rotation Ωy < 0.
  const Motion q = motionFromTransform(targetFromBase(base, base * expSE3({0, 0, 0}, {0, 0.01, 0})));
  EXPECT_NEAR(q.wy(), -0.01, kRoundTripTol);
}

TEST(Motion, RigidInverse) {
  const glm::dmat4 m = expSE3({1, -2, 3}, {0.4, 0.5, -0.6});
  EXPECT_LT(maxAbsDiff(rigidInverse(m) * m, glm::dmat4(1.0)), kRoundTripTol);
}

}  // namespace
}  // namespace warpcheck
