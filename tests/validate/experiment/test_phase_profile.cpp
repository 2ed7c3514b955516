// PhaseProfile: seconds and calls summed per phase name, in first-run order.
#include <gtest/gtest.h>
#include <warpcheck/validate/experiment/phase_profile.h>

namespace warpcheck {
namespace {

TEST(PhaseProfile, SumsSecondsAndCallsPerPhaseInFirstRunOrder) {
  PhaseProfile p;
  p.add("render", 0.25);
  p.add("metrics", 0.5);
  p.add("render", 0.125);
  ASSERT_EQ(p.phases().size(), 2u);
  EXPECT_EQ(p.phases()[0].name, "render");
  EXPECT_DOUBLE_EQ(p.phases()[0].seconds, 0.375);
  EXPECT_EQ(p.phases()[0].calls, 2);
  EXPECT_EQ(p.phases()[1].calls, 1);
  EXPECT_DOUBLE_EQ(p.totalSeconds(), 0.875);
}

TEST(PhaseProfile, MergeKeepsTheOtherProfilesCalls) {
  PhaseProfile a, b;
  a.add("x", 1.0);
  b.add("x", 2.0);
  b.add("x", 3.0);
  b.add("y", 4.0);
  a.merge(b);
  ASSERT_EQ(a.phases().size(), 2u);
  EXPECT_DOUBLE_EQ(a.phases()[0].seconds, 6.0);
  EXPECT_EQ(a.phases()[0].calls, 3);
  EXPECT_EQ(a.phases()[1].name, "y");
  EXPECT_EQ(a.phases()[1].calls, 1);
}

TEST(PhaseProfile, ScopedPhaseTimesItsLifetimeAndNullIsANoOp) {
  PhaseProfile p;
  { ScopedPhase s(&p, "scope"); }
  { ScopedPhase s(nullptr, "ignored"); }
  ASSERT_EQ(p.phases().size(), 1u);
  EXPECT_GE(p.phases()[0].seconds, 0.0);
  const std::string table = phaseTable(p, 2.0);
  EXPECT_NE(table.find("scope"), std::string::npos);
  EXPECT_NE(table.find("(not in a phase)"), std::string::npos);
}

}  // namespace
}  // namespace warpcheck
