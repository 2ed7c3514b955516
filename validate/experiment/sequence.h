#pragma once
/// Runs one camera path as a sequence of base frames and warped frames (docs/design.md §4): ray
/// traces each base frame, warps it to every following frame with every model, measures each
/// comparison against the exact ground truth, and decides refreshes open or closed loop.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <warpcheck/raytrace/scene/exact_fallback.h>
#include <warpcheck/validate/experiment/experiment.h>
#include <warpcheck/validate/experiment/gain.h>
#include <warpcheck/validate/metrics/metrics.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/validate/experiment/phase_profile.h>
#include <warpcheck/validate/experiment/refresh_predictor.h>

namespace warpcheck {

class Scene;
struct CameraPath;

/// The comparisons of docs/design.md §4/§5, in CSV column order.
enum Comparison : int {
  kSmallRotation = 0,  ///< ground truth vs depth-image warp
  kLinearization,      ///< depth-image warp vs linearized flow
  kTotal,              ///< ground truth vs linearized flow
  kDiIncremental,      ///< ground truth vs incremental depth-image warp
  kLfIncremental,      ///< ground truth vs incremental linearized flow
  kCandidate,          ///< ground truth vs a user's warp
  kComparisonCount
};
inline constexpr const char* kComparisonNames[kComparisonCount] = {
    "small_rotation", "linearization", "total", "di_incremental", "lf_incremental", "candidate"};

struct FrameRecord {
  int frame = 0, baseFrame = 0;
  bool refreshed = false;  ///< this frame was ray traced as a new base (its errors are 0)
  Motion p, p0;            ///< motion base → frame, and the linearization point in use
  std::array<FrameMetrics, kComparisonCount> metrics{};
  bool hasCandidate = false;
  /// Predictions of this frame's error made one frame earlier (no ground truth used).
  ErrorPrediction predictedSample, predictedBound;
  double psnrDb = NAN, holeFraction = NAN;  ///< splatted LF warp vs the ray-traced frame
  /// Single-shot wall-clock seconds of each model's evaluation for this frame.
  double diS = 0, diIncrementalS = 0, lfS = 0, lfIncrementalS = 0, groundTruthS = 0;
};

/// Per-pixel data of the frame with the largest total mean error, for the report's heatmaps,
/// flow images and splat comparison (written as sequences/<name>/worst_frame.exr).
struct WorstFrame {
  int frame = -1, baseFrame = -1;
  double totalMeanPx = -1;
  FlowField gt, di, lf;
  std::vector<float> baseRgb, frameRgb, splatRgb;  ///< empty without image metrics
  std::vector<uint8_t> covered;
};

struct SequenceResult {
  SequenceSpec spec;
  int width = 0, height = 0;
  double fps = 0;
  std::vector<FrameRecord> frames;
  std::vector<int> bases;              ///< frames that were ray traced as bases
  std::vector<IntervalOps> intervals;  ///< one per base
  WarpTimings timings;
  Gains gains;
  double refreshAvg = 0;  ///< mean interval between bases (frames / bases)
  /// Max over frames of the per-frame mean EPE on the `all` set, per comparison.
  std::array<double, kComparisonCount> maxMeanPx{};
  /// Largest |predicted − measured| total mean error over warped frames, per predictor.
  double predictorErrorSamplePx = 0, predictorErrorBoundPx = 0;
  /// Longest open-loop interval keeping the total error under the threshold (0: not searched).
  int longestIntervalUnderThreshold = 0;
  bool longestIntervalCapped = false;  ///< the search hit the sequence length
  /// Rays of this sequence's renders and occlusion segments that Embree missed and the exact
  /// terrain traversal re-traced (renderer.h). `hits`: primary rays it turned into terrain
  /// hits plus segments it found occluded — rays Embree alone would have got wrong.
  ExactFallbackCounts fallback;
  WorstFrame worst;
};

struct RunOptions {
  bool occlusion = true;
  bool imageMetrics = true;
  int timingRepeats = 3;
  bool searchLongestInterval = false;
  double searchThresholdPx = 0.5;
  /// Called after each frame with (frames done, frames total) — for progress lines.
  std::function<void(int, int)> onFrame;
  /// When set, the wall time of each phase of the run is added to it (`--profile`).
  PhaseProfile* profile = nullptr;
};

/// Runs `spec` over `path` in `scene`.
SequenceResult runSequence(const Scene& scene, const CameraPath& path, const SequenceSpec& spec,
                           const RunOptions& options);

/// The longest open-loop refresh interval N whose max per-frame total mean error (set `all`,
/// ground truth without occlusion rays vs linearized flow) stays under `thresholdPx`, found by
/// doubling then bisection (the error grows with N). Returns {N, capped} where capped means
/// N reached the sequence length.
std::pair<int, bool> longestIntervalUnder(const Scene& scene, const CameraPath& path,
                                          double thresholdPx, PhaseProfile* profile = nullptr);

}  // namespace warpcheck
