#pragma once
/// Experiment files (scenes/experiments/*.json): which scene and camera paths to run, which
/// warp models, the refresh policy and linearization rule, and which outputs to write.
/// Strictly validated like every input (docs/design.md §8); keys are documented in docs/formats.md.
#include <nlohmann/json.hpp>
#include <warpcheck/flow/commanded_motion.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck {

/// How base frames are chosen (docs/design.md §4 "Refresh").
struct RefreshPolicy {
  enum class Kind { Open, Closed };
  Kind kind = Kind::Open;
  int interval = 20;         ///< open loop: fixed interval N (bases 0, N, 2N, …)
  double thresholdPx = 0.5;  ///< closed loop: refresh when the predicted mean error exceeds it
  enum class Predictor { Sample, Bound };
  Predictor predictor = Predictor::Sample;  ///< closed loop: which prediction drives refreshes
  int sampleStridePx = 4;                   ///< sparse sample: every stride-th pixel in x and in y
  int initialInterval = 10;                 ///< closed loop: "previous interval" assumed at frame 0
  int maxInterval = 120;  ///< closed loop: refresh at the latest after this many frames
};

/// One camera path run as a sequence.
struct SequenceSpec {
  std::string name;      ///< e.g. "Tx"; defaults to the path file's stem
  std::string pathFile;  ///< resolved against the experiment file's directory
  RefreshPolicy refresh;
  /// Where p0 sits in the expected interval ("linearization": "half" | "start" | "end").
  LinearizationRule linearization = LinearizationRule::kHalf;
  /// Optional user warp to judge: a directory mirroring a dataset's flow/ names,
  /// BBBBBB-KKKKKK.{exr,flo,png,npy,pfm} (docs/design.md §5); frames without a file are skipped.
  std::string candidateDir;
  double paperRefresh = 0, paperMaxMsePx = 0, paperGain = 0;  ///< optional reference values
  bool hasPaperValues = false;
};

struct ExperimentConfig {
  std::string file;  ///< the experiment file itself (for messages)
  std::string name;
  std::string sceneFile;  ///< resolved against the experiment file's directory
  std::vector<SequenceSpec> sequences;
  bool occlusion = true;     ///< trace occlusion rays for the ground-truth mask
  bool imageMetrics = true;  ///< splat the base image and compare with the ray-traced frame
  int timingRepeats = 3;     ///< repetitions of each timed warp pass (minimum taken)
  bool searchLongestInterval = false;  ///< per sequence, the longest open-loop N under threshold
  int frameLimit = 0;                  ///< if > 0, run at most this many frames of each path
  int widthOverride = 0, heightOverride = 0;  ///< if > 0, render at this size instead
};

/// Longest accepted output name (a sequence's, later a sweep job's): well within NAME_MAX with
/// room for the suffixes and temporaries written beside it.
inline constexpr size_t kMaxOutputNameChars = 128;

/// The one rule for names that become a file or directory name under --out (sequences, later
/// sweep jobs; docs/input-checks.md): 1..kMaxOutputNameChars of [A-Za-z0-9._-], not "." or
/// "..". Returns what is wrong with `name`, or nothing.
std::optional<std::string> outputNameProblem(std::string_view name);

/// Closed-loop thresholds above this many pixels are certainly typos (an error of 1e4 px is
/// beyond any image).
inline constexpr double kMaxThresholdPx = 1e4;

/// Loads and validates an experiment file; every path inside is resolved and must name a
/// regular file (the candidate a directory); sequence names follow outputNameProblem and are
/// unique.
ExperimentConfig loadExperiment(const std::string& path);

/// The same from an already parsed JSON value; `path` (the file it came from) is used in
/// messages, for the default name and as the base of the relative paths inside.
ExperimentConfig parseExperiment(const nlohmann::json& value, const std::string& path);

/// The scenes/ folder: the source tree's when built from it, else the installed copy.
std::string scenesDirectory();

}  // namespace warpcheck
