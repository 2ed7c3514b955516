#pragma once
/// `warpcheck validate`'s engine (docs/design.md §4, §5 "Validation", docs/validate-your-warp.md):
/// every pair of a dataset warped by a `Warp` and judged against the stored ground truth
/// (`flow.u/.v` + `mask` of `flow/BBBBBB-KKKKKK.exr`) over the sets all and noc, plus gates on the
/// per-pair statistics.
#include <warpcheck/flow/dataset.h>
#include <warpcheck/validate/warps/image_metrics.h>
#include <warpcheck/validate/metrics/metrics.h>
#include <warpcheck/validate/warps/warp.h>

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
  FrameMetrics metrics;       ///< meaningful when status == kOk (flow warps)
  ImageMetrics image;         ///< meaningful when status == kOk (image warps)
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
  WarpProduct product = WarpProduct::kFlow;  ///< which metrics the pairs carry
  std::string sceneFile;  ///< image warps: the scene traced for the covisible split
  std::vector<PairValidation> pairs;  ///< dataset order
  int ok = 0, missing = 0, failed = 0, timeout = 0;
  std::optional<WorstPair> worst;  ///< empty when no ok pair has a finite noc mean
};

/// The statistic that ranks pairs in summaries and the report: noc_mean_px for flow warps
/// (larger is worse), image_psnr_db for image warps (smaller is worse).
struct HeadlineStat {
  std::string name;
  bool largerIsWorse = true;
};
HeadlineStat headlineStat(WarpProduct product);

/// One refresh interval of the dataset: a base frame and the pairs warped from it (docs/design.md
/// §4), summarised over its ok pairs by the headline statistic's finite values.
struct SequenceSummary {
  int base = 0;
  int pairs = 0, ok = 0, missing = 0, failed = 0, timeout = 0;
  double mean = NAN, worst = NAN;  ///< of the headline statistic
  int worstTarget = -1;            ///< target of the worst pair (first on ties); -1 when none
  /// Flow warps: the max of the all-set mean EPE (all_mean_px) over the ok pairs with a finite
  /// one; NaN when none, and for image warps.
  double allMeanMax = NAN;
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
///
/// Image warps (WarpProduct::kImage) are judged against the target frame's colour
/// (frames/KKKKKK.exr) by compareImages (image_metrics.h), split by covisibleFromBase
/// (covisibility.h), which traces the dataset's scene: loadDatasetScene(dataset,
/// options.sceneFile), loaded once before any pair. A target frame without colour is an
/// InputError naming it.
/// InputError (exit 2, naming dataset.json's /pairs) when the dataset has no pair: nothing would
/// be judged and every gate would pass. validateDataset checks it first; callers that stage an
/// output call it before.
void checkDatasetHasPairs(const DatasetIndex& dataset);

struct ValidationOptions {
  std::string sceneFile;  ///< image warps: the scene to trace instead of the dataset's
};
ValidationResult validateDataset(const DatasetIndex& dataset, Warp& warp,
                                 const std::function<void(int, int)>& onPair = {},
                                 const ValidationOptions& options = {});

/// The scene file an image validation traces: `override` when given, else the dataset's
/// scene.file as recorded by `warpcheck dataset` — as is when absolute, else relative to the
/// dataset directory (the dataset's own copy, scene/NAME.json) or, failing that, to the
/// current directory (datasets written before the copy recorded the path as typed). InputError
/// naming dataset.json's /scene/file (or `--scene`) when no such file exists.
std::string datasetSceneFile(const DatasetIndex& dataset, const std::string& override);

/// The per-pair statistic names gates accept. Flow warps: `<set>_<stat>` for set in kSetNames
/// and stat in kStatNames, plus `<set>_density` (e.g. noc_mean_px, all_p95_px, noc_density).
/// Image warps: `image_<psnr_db|ssim|hole_frac>` and the same with `_covisible` /
/// `_disoccluded` appended (all first, then covisible, then disoccluded).
std::vector<std::string> gateStatNames(WarpProduct product = WarpProduct::kFlow);

/// The value of statistic `name` (one of gateStatNames() of either product) for an ok pair.
double pairStat(const PairValidation& pair, const std::string& name);

/// A bound on one statistic: `--fail-above STAT=VALUE` (fails when value > bound) or
/// `--fail-below STAT=VALUE` (fails when value < bound). A NaN value crosses every bound: a
/// statistic that cannot be computed never passes a gate.
struct Gate {
  std::string stat;
  double bound = 0;
  bool above = true;  ///< true: --fail-above
};

/// Parses `STAT=VALUE`; InputError naming `flag` and listing the valid names of `product` for
/// an unknown STAT (saying so when it is a statistic of the other product), or naming the value
/// when it is not a finite number.
Gate parseGate(const std::string& text, bool above, const char* flag,
               WarpProduct product = WarpProduct::kFlow);

/// The outcome of the gates. With at least one gate, a pair that is `failed` or `timeout`
/// crosses the gates (a warp that could not do a pair never passes one), and a result without
/// any ok pair crosses them too (nothing judged is not a pass); `missing` pairs are left to
/// --require-all. Without gates nothing is crossed.
struct GateVerdict {
  bool crossed = false;
  int crossings = 0;  ///< (pair, gate) crossings by value, plus the failed and timeout pairs
  /// One line: the failed/timeout pairs (counts, the first one and its message, briefly) or the
  /// absence of any judged pair, then the first gate crossed by value with its worst pair and
  /// value, and how many other gates were crossed.
  std::string summary;
};
GateVerdict checkGates(const ValidationResult& result, const std::vector<Gate>& gates);

/// A pair's message on one line for a summary: its first line and, when it has more (a
/// program's stderr tail), " … " and its last line, cut to about 300 bytes on a character
/// boundary.
std::string briefMessage(const std::string& message);

/// The first pair of `result` that is failed or timeout (nullptr when none).
const PairValidation* firstUnjudgedPair(const ValidationResult& result);

}  // namespace warpcheck
