#pragma once
/// Reading DIR/results.json (the contract written by results_writer.cpp, docs/design.md §5) back
/// for the report. The reader is strict about what the report uses — types, array lengths, the
/// format name — and ignores keys it does not use, so newer result files still report. JSON
/// null (how the writer stores NaN and ±inf) reads as NaN.
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace warpcheck::report {

struct PaperValues {
  double refresh = NAN, maxMsePx = NAN, gain = NAN;
};

struct LongestInterval {
  int frames = 0;
  bool cappedBySequenceLength = false;
};

struct SequenceData {
  std::string name, path;
  std::string policy, predictor;  ///< "open"/"closed", "sample"/"bound"
  double interval = NAN, thresholdPx = NAN, sampleStridePx = NAN;
  int width = 0, height = 0, frames = 0;
  double fps = NAN, refreshAvg = NAN;
  std::vector<int> bases;
  std::map<std::string, double> maxMeanPx;  ///< per comparison name
  double gainOpsModel = NAN, gainMeasured = NAN, gainMeasuredVsIncrementalDi = NAN;
  std::map<std::string, double> timingsS;
  std::map<std::string, double> predictorMaxAbsErrorPx;
  std::optional<LongestInterval> longest;
  std::optional<PaperValues> paper;
  /// per_frame arrays with one number per frame (the `p`/`p0` vectors are left out); `refreshed`
  /// is stored as 0/1. Every array has `frames` entries.
  std::map<std::string, std::vector<double>> perFrame;

  bool closedLoop() const { return policy == "closed"; }
  /// The per-frame array `key`, or an empty vector if absent.
  const std::vector<double>& column(const std::string& key) const;
  double maxMean(const std::string& comparison) const;
};

struct ResultsData {
  std::string file;  ///< the results.json path read
  std::string warpcheckVersion, gitCommit, machine, date, command, conventions;
  double wallSeconds = NAN;
  nlohmann::json config;  ///< the configuration echo, shown verbatim
  std::string timingMethod;
  std::vector<SequenceData> sequences;

  bool anyPaperValues() const;
};

/// The results.json "version" this reader understands (docs/design.md §5).
inline constexpr int kResultsVersion = 1;

/// Reads and checks results.json. A missing file, invalid JSON, a wrong "format" or "version",
/// a wrongly typed value or a per-frame array whose length differs from "frames" is an
/// InputError naming the file and the JSON path.
ResultsData readResults(const std::string& path);

/// The same from an already parsed value; `file` is used in messages.
ResultsData parseResults(const nlohmann::json& value, const std::string& file);

}  // namespace warpcheck::report
