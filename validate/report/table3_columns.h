#pragma once
/// The columns of Table 3, defined once and rendered four ways: table3.csv (the contract,
/// docs/design.md §5), the terminal summary of `warpcheck run`/`paper`, and the HTML and Markdown
/// reports. A row comes either from the engine's results or from results.json read back, so
/// every rendering shows the same numbers under the same names.
#include <warpcheck/validate/report/report_results.h>
#include <warpcheck/validate/experiment/sequence.h>

#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

namespace warpcheck::report {

/// One row of Table 3: one sequence (one motion, in the paper's run).
struct Table3Row {
  std::string motion;
  double refreshAvg = NAN;
  double totalPx = NAN, smallRotationPx = NAN, linearizationPx = NAN;  ///< max per-frame mean
  double gainOpsModel = NAN, gainMeasured = NAN, gainMeasuredVsIncrementalDi = NAN;
  std::optional<PaperValues> paper;        ///< the paper's Table 3 values, when given
  std::optional<LongestInterval> longest;  ///< when the interval search ran
};

Table3Row table3Row(const SequenceResult& sequence);
Table3Row table3Row(const SequenceData& sequence);

/// The heading a column sits under in the two-row HTML header.
enum class Table3Group { kRefresh, kError, kGain, kLongest };

/// How a cell is printed for people (the CSV always prints round-trip numbers).
enum class Table3Style {
  kTwoDecimals,  ///< refresh intervals and gains
  kPixels,       ///< errors: three decimals, scientific below 0.001
  kPaper,        ///< the paper's values as printed there
  kLongest,      ///< frames, with "+" when the search reached the sequence length
  kCsvOnly,      ///< not shown to people (longest_interval_capped)
};

struct Table3Column {
  std::string csvName;  ///< header in table3.csv (contract)
  int csvPosition;      ///< 1-based place in table3.csv (column 0 is `motion`)
  Table3Group group;
  Table3Style style;
  std::string shortLabel;  ///< terminal header
  std::string label;       ///< Markdown header
  std::string subheading;  ///< HTML second header row, under the group heading
  /// The cell's value; empty for a paper value the row lacks or a search that did not run.
  std::optional<double> (*value)(const Table3Row&);

  bool paper() const { return style == Table3Style::kPaper; }
};

/// Every column in display order: each of the paper's values beside ours.
std::span<const Table3Column> table3Columns();
/// The HTML group heading of `group`.
std::string table3GroupHeading(Table3Group group);
/// The columns people see for `rows`: the paper's only when some row has paper values.
std::vector<const Table3Column*> shownTable3Columns(std::span<const Table3Row> rows);
/// A cell as people read it (HTML, Markdown, terminal); unescaped.
std::string table3CellText(const Table3Column& column, const Table3Row& row);

/// table3.csv: `motion`, then the columns in contract order, numbers round-trip exact.
std::string table3Csv(std::span<const Table3Row> rows);
/// The terminal summary: the shown columns, aligned.
void printTable3(std::ostream& out, std::span<const Table3Row> rows);

std::vector<Table3Row> table3Rows(const std::vector<SequenceResult>& sequences);

}  // namespace warpcheck::report
