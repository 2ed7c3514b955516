#include <fmt/format.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/csv_text.h>
#include <warpcheck/validate/report/table3_columns.h>

#include <algorithm>
#include <array>

namespace warpcheck::report {

namespace {

/// The threshold of the "longest interval" column: the paper's half-pixel criterion (§4.1).
constexpr double kLongestIntervalThresholdPx = 0.5;

using G = Table3Group;
using S = Table3Style;
using Value = std::optional<double>;

Value paperOf(const Table3Row& r, double PaperValues::*field) {
  return r.paper ? Value((*r.paper).*field) : std::nullopt;
}

const std::array<Table3Column, 11>& columns() {
  static const std::string longest =
      fmt::format("longest interval under {} px", kLongestIntervalThresholdPx);
  static const std::array<Table3Column, 11> c = {{
      {"refresh_avg", 1, G::kRefresh, S::kTwoDecimals, "refresh", "refresh avg", "ours",
       [](const Table3Row& r) -> Value { return r.refreshAvg; }},
      {"paper_refresh", 7, G::kRefresh, S::kPaper, "paper_N", "paper refresh", "paper",
       [](const Table3Row& r) { return paperOf(r, &PaperValues::refresh); }},
      {"max_mse_px", 2, G::kError, S::kPixels, "max_mse", "max error total (px)", "total",
       [](const Table3Row& r) -> Value { return r.totalPx; }},
      {"paper_max_mse_px", 8, G::kError, S::kPaper, "paper_mse", "paper Max MSE (px)",
       "paper \u201CMax MSE\u201D",
       [](const Table3Row& r) { return paperOf(r, &PaperValues::maxMsePx); }},
      {"small_rotation_px", 3, G::kError, S::kPixels, "small_rot", "small-rotation part (px)",
       "small-rotation part", [](const Table3Row& r) -> Value { return r.smallRotationPx; }},
      {"linearization_px", 4, G::kError, S::kPixels, "linear", "linearization part (px)",
       "linearization part", [](const Table3Row& r) -> Value { return r.linearizationPx; }},
      {"gain_ops_model", 5, G::kGain, S::kTwoDecimals, "gain_ops", "gain ops model", "ops model",
       [](const Table3Row& r) -> Value { return r.gainOpsModel; }},
      {"gain_measured", 6, G::kGain, S::kTwoDecimals, "gain_dt", "gain measured", "measured",
       [](const Table3Row& r) -> Value { return r.gainMeasured; }},
      {"gain_measured_vs_incremental_di", 10, G::kGain, S::kTwoDecimals, "vs_incDI",
       "gain vs incremental DI", "measured vs incremental DI",
       [](const Table3Row& r) -> Value { return r.gainMeasuredVsIncrementalDi; }},
      {"paper_gain", 9, G::kGain, S::kPaper, "p_gain", "paper gain", "paper",
       [](const Table3Row& r) { return paperOf(r, &PaperValues::gain); }},
      {"longest_interval_under_threshold", 11, G::kLongest, S::kLongest, "longest_N", longest, "",
       [](const Table3Row& r) { return r.longest ? Value(r.longest->frames) : std::nullopt; }},
  }};
  return c;
}

/// longest_interval_capped: in table3.csv only; people see it as the "+" of the longest column.
const Table3Column& cappedColumn() {
  static const Table3Column c{
      "longest_interval_capped", 12, G::kLongest, S::kCsvOnly, "", "", "", [](const Table3Row& r) {
        return r.longest ? Value(r.longest->cappedBySequenceLength ? 1 : 0) : std::nullopt;
      }};
  return c;
}

std::string csvCell(const Table3Column& column, const Table3Row& row) {
  const Value v = column.value(row);
  if (!v) return "";
  if (column.style == S::kLongest || column.style == S::kCsvOnly) return fmt::format("{}", int(*v));
  return roundTripText(*v);
}

}  // namespace

Table3Row table3Row(const SequenceResult& s) {
  Table3Row r;
  r.motion = s.spec.name;
  r.refreshAvg = s.refreshAvg;
  r.totalPx = s.maxMeanPx[kTotal];
  r.smallRotationPx = s.maxMeanPx[kSmallRotation];
  r.linearizationPx = s.maxMeanPx[kLinearization];
  r.gainOpsModel = s.gains.opsModel;
  r.gainMeasured = s.gains.measured;
  r.gainMeasuredVsIncrementalDi = s.gains.measuredVsIncrementalDi;
  if (s.spec.hasPaperValues)
    r.paper = PaperValues{s.spec.paperRefresh, s.spec.paperMaxMsePx, s.spec.paperGain};
  if (s.longestIntervalUnderThreshold > 0)
    r.longest = LongestInterval{s.longestIntervalUnderThreshold, s.longestIntervalCapped};
  return r;
}

Table3Row table3Row(const SequenceData& s) {
  Table3Row r;
  r.motion = s.name;
  r.refreshAvg = s.refreshAvg;
  r.totalPx = s.maxMean("total");
  r.smallRotationPx = s.maxMean("small_rotation");
  r.linearizationPx = s.maxMean("linearization");
  r.gainOpsModel = s.gainOpsModel;
  r.gainMeasured = s.gainMeasured;
  r.gainMeasuredVsIncrementalDi = s.gainMeasuredVsIncrementalDi;
  r.paper = s.paper;
  r.longest = s.longest;
  return r;
}

std::vector<Table3Row> table3Rows(const std::vector<SequenceResult>& sequences) {
  std::vector<Table3Row> rows;
  for (const SequenceResult& s : sequences) rows.push_back(table3Row(s));
  return rows;
}

std::span<const Table3Column> table3Columns() { return columns(); }

std::string table3GroupHeading(Table3Group group) {
  switch (group) {
    case G::kRefresh:
      return "refresh (avg frames)";
    case G::kError:
      return "max per-frame mean endpoint error, set all (px)";
    case G::kGain:
      return "gain over the depth-image warp (\u00D7)";
    case G::kLongest:
      return fmt::format("longest open-loop interval under {} px (frames)",
                         kLongestIntervalThresholdPx);
  }
  return "";
}

std::vector<const Table3Column*> shownTable3Columns(std::span<const Table3Row> rows) {
  const bool anyPaper =
      std::any_of(rows.begin(), rows.end(), [](const Table3Row& r) { return r.paper.has_value(); });
  std::vector<const Table3Column*> shown;
  for (const Table3Column& c : columns())
    if (anyPaper || !c.paper()) shown.push_back(&c);
  return shown;
}

std::string table3CellText(const Table3Column& column, const Table3Row& row) {
  const Value v = column.value(row);
  if (!v) return "";
  switch (column.style) {
    case S::kTwoDecimals:
      return fixedText(*v, 2);
    case S::kPixels:
      return pixelText(*v);
    case S::kPaper:
      return shortText(*v);
    case S::kLongest:
      return fmt::format("{}{}", int(*v), row.longest->cappedBySequenceLength ? "+" : "");
    case S::kCsvOnly:
      return "";
  }
  return "";
}

std::string table3Csv(std::span<const Table3Row> rows) {
  std::vector<const Table3Column*> order;
  for (const Table3Column& c : columns()) order.push_back(&c);
  order.push_back(&cappedColumn());
  std::sort(order.begin(), order.end(), [](const Table3Column* a, const Table3Column* b) {
    return a->csvPosition < b->csvPosition;
  });
  std::vector<std::string> cells = {"motion"};
  for (const Table3Column* c : order) cells.push_back(c->csvName);
  std::string out = csvRow(cells);
  for (const Table3Row& row : rows) {
    cells = {row.motion};
    for (const Table3Column* c : order) cells.push_back(csvCell(*c, row));
    out += csvRow(cells);
  }
  return out;
}

void printTable3(std::ostream& out, std::span<const Table3Row> rows) {
  const std::vector<const Table3Column*> shown = shownTable3Columns(rows);
  size_t motionWidth = 6;
  for (const Table3Row& r : rows) motionWidth = std::max(motionWidth, r.motion.size());
  std::vector<size_t> widths;
  for (const Table3Column* c : shown) {
    size_t w = c->shortLabel.size();
    for (const Table3Row& r : rows) w = std::max(w, table3CellText(*c, r).size());
    widths.push_back(w);
  }
  std::string line = fmt::format("{:<{}}", "motion", motionWidth);
  for (size_t i = 0; i < shown.size(); ++i)
    line += fmt::format(" {:>{}}", shown[i]->shortLabel, widths[i]);
  out << line << "\n";
  for (const Table3Row& r : rows) {
    line = fmt::format("{:<{}}", r.motion, motionWidth);
    for (size_t i = 0; i < shown.size(); ++i)
      line += fmt::format(" {:>{}}", table3CellText(*shown[i], r), widths[i]);
    out << line << "\n";
  }
}

}  // namespace warpcheck::report
