// RFC 4180 quoting of every CSV warpcheck writes (docs/design.md §5; issue 11 item 7).
#include <gtest/gtest.h>
#include <warpcheck/validate/report/csv_text.h>
#include <warpcheck/validate/report/results_writer.h>
#include <warpcheck/validate/report/table3_columns.h>

#include <string>
#include <vector>

namespace warpcheck {
namespace {

using report::csvField;
using report::csvRow;

TEST(CsvText, PlainFieldsAreUnchanged) {
  EXPECT_EQ(csvField("Tz"), "Tz");
  EXPECT_EQ(csvField("0.5681036057067562"), "0.5681036057067562");
  EXPECT_EQ(csvField(""), "");
  EXPECT_EQ(csvField("a b;c'd"), "a b;c'd");
}

TEST(CsvText, CommaQuoteAndNewlineAreQuotedWithQuotesDoubled) {
  EXPECT_EQ(csvField("a,b\"c\nd"), "\"a,b\"\"c\nd\"");
  EXPECT_EQ(csvField("\""), "\"\"\"\"");
  EXPECT_EQ(csvField("x\ry"), "\"x\ry\"");
  const std::vector<std::string> row = {"a,b\"c\nd", "1", ""};
  EXPECT_EQ(csvRow(row), "\"a,b\"\"c\nd\",1,\n");
}

TEST(CsvText, FramesCsvQuotesTheSequenceName) {
  SequenceResult s;
  s.spec.name = "a,b\"c\nd";
  s.frames.resize(1);
  const std::string csv = framesCsv({s});
  const size_t row = csv.find('\n') + 1;
  EXPECT_EQ(csv.substr(row, 12), "\"a,b\"\"c\nd\",0");
}

TEST(CsvText, Table3CsvQuotesTheMotionName) {
  report::Table3Row r;
  r.motion = "a,b\"c\nd";
  const std::string csv = report::table3Csv(std::vector<report::Table3Row>{r});
  EXPECT_NE(csv.find("\n\"a,b\"\"c\nd\","), std::string::npos) << csv;
}

}  // namespace
}  // namespace warpcheck
