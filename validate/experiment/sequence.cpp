#include <warpcheck/validate/experiment/sequence.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/commanded_motion.h>
#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/flow/splat.h>
#include <warpcheck/validate/experiment/frame_depth_store.h>

namespace warpcheck {

namespace {

using Clock = std::chrono::steady_clock;

/// Memory the search's depth cache may hold (bytes): 1 GiB is 3 500 frames at 320x240, 130 at
/// 1080p.
constexpr size_t kSearchDepthBudgetBytes = size_t(1) << 30;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

template <class F>
double timeOnce(F&& f) {
  const auto start = Clock::now();
  f();
  return secondsSince(start);
}

/// Minimum over `repeats` runs: the least disturbed measurement of a deterministic workload.
template <class F>
double timeMin(int repeats, F&& f) {
  double best = INFINITY;
  for (int r = 0; r < repeats; ++r) best = std::min(best, timeOnce(f));
  return best;
}

/// Zero error for a frame that is ray traced, with the frame's own pixel classes.
FrameMetrics renderedFrameMetrics(std::span<const float> depth, int w, int h) {
  FlowField zero;
  zero.allocate(w, h, WithMask::kYes);
  for (size_t n = 0; n < depth.size(); ++n) {
    zero.u[n] = zero.v[n] = 0.0f;
    if (std::isinf(depth[n])) zero.mask[n] = uint8_t(PixelClass::Sky);
  }
  return compareFlows(zero, zero, depth);
}

/// Everything set up when a base frame is ray traced.
struct BaseState {
  int frame = 0;
  Frame image;
  CommandedMotion command;
  Motion p0;
  LinearizedFlow lf;
  std::optional<IncrementalDepthImageWarp> diIncremental;
  std::optional<IncrementalLinearizedFlow> lfIncremental;
  std::optional<RefreshPredictor> predictor;
  std::vector<Motion> warpedMotions;  ///< p of every frame warped from this base so far
};

class SequenceRunner {
 public:
  SequenceRunner(const Scene& scene, const CameraPath& path, const SequenceSpec& spec,
                 const RunOptions& options)
      : scene_(scene), path_(path), spec_(spec), options_(options) {
    result_.spec = spec;
    result_.width = path.intrinsics.width;
    result_.height = path.intrinsics.height;
    result_.fps = path.fps;
  }

  /// Depth of every frame the run ray traced (bases and image-metric renders), kept for the
  /// longest-interval search when it is asked for: it then renders no frame a second time.
  FrameDepthStore& frameDepths() { return frameDepths_; }

  SequenceResult run() {
    const int frames = int(path_.worldFromCamera.size());
    int previousInterval = spec_.refresh.initialInterval;
    startBase(0, expectedInterval(previousInterval));
    for (int k = 1; k < frames; ++k) {
      if (shouldRefresh(k)) {
        previousInterval = k - base_.frame;
        closeInterval(k);
        startBase(k, expectedInterval(previousInterval));
      } else {
        warpFrame(k);
      }
      if (options_.onFrame) options_.onFrame(k + 1, frames);
    }
    closeInterval(frames);
    finish(frames);
    return std::move(result_);
  }

 private:
  double expectedInterval(int previousInterval) const {
    return spec_.refresh.kind == RefreshPolicy::Kind::Open ? spec_.refresh.interval
                                                           : previousInterval;
  }

  bool shouldRefresh(int k) const {
    const int sinceBase = k - base_.frame;
    if (spec_.refresh.kind == RefreshPolicy::Kind::Open) return sinceBase >= spec_.refresh.interval;
    if (sinceBase >= spec_.refresh.maxInterval) return true;
    const Motion p = relativeMotion(path_, base_.frame, k);
    const double value = spec_.refresh.predictor == RefreshPolicy::Predictor::Sample
                             ? base_.predictor->sample(p).totalPx()
                             : base_.predictor->bound(p).totalPx();
    return value > spec_.refresh.thresholdPx;
  }

