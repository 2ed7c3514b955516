#pragma once
/// `warpcheck validate`'s engine (docs/design.md §4, §5 "Validation", docs/validate-your-warp.md):
/// every pair of a dataset warped by a `Warp` and judged against the stored ground truth
/// (`flow.u/.v` + `mask` of `flow/BBBBBB-KKKKKK.exr`) over the sets all and noc, plus gates on the
/// per-pair statistics.
#include <warpcheck/flow/dataset.h>
#include <warpcheck/validate/metrics.h>
#include <warpcheck/validate/warp.h>

#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace warpcheck {

/// The judgement of one pair.
struct PairValidation {
  int base = 0, target = 0;
  Motion p;
  WarpStatus status = WarpStatus::kMissing;
  std::string file, message;  ///< candidate file (if any); why missing / failed
  FrameMetrics metrics;       ///< meaningful when status == kOk
  /// Share of the set's pixels with a finite truth that have a finite estimate; NaN when the
  /// set is empty. Non-finite estimates (NaN/inf, .flo unknown, KITTI invalid) are counted
  /// here and excluded from the statistics.
  double densityAll = 0, densityNoc = 0;
};

/// The fields of the worst judged pair, kept for the report's heatmap and flow images: the ok
/// pair with the largest finite noc mean endpoint error (ties: the first in dataset order, so
/// the choice does not depend on scheduling).
struct WorstPair {
  int pairIndex = -1;
  double nocMeanPx = 0;
  FlowField truth, estimate;
};

struct ValidationResult {
  std::string dataset;  ///< the dataset directory
  std::string candidateName, candidateDescription;
  std::vector<PairValidation> pairs;  ///< dataset order
  int ok = 0, missing = 0, failed = 0, timeout = 0;
  std::optional<WorstPair> worst;  ///< empty when no ok pair has a finite noc mean
};

/// One refresh interval of the dataset: a base frame and the pairs warped from it (docs/design.md
/// §4), summarised over its ok pairs by the noc and all mean endpoint errors.
struct SequenceSummary {
  int base = 0;
  int pairs = 0, ok = 0, missing = 0, failed = 0;
  double nocMeanPxMean = NAN, nocMeanPxMax = NAN, allMeanPxMax = NAN;
  int worstTarget = -1;  ///< target of the largest noc mean (first on ties); -1 when none
};

/// The summaries of `result`, one per base frame in order of first appearance. NaN statistics
/// (no ok pair with a finite value) stay NaN.
std::vector<SequenceSummary> sequenceSummaries(const ValidationResult& result);

/// Warps and judges every pair of `dataset`, in parallel over pairs (TBB); the result does not
/// depend on the thread count. Calls `warp.prepare(dataset)` first. Throws InputError for a
/// broken dataset file or a candidate whose size differs from the dataset's (naming the file and
/// both sizes) — the first such pair in dataset order, whatever the scheduling.
/// `onPair` (may be empty) is called with (pairs done, total) for progress lines, one call at a
/// time.
ValidationResult validateDataset(const DatasetIndex& dataset, Warp& warp,
                                 const std::function<void(int, int)>& onPair = {});

/// The per-pair statistic names gates accept: `<set>_<stat>` for set in kSetNames and stat in
/// kStatNames, plus `<set>_density` (e.g. noc_mean_px, all_p95_px, noc_density).
std::vector<std::string> gateStatNames();

/// The value of statistic `name` (one of gateStatNames()) for an ok pair.
double pairStat(const PairValidation& pair, const std::string& name);

/// A bound on one statistic: `--fail-above STAT=VALUE` (fails when value > bound) or
/// `--fail-below STAT=VALUE` (fails when value < bound). A NaN value crosses every bound: a
/// statistic that cannot be computed never passes a gate.
struct Gate {
  std::string stat;
  double bound = 0;
  bool above = true;  ///< true: --fail-above
};

/// Parses `STAT=VALUE`; InputError naming `flag` and listing the valid names for an unknown STAT,
/// or naming the value when it is not a finite number.
Gate parseGate(const std::string& text, bool above, const char* flag);

/// The outcome of the gates over the ok pairs of a result.
struct GateVerdict {
  bool crossed = false;
  int crossings = 0;  ///< (pair, gate) crossings
  /// One line naming the first crossed gate's worst pair and value, and how many other gates
  /// were crossed.
  std::string summary;
};
GateVerdict checkGates(const ValidationResult& result, const std::vector<Gate>& gates);

}  // namespace warpcheck
