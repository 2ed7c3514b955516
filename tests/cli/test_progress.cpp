// The terminal progress line of long commands (validate/cli/progress.h).
#include <gtest/gtest.h>

#include "progress.h"

namespace warpcheck {
namespace {

TEST(ProgressLine, TextShowsItemsRateAndEta) {
  ProgressLine line("paper [Tz]", 100, false);
  EXPECT_EQ(line.text(25, 5.0), "paper [Tz] 25/100 (5.0/s, ETA 0:15)");
  EXPECT_EQ(line.text(0, 0.0), "paper [Tz] 0/100 (0.0/s, ETA --)");
  ProgressLine open("dataset", 0, false);
  EXPECT_EQ(open.text(7, 2.0), "dataset 7 (3.5/s)");
}

}  // namespace
}  // namespace warpcheck