  /// Ray traces frame k as a new base; the linearization point is the commanded motion at half
  /// the expected interval (paper §4.1; docs/design.md §3).
  void startBase(int k, double expected) {
    base_ = BaseState{};
    base_.frame = k;
    RenderOptions ro;
    ro.depthOnly = !options_.imageMetrics;
    {
      ScopedPhase phase(options_.profile, "base_render");
      base_.image = render(scene_, path_.cameraAt(k), ro);
    }
    result_.fallback += base_.image.fallback;
    keepDepth(k, base_.image.depth);
    ScopedPhase phase(options_.profile, "base_setup");
    base_.command = commandedMotion(path_, k);
    base_.p0 = linearizationPoint(base_.command, expected, spec_.linearization);
    const Intrinsics& in = path_.intrinsics;
    base_.lf = linearize(in, base_.image.depth, base_.p0);
    base_.diIncremental.emplace(in, base_.image.depth, base_.command.pFirst, base_.command.dp,
                                base_.command.ddp);
    base_.lfIncremental.emplace(base_.lf, base_.command.pFirst, base_.command.dp,
                                base_.command.ddp);
    base_.predictor.emplace(in, base_.image.depth, base_.p0, spec_.refresh.sampleStridePx);
    result_.bases.push_back(k);

    FrameRecord rec;
    rec.frame = rec.baseFrame = k;
    rec.refreshed = true;
    rec.p0 = base_.p0;
    const FrameMetrics zero = renderedFrameMetrics(base_.image.depth, in.width, in.height);
    for (auto& m : rec.metrics) m = zero;
    if (options_.imageMetrics) {
      rec.psnrDb = INFINITY;
      rec.holeFraction = 0;
    }
    result_.frames.push_back(std::move(rec));
  }

  void warpFrame(int k) {
    const Intrinsics& in = path_.intrinsics;
    const std::span<const float> depth = base_.image.depth;
    FrameRecord rec;
    rec.frame = k;
    rec.baseFrame = base_.frame;
    rec.p = relativeMotion(path_, base_.frame, k);
    rec.p0 = base_.p0;
    rec.predictedSample = base_.predictor->sample(rec.p);
    rec.predictedBound = base_.predictor->bound(rec.p);
    base_.warpedMotions.push_back(rec.p);

    const Camera baseCamera = path_.cameraAt(base_.frame), target = path_.cameraAt(k);
    // groundTruthWithVisibility's two steps, timed apart for the profile.
    rec.groundTruthS = timeOnce([&] {
      const glm::dmat4 g = targetFromBase(baseCamera.worldFromCamera, target.worldFromCamera);
      {
        ScopedPhase phase(options_.profile, "ground_truth");
        groundTruthFlow(in, depth, g, gt_);
      }
      if (options_.occlusion) {
        ScopedPhase phase(options_.profile, "occlusion");
        result_.fallback += markOcclusions(scene_, baseCamera, target, depth, gt_, {});
      }
    });
    {
      ScopedPhase phase(options_.profile, "models");
      rec.diS = timeOnce([&] { depthImageWarp(in, depth, rec.p, di_); });
      rec.lfS = timeOnce([&] { evaluate(base_.lf, rec.p, lf_); });
      rec.diIncrementalS = timeOnce([&] { base_.diIncremental->next(diIncremental_); });
      rec.lfIncrementalS = timeOnce([&] { base_.lfIncremental->next(lfIncremental_); });
    }
    {
      ScopedPhase phase(options_.profile, "metrics");
      // The five comparisons in one pass over the pixels (docs/design.md §4, §7), all on the
      // ground truth's mask (the depth-image warp carries no visibility); one reused scratch.
      const FlowComparison comparisons[] = {{&gt_, &di_},
                                            {&di_, &lf_},
                                            {&gt_, &lf_},
                                            {&gt_, &diIncremental_},
                                            {&gt_, &lfIncremental_}};
      static_assert(kSmallRotation == 0 && kLinearization == 1 && kTotal == 2 &&
                    kDiIncremental == 3 && kLfIncremental == 4);
      compareFlowsBatch(comparisons, depth, gt_.mask,
                        std::span(rec.metrics).first(std::size(comparisons)), scratch_);
      compareCandidate(rec);
    }
    if (options_.imageMetrics) measureImage(target, rec);
    ScopedPhase phase(options_.profile, "worst_frame");
    keepIfWorst(rec);
    result_.frames.push_back(std::move(rec));
  }

