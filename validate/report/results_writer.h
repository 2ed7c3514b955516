#pragma once
/// Result files of `warpcheck run` and `warpcheck paper` (docs/design.md §5, contract):
/// `results.json` (configuration echo, per-sequence summary, per-frame arrays), `frames.csv`
/// (one row per sequence and frame: sequence, frame, base_frame, refreshed, then
/// `<comparison>_<set>_<stat>` for every comparison, set and statistic, then predictions, image
/// metrics and timings) and, for the paper run, `table3.csv`. All written atomically.
#include <warpcheck/validate/experiment/experiment.h>
#include <warpcheck/validate/experiment/run_metadata.h>
#include <warpcheck/validate/experiment/sequence.h>

#include <string>
#include <vector>

namespace warpcheck {

std::string framesCsv(const std::vector<SequenceResult>& results);
std::string resultsJson(const ExperimentConfig& config, const std::vector<SequenceResult>& results,
                        const RunMetadata& meta);

/// Whether a results directory gets table3.csv (the paper run) or not (any other experiment).
enum class Table3File { kOmit, kWrite };

/// The entries writeResults() and writeReport() write into a results directory.
const std::vector<std::string>& resultsEntries();

/// Writes results.json, frames.csv and the worst-frame EXRs into `dir` (created if missing),
/// and table3.csv when asked.
void writeResults(const std::string& dir, const ExperimentConfig& config,
                  const std::vector<SequenceResult>& results, const RunMetadata& meta,
                  Table3File table3);

}  // namespace warpcheck