  /// Splats the base image by the linearized flow and compares it with frame k ray traced:
  /// PSNR on covered pixels whose source is visible (`noc`), and the hole fraction.
  void measureImage(const Camera& target, FrameRecord& rec) {
    {
      ScopedPhase phase(options_.profile, "image_render");
      renderInto(scene_, target, {}, truth_);
    }
    result_.fallback += truth_.fallback;
    keepDepth(rec.frame, truth_.depth);
    ScopedPhase phase(options_.profile, "splat_psnr");
    // Forward motion stretches the image; like the paper (§4.1) we fill the stretch, here with
    // the 2x2 footprint, when points approach the camera (Tz < 0).
    SplatOptions so;
    so.footprint2x2 = rec.p.tz() < 0;
    // Into the buffers of the previous frame: no allocation, no page faults per frame.
    splatInto(splat_, truth_.width, truth_.height, base_.image.rgb, lf_, base_.image.depth, so);
    const SplatResult& s = splat_;
    const Frame& truth = truth_;
    visibleSource_.resize(s.source.size());
    for (size_t n = 0; n < s.source.size(); ++n) {
      visibleSource_[n] =
          s.source[n] != kNoSource && gt_.mask[s.source[n]] == uint8_t(PixelClass::Visible);
    }
    rec.psnrDb = psnrCovered(s.rgb, truth.rgb, 3, s.covered, visibleSource_);
    rec.holeFraction = holeFraction(s.covered, {});
  }

  /// Keeps frame k's depth for the search, within kSearchDepthBudgetBytes: past it the search
  /// renders what it lacks, so a long high-resolution sequence does not hold every frame.
  void keepDepth(int k, const std::vector<float>& depth) {
    if (options_.searchLongestInterval) frameDepths_.keep(k, depth);
  }

  /// Compares a user's flow for this (base, frame) pair with the ground truth, if one exists.
  void compareCandidate(FrameRecord& rec) {
    if (spec_.candidateDir.empty()) return;
    const std::string stem =
        fmt::format("{}/{:06d}-{:06d}", spec_.candidateDir, rec.baseFrame, rec.frame);
    for (const char* ext : {".exr", ".flo", ".png", ".npy", ".pfm"}) {
      // status() with an error code: a symlink loop or an unreadable directory is the user's
      // input problem (exit code 2, naming the file), not a raw filesystem exception.
      std::error_code ec;
      const auto status = std::filesystem::status(stem + ext, ec);
      if (status.type() == std::filesystem::file_type::not_found) continue;
      if (ec) throw InputError(stem + ext, "candidate", "cannot open: " + ec.message());
      const FlowField candidate = readFlowFile(stem + ext);
      if (candidate.width != gt_.width || candidate.height != gt_.height) {
        throw InputError(stem + ext, "size",
                         fmt::format("{}x{} does not match the sequence's {}x{}", candidate.width,
                                     candidate.height, gt_.width, gt_.height));
      }
      rec.metrics[kCandidate] = compareFlows(gt_, candidate, base_.image.depth);
      rec.hasCandidate = true;
      return;
    }
  }

  void keepIfWorst(const FrameRecord& rec) {
    const double m = rec.metrics[kTotal].all.meanPx;
    WorstFrame& w = result_.worst;
    if (!(m > w.totalMeanPx)) return;
    w.frame = rec.frame;
    w.baseFrame = rec.baseFrame;
    w.totalMeanPx = m;
    w.gt = gt_;
    w.di = di_;
    w.lf = lf_;
    if (options_.imageMetrics) {
      w.baseRgb = base_.image.rgb;
      w.frameRgb = truth_.rgb;
      w.splatRgb = splat_.rgb;
      w.covered = splat_.covered;
    }
  }

  /// Records the operation counts and the timed warp passes of the interval that ends before
  /// frame `nextBase`.
  void closeInterval(int nextBase) {
    IntervalOps ops;
    ops.warpedFrames = nextBase - base_.frame - 1;
    for (const Motion& p : base_.warpedMotions) {
      for (int i = 0; i < 6; ++i) ops.active[size_t(i)] |= std::abs(p[i]) > 1e-9;
    }
    for (int i = 0; i < 6; ++i) ops.accelerated[size_t(i)] = base_.command.ddp[i] != 0.0;
    result_.intervals.push_back(ops);
    if (ops.warpedFrames > 0) timeInterval();
  }

  /// Times each model over the interval's warped frames. Buffers persist across intervals,
  /// as in a renderer that refreshes in place (allocation is not part of the warp's cost).
  void timeInterval() {
    ScopedPhase phase(options_.profile, "timing_passes");
    const Intrinsics& in = path_.intrinsics;
    const std::span<const float> depth = base_.image.depth;
    const std::vector<Motion>& ps = base_.warpedMotions;
    const CommandedMotion& c = base_.command;
    const int repeats = options_.timingRepeats;
    FlowField& out = timingOut_;
    WarpTimings& t = result_.timings;
    t.depthImageWarpS += timeMin(repeats, [&] {
      for (const Motion& p : ps) depthImageWarp(in, depth, p, out);
    });
    t.incrementalDepthImageWarpS += timeMin(repeats, [&] {
      timingDi_.reset(in, depth, c.pFirst, c.dp, c.ddp);
      for (size_t n = 0; n < ps.size(); ++n) timingDi_.next(out);
    });
    t.linearizedFlowS += timeMin(repeats, [&] {
      linearize(in, depth, base_.p0, timingLf_);
      for (const Motion& p : ps) evaluate(timingLf_, p, out);
    });
    t.incrementalLinearizedFlowS += timeMin(repeats, [&] {
      linearize(in, depth, base_.p0, timingLf_);
      timingLfIncremental_.reset(timingLf_, c.pFirst, c.dp, c.ddp);
      for (size_t n = 0; n < ps.size(); ++n) timingLfIncremental_.next(out);
    });
  }

  void finish(int frames) {
    result_.refreshAvg = double(frames) / double(result_.bases.size());
    result_.gains = computeGains(result_.intervals, result_.timings);
    const bool anyCandidate = std::any_of(result_.frames.begin(), result_.frames.end(),
                                          [](const FrameRecord& r) { return r.hasCandidate; });
    if (!anyCandidate) result_.maxMeanPx[kCandidate] = NAN;
    for (const FrameRecord& rec : result_.frames) {
      if (rec.refreshed) continue;
      for (int c = 0; c < kComparisonCount; ++c) {
        if (c == kCandidate && !rec.hasCandidate) continue;
        const FlowStats& all = rec.metrics[size_t(c)].all;
        double& maxMean = result_.maxMeanPx[size_t(c)];
        // A frame whose estimate is missing on every pixel has an unknown error, so the max
        // over frames is unknown too (NaN), never lowered by it (docs/design.md §4).
        if (estimateMissing(all)) maxMean = NAN;
        if (std::isfinite(all.meanPx) && !std::isnan(maxMean)) maxMean = std::max(maxMean, all.meanPx);
      }
      const double measured = rec.metrics[kTotal].all.meanPx;
      result_.predictorErrorSamplePx = std::max(result_.predictorErrorSamplePx,
                                                std::abs(rec.predictedSample.totalPx() - measured));
      result_.predictorErrorBoundPx = std::max(result_.predictorErrorBoundPx,
                                               std::abs(rec.predictedBound.totalPx() - measured));
    }
  }

  const Scene& scene_;
  const CameraPath& path_;
  const SequenceSpec& spec_;
  const RunOptions& options_;
  SequenceResult result_;
  BaseState base_;
  FlowField gt_, di_, lf_, diIncremental_, lfIncremental_;
  Frame truth_;        ///< frame k ray traced, for the image metrics
  SplatResult splat_;  ///< the base splatted by the linearized flow
  std::vector<uint8_t> visibleSource_;  ///< 1 where splat_'s source is Visible in gt_
  // Reused by timeInterval().
  FlowField timingOut_;
  LinearizedFlow timingLf_;
  IncrementalDepthImageWarp timingDi_;
  IncrementalLinearizedFlow timingLfIncremental_;
  MetricsScratch scratch_;
  FrameDepthStore frameDepths_{kSearchDepthBudgetBytes};
};

/// Max per-frame total mean error of an open-loop run at interval N (early exit above
/// `limit`), ground truth without occlusion rays: the `all` set does not depend on occlusion.
double maxTotalErrorOpenLoop(const Scene& scene, const CameraPath& path, int interval, double limit,
                             FrameDepthStore& depthCache, PhaseProfile* profile) {
  const int frames = int(path.worldFromCamera.size());
  const Intrinsics& in = path.intrinsics;
  FlowField gt;
  MetricsScratch scratch;
  double worst = 0;
  for (int base = 0; base < frames; base += interval) {
    std::span<const float> depth = depthCache.find(base);
    std::vector<float> rendered;  // a frame past the store's budget lives for this base only
    if (depth.empty()) {
      ScopedPhase phase(profile, "search_render");
      rendered = render(scene, path.cameraAt(base), {.depthOnly = true}).depth;
      depth = depthCache.keep(base, rendered) ? depthCache.find(base) : std::span(rendered);
    }
    ScopedPhase phase(profile, "search_flow_metrics");
    const LinearizedFlow lfParams =
        linearize(in, depth, linearizationPoint(commandedMotion(path, base), interval));
    for (int k = base + 1; k < std::min(base + interval, frames); ++k) {
      const Motion p = relativeMotion(path, base, k);
      groundTruthFlow(
          in, depth,
          targetFromBase(path.worldFromCamera[size_t(base)], path.worldFromCamera[size_t(k)]), gt);
      // Only the all-set mean is used: the same sums as compareFlows, nothing else, with the
      // linearized flow evaluated row by row inside the pass instead of written out.
      const double m = meanEndpointErrorAllLinearized(gt, lfParams, p, depth, scratch);
      if (std::isfinite(m)) worst = std::max(worst, m);
      if (worst > limit) return worst;
    }
  }
  return worst;
}

/// longestIntervalUnder with a cache of frame depths (frame index -> depth) that it reads and
/// fills.
std::pair<int, bool> longestIntervalSearch(const Scene& scene, const CameraPath& path,
                                           double thresholdPx, FrameDepthStore& depthCache,
                                           PhaseProfile* profile);

}  // namespace

SequenceResult runSequence(const Scene& scene, const CameraPath& path, const SequenceSpec& spec,
                           const RunOptions& options) {
  SequenceRunner runner(scene, path, spec, options);
  SequenceResult result = runner.run();
  if (options.searchLongestInterval) {
    const auto [n, capped] = longestIntervalSearch(scene, path, options.searchThresholdPx,
                                                   runner.frameDepths(), options.profile);
    result.longestIntervalUnderThreshold = n;
    result.longestIntervalCapped = capped;
  }
  return result;
}

std::pair<int, bool> longestIntervalUnder(const Scene& scene, const CameraPath& path,
                                          double thresholdPx, PhaseProfile* profile) {
  FrameDepthStore depthCache(kSearchDepthBudgetBytes);
  return longestIntervalSearch(scene, path, thresholdPx, depthCache, profile);
}

namespace {

std::pair<int, bool> longestIntervalSearch(const Scene& scene, const CameraPath& path,
                                           double thresholdPx, FrameDepthStore& depthCache,
                                           PhaseProfile* profile) {
  const int frames = int(path.worldFromCamera.size());
  auto passes = [&](int n) {
    return maxTotalErrorOpenLoop(scene, path, n, thresholdPx, depthCache, profile) <= thresholdPx;
  };
  int good = 1, bad = 0;  // N = 1 warps nothing and always passes
  for (int n = 2;; n *= 2) {
    if (n >= frames) {
      if (passes(frames)) return {frames, true};
      bad = frames;
      break;
    }
    if (!passes(n)) {
      bad = n;
      break;
    }
    good = n;
  }
  while (bad - good > 1) {
    const int mid = (good + bad) / 2;
    (passes(mid) ? good : bad) = mid;
  }
  return {good, false};
}

}  // namespace

}  // namespace warpcheck
