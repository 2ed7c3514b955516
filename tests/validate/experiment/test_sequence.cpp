// Sequences, refresh control, predictors and gains (issue 4; docs/design.md §3–§4), on the default
// scene at reduced resolution so the suite stays fast.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/validate/experiment/experiment.h>
#include <warpcheck/validate/experiment/experiment_runner.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/metrics/metrics.h>
#include <warpcheck/validate/experiment/sequence.h>

namespace warpcheck {
namespace {

/// The sample predictor's documented worst error on the Full flyby (docs/results.md, docs/validate-notes.md): measured
/// 0.037 px at 320x240 with stride 4; 0.05 px leaves room for the other resolutions used here.
constexpr double kPredictorErrorPx = 0.05;
/// Float evaluation of the models: errors of exactly linear motions stay below this.
constexpr double kFloatNoisePx = 1e-4;

class SequenceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(Scene::load(WARPCHECK_SOURCE_DIR "/scenes/hills.json"));
  }
  static void TearDownTestSuite() {
    delete scene_;
    scene_ = nullptr;
  }

  /// A shipped path at a reduced size (same horizontal field of view), cut to `frames`.
  static CameraPath path(const std::string& name, int width, int frames) {
    CameraPath p = loadCameraPath(WARPCHECK_SOURCE_DIR "/scenes/paths/" + name + ".json",
                                  [](double x, double y) { return scene_->terrainHeight(x, y); });
    const double scale = double(width) / p.intrinsics.width;
    p.intrinsics = Intrinsics::fromFocal(width, width * 3 / 4, p.intrinsics.fx * scale);
    p.worldFromCamera.resize(size_t(frames));
    p.frames = frames;
    return p;
  }

  static SequenceSpec openLoop(int interval) {
    SequenceSpec s;
    s.name = "test";
    s.refresh.kind = RefreshPolicy::Kind::Open;
    s.refresh.interval = interval;
    return s;
  }

  static RunOptions quick() {
    RunOptions o;
    o.occlusion = false;
    o.imageMetrics = false;
    o.timingRepeats = 1;
    return o;
  }

  static Scene* scene_;
};
Scene* SequenceTest::scene_ = nullptr;

TEST(OpsModel, PaperSection34CountsByHand) {
  // Tx alone, 19 warped frames: DI 19 x 22 = 418; LF 22 + 43 at the first frame, then one add
  // per frame for the single Tx scale factor: 65 + 18 = 83.
  IntervalOps tx;
  tx.warpedFrames = 19;
  tx.active[0] = true;
  EXPECT_EQ(depthImageWarpOps(tx), 418);
  EXPECT_EQ(linearizedFlowOps(tx), 83);
  EXPECT_DOUBLE_EQ(opsModelGain({tx}), 418.0 / 83.0);
  // Every DOF active and accelerated: adds capped at 8, plus 1 mul for Tx, Ty and 2 for the
  // others: 8 + 10 = 18 per later frame.
  IntervalOps all;
  all.warpedFrames = 11;
  all.active.fill(true);
  all.accelerated.fill(true);
  EXPECT_EQ(linearizedFlowOps(all), 65 + 10 * 18);
  IntervalOps none;
  EXPECT_TRUE(std::isnan(opsModelGain({none})));
  EXPECT_DOUBLE_EQ(paperRuleGain(20), 20.0 / 3.0);
}

TEST_F(SequenceTest, IntervalOneRendersEveryFrameAndHasNoLinearizationError) {
  const CameraPath p = path("tz", 80, 12);
  const SequenceResult r = runSequence(*scene_, p, openLoop(1), quick());
  ASSERT_EQ(r.bases.size(), 12u);
  for (const FrameRecord& f : r.frames) {
    EXPECT_TRUE(f.refreshed);
    EXPECT_EQ(f.metrics[kLinearization].all.meanPx, 0.0);
  }
  EXPECT_EQ(r.maxMeanPx[kLinearization], 0.0);
  EXPECT_DOUBLE_EQ(r.refreshAvg, 1.0);
}

TEST_F(SequenceTest, OpenLoopBasesAndRefreshAverage) {
  const CameraPath p = path("rz", 80, 25);
  const SequenceResult r = runSequence(*scene_, p, openLoop(10), quick());
  EXPECT_EQ(r.bases, (std::vector<int>{0, 10, 20}));
  EXPECT_DOUBLE_EQ(r.refreshAvg, 25.0 / 3.0);
  ASSERT_EQ(r.intervals.size(), 3u);
  EXPECT_EQ(r.intervals[0].warpedFrames, 9);
  EXPECT_EQ(r.intervals[2].warpedFrames, 4);
  EXPECT_TRUE(r.intervals[0].active[Motion::Wz]);
  EXPECT_FALSE(r.intervals[0].active[Motion::Tz]);
  for (const FrameRecord& f : r.frames) {
    EXPECT_EQ(f.refreshed, f.frame % 10 == 0);
    EXPECT_EQ(f.baseFrame, f.frame / 10 * 10);
  }
}

TEST_F(SequenceTest, LinearDofsHaveNoLinearizationErrorButTzDoes) {
  // Paper §3.3: Tx, Ty and Ωz enter the depth-image warp linearly.
  for (const char* name : {"tx", "ty", "rz"}) {
    const SequenceResult r = runSequence(*scene_, path(name, 80, 30), openLoop(15), quick());
    EXPECT_LT(r.maxMeanPx[kLinearization], kFloatNoisePx) << name;
  }
  // Pure translation: the ground truth and the depth-image warp agree (no rotation).
  const SequenceResult tx = runSequence(*scene_, path("tx", 80, 30), openLoop(15), quick());
  EXPECT_LT(tx.maxMeanPx[kSmallRotation], kFloatNoisePx);
  const SequenceResult tz = runSequence(*scene_, path("tz", 80, 30), openLoop(15), quick());
  EXPECT_GT(tz.maxMeanPx[kLinearization], 0.01);
  EXPECT_LT(tz.maxMeanPx[kSmallRotation], kFloatNoisePx);
  // Rz's error is all small-rotation error.
  const SequenceResult rz = runSequence(*scene_, path("rz", 80, 30), openLoop(15), quick());
  EXPECT_GT(rz.maxMeanPx[kSmallRotation], 100 * rz.maxMeanPx[kLinearization]);
}

TEST_F(SequenceTest, ErrorGrowsWithinAnIntervalAndIsParabolicForTz) {
  // Linearized at half the interval: the error is smallest near the middle (paper §4.1's
  // "parabolic errors") and largest at the ends.
  const SequenceResult r = runSequence(*scene_, path("tz", 160, 21), openLoop(20), quick());
  const auto lin = [&](int k) { return r.frames[size_t(k)].metrics[kLinearization].all.meanPx; };
  EXPECT_LT(lin(10), lin(1));
  EXPECT_LT(lin(10), lin(19));
  EXPECT_GT(lin(19), lin(15));
}

TEST_F(SequenceTest, LinearizationRuleMovesP0AndWhereTheErrorIsSmallest) {
  // Tz at constant velocity, open loop every 20 frames. "start": p0 is the identity exactly and
  // the linearization error grows through the interval; "end": p0 is the motion over the whole
  // interval (twice the half rule's, the velocity being constant) and the error shrinks
  // towards the interval's end; "half" is the default (the paper's rule).
  const CameraPath p = path("tz", 160, 21);
  SequenceSpec start = openLoop(20), end = openLoop(20);
  start.linearization = LinearizationRule::kStart;
  end.linearization = LinearizationRule::kEnd;
  const SequenceResult half = runSequence(*scene_, p, openLoop(20), quick());
  const SequenceResult s = runSequence(*scene_, p, start, quick());
  const SequenceResult e = runSequence(*scene_, p, end, quick());
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(s.frames[5].p0[i], 0.0) << i;
    EXPECT_NEAR(e.frames[5].p0[i], 2 * half.frames[5].p0[i], 1e-9 * std::abs(e.frames[5].p0[2]))
        << i;
  }
  EXPECT_LT(e.frames[5].p0[2], 0.0);  // flying forward: Tz < 0
  const auto lin = [](const SequenceResult& r, int k) {
    return r.frames[size_t(k)].metrics[kLinearization].all.meanPx;
  };
  EXPECT_LT(lin(s, 1), lin(s, 10));
  EXPECT_LT(lin(s, 10), lin(s, 19));
  EXPECT_LT(lin(e, 19), lin(e, 10));
  EXPECT_LT(lin(e, 10), lin(e, 1));
  // The ground truth and the depth-image warp do not depend on p0.
  EXPECT_EQ(s.frames[7].metrics[kSmallRotation].all.meanPx,
            e.frames[7].metrics[kSmallRotation].all.meanPx);
}

TEST_F(SequenceTest, ClosedLoopFullFlybyStaysUnderThresholdWithinPredictorError) {
  // Half resolution halves the pixel errors, so 0.25 px here corresponds to the paper's 0.5 px.
  SequenceSpec spec;
  spec.name = "Full";
  spec.refresh.kind = RefreshPolicy::Kind::Closed;
  spec.refresh.thresholdPx = 0.25;
  spec.refresh.initialInterval = 14;
  const SequenceResult r = runSequence(*scene_, path("full", 160, 120), spec, quick());
  EXPECT_GE(r.bases.size(), 4u);
  for (const FrameRecord& f : r.frames) {
    if (f.refreshed) continue;
    const double measured = f.metrics[kTotal].all.meanPx;
    EXPECT_LE(measured, spec.refresh.thresholdPx + kPredictorErrorPx) << "frame " << f.frame;
    EXPECT_NEAR(f.predictedSample.totalPx(), measured, kPredictorErrorPx) << "frame " << f.frame;
    // The refresh decision used the prediction: no warped frame was predicted over threshold.
    EXPECT_LE(f.predictedSample.totalPx(), spec.refresh.thresholdPx) << "frame " << f.frame;
  }
  EXPECT_LE(r.predictorErrorSamplePx, kPredictorErrorPx);
}

TEST_F(SequenceTest, PredictorsTrackTheMeasuredLinearizationError) {
  const CameraPath p = path("tz", 160, 16);
  const Frame base = render(*scene_, p.cameraAt(0), {.depthOnly = true});
  const Motion p0 = relativeMotion(p, 0, 6);
  const Motion pk = relativeMotion(p, 0, 15);
  const RefreshPredictor predictor(p.intrinsics, base.depth, p0, 4);
  ASSERT_GT(predictor.sampleCount(), 500u);
  FlowField di, lf, gt;
  depthImageWarp(p.intrinsics, base.depth, pk, di);
  evaluate(linearize(p.intrinsics, base.depth, p0), pk, lf);
  gt.allocate(di.width, di.height, WithMask::kYes);
  for (size_t n = 0; n < base.depth.size(); ++n) {
    if (std::isinf(base.depth[n])) gt.mask[n] = uint8_t(PixelClass::Sky);
  }
  MetricsScratch scratch;
  const double measured = compareFlows(di, lf, base.depth, gt.mask, scratch).all.meanPx;
  ASSERT_GT(measured, 0.02);
  EXPECT_NEAR(predictor.sample(pk).linearizationPx, measured, 0.1 * measured);
  // The second-order bound bounds the mean of the second-order term; at this distance from p0
  // the higher orders are small, so it stays above the measured error.
  EXPECT_GE(predictor.bound(pk).linearizationPx, measured);
  // No rotation, no small-rotation error.
  EXPECT_EQ(predictor.sample(pk).smallRotationPx, 0.0);
}

TEST_F(SequenceTest, CandidateFlowFilesAreJudgedAgainstTheGroundTruth) {
  // A "user warp" that is exactly the depth-image warp, delivered as Middlebury .flo files
  // for two of the pairs: its comparison must equal small_rotation (gt vs di) bit for bit.
  const CameraPath p = path("rx", 80, 8);
  const std::string dir =
      ::testing::TempDir() + "test_sequence-candidate-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const Frame base = render(*scene_, p.cameraAt(0), {.depthOnly = true});
  for (int k : {3, 5}) {
    FlowField di;
    depthImageWarp(p.intrinsics, base.depth, relativeMotion(p, 0, k), di);
    writeFlowFile(dir + "/000000-00000" + std::to_string(k) + ".flo", di);
  }
  SequenceSpec spec = openLoop(10);
  spec.candidateDir = dir;
  const SequenceResult r = runSequence(*scene_, p, spec, quick());
  int judged = 0;
  for (const FrameRecord& f : r.frames) {
    EXPECT_EQ(f.hasCandidate, f.frame == 3 || f.frame == 5) << f.frame;
    if (!f.hasCandidate) continue;
    ++judged;
    EXPECT_GT(f.metrics[kCandidate].all.meanPx, 0.0);
    EXPECT_EQ(f.metrics[kCandidate].all.meanPx, f.metrics[kSmallRotation].all.meanPx);
    EXPECT_EQ(f.metrics[kCandidate].noc.p95Px, f.metrics[kSmallRotation].noc.p95Px);
  }
  EXPECT_EQ(judged, 2);
  EXPECT_EQ(r.maxMeanPx[kCandidate], std::max(r.frames[3].metrics[kCandidate].all.meanPx,
                                              r.frames[5].metrics[kCandidate].all.meanPx));
  const SequenceResult none = runSequence(*scene_, p, openLoop(10), quick());
  EXPECT_TRUE(std::isnan(none.maxMeanPx[kCandidate]));
}

/// Every statistic of every comparison of every frame, as raw bits.
std::vector<uint64_t> metricBits(const SequenceResult& r) {
  std::vector<uint64_t> bits;
  for (const FrameRecord& f : r.frames) {
    for (int c = 0; c < kComparisonCount; ++c) {
      for (const auto& [name, v] : frameColumns(kComparisonNames[c], f.metrics[size_t(c)])) {
        uint64_t b;
        std::memcpy(&b, &v, sizeof b);
        bits.push_back(b);
      }
    }
    for (double v :
         {f.psnrDb, f.holeFraction, f.predictedSample.totalPx(), f.predictedBound.totalPx()}) {
      uint64_t b;
      std::memcpy(&b, &v, sizeof b);
      bits.push_back(b);
    }
  }
  return bits;
}

TEST_F(SequenceTest, BitIdenticalForOneAndTwoThreads) {
  const CameraPath p = path("full", 80, 24);
  SequenceSpec spec = openLoop(8);
  RunOptions o;
  o.timingRepeats = 1;  // occlusion rays and image metrics on
  std::vector<uint64_t> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = metricBits(runSequence(*scene_, p, spec, o));
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = metricBits(runSequence(*scene_, p, spec, o));
  }
  ASSERT_EQ(one.size(), two.size());
  EXPECT_TRUE(one == two);
}

TEST_F(SequenceTest, LongestIntervalSearchMatchesOpenLoopRuns) {
  const CameraPath p = path("tz", 80, 60);
  const double threshold = 0.5 / 4;  // quarter resolution
  const auto [n, capped] = longestIntervalUnder(*scene_, p, threshold);
  ASSERT_FALSE(capped);
  ASSERT_GT(n, 2);
  // The found N passes and N + 1 fails, checked by full open-loop runs.
  EXPECT_LE(runSequence(*scene_, p, openLoop(n), quick()).maxMeanPx[kTotal], threshold);
  EXPECT_GT(runSequence(*scene_, p, openLoop(n + 1), quick()).maxMeanPx[kTotal], threshold);
}

TEST_F(SequenceTest, SearchInsideARunReusesItsDepthsAndAgreesWithTheStandaloneSearch) {
  // With image metrics every frame is ray traced by the run; the search reads those depths
  // instead of rendering them again, and must find the same N.
  const CameraPath p = path("tz", 80, 60);
  RunOptions o = quick();
  o.imageMetrics = true;
  o.searchLongestInterval = true;
  o.searchThresholdPx = 0.5 / 4;
  PhaseProfile profile;
  o.profile = &profile;
  const SequenceResult r = runSequence(*scene_, p, openLoop(12), o);
  const auto [n, capped] = longestIntervalUnder(*scene_, p, o.searchThresholdPx);
  EXPECT_EQ(r.longestIntervalUnderThreshold, n);
  EXPECT_EQ(r.longestIntervalCapped, capped);
  for (const PhaseTime& t : profile.phases()) EXPECT_NE(t.name, "search_render");
}

TEST_F(SequenceTest, FusedSearchMeanEqualsTheMeanOfTheEvaluatedLinearizedFlow) {
  // The search's statistic, meanEndpointErrorAllLinearized, evaluates the linearized flow row by
  // row inside its pass; it must give the mean of the written-out flow bit for bit, and that of
  // compareFlows, on real frames (the Full flyby: every motion component, sky, out-of-frame
  // pixels) and on one and two threads.
  const CameraPath p = path("full", 160, 12);
  const Frame base = render(*scene_, p.cameraAt(0), {.depthOnly = true});
  const LinearizedFlow lin = linearize(p.intrinsics, base.depth, relativeMotion(p, 0, 5));
  MetricsScratch scratch;
  int compared = 0;
  for (int k : {1, 5, 11}) {
    FlowField gt, lf;
    groundTruthFlow(p.intrinsics, base.depth,
                    targetFromBase(p.worldFromCamera[0], p.worldFromCamera[size_t(k)]), gt);
    const Motion pk = relativeMotion(p, 0, k);
    evaluate(lin, pk, lf);
    const double written = meanEndpointErrorAll(gt, lf, base.depth, scratch);
    const double full = compareFlows(gt, lf, base.depth).all.meanPx;
    ASSERT_TRUE(std::isfinite(written) && written > 0) << "frame " << k;
    for (int threads : {1, 2}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
      const double fused = meanEndpointErrorAllLinearized(gt, lin, pk, base.depth, scratch);
      EXPECT_EQ(0, std::memcmp(&fused, &written, sizeof(double))) << "frame " << k;
      EXPECT_EQ(0, std::memcmp(&fused, &full, sizeof(double))) << "frame " << k;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 6);
  // A linearized flow of another size is refused.
  const LinearizedFlow small = linearize(
      Intrinsics::fromFocal(80, 60, p.intrinsics.fx / 2),
      std::vector<float>(80 * 60, 10.0f), Motion());
  FlowField gt;
  groundTruthFlow(p.intrinsics, base.depth, glm::dmat4(1.0), gt);
  EXPECT_THROW(meanEndpointErrorAllLinearized(gt, small, Motion(), base.depth, scratch),
               InputError);
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "test_sequence-" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Experiment, StrictValidationNamesFileAndJsonPath) {
  const std::string scenes = WARPCHECK_SOURCE_DIR "/scenes";
  const std::string good = "{\"scene\": \"" + scenes +
                           "/hills.json\", \"sequences\": [{\"path\": \"" + scenes +
                           "/paths/tx.json\"}]}";
  const ExperimentConfig c = loadExperiment(writeTemp("good.json", good));
  ASSERT_EQ(c.sequences.size(), 1u);
  EXPECT_EQ(c.sequences[0].name, "tx");
  EXPECT_EQ(c.sequences[0].refresh.interval, 20);

  struct Case {
    std::string text, where;
  };
  const std::vector<Case> cases = {
      {"{\"scene\": \"" + scenes + "/hills.json\", \"sequences\": [{\"path\": \"" + scenes +
           "/paths/tx.json\", \"bogus\": 1}]}",
       "/sequences/0/bogus"},
      {"{\"scene\": \"" + scenes + "/nope.json\", \"sequences\": []}", "/scene"},
      {"{\"scene\": \"" + scenes + "/hills.json\", \"sequences\": []}", "/sequences"},
      {"{\"scene\": \"" + scenes + "/hills.json\", \"sequences\": [{\"path\": \"" + scenes +
           "/paths/tx.json\", \"refresh\": {\"policy\": \"sometimes\"}}]}",
       "/sequences/0/refresh/policy"},
      {"{\"scene\": \"" + scenes + "/hills.json\", \"sequences\": [{\"path\": \"" + scenes +
           "/paths/tx.json\", \"refresh\": {\"interval\": 0}}]}",
       "/sequences/0/refresh/interval"},
      {"{\"scene\": \"" + scenes + "/hills.json\", \"sequences\": [{\"path\": \"" + scenes +
           "/paths/tx.json\", \"refresh\": {\"threshold_px\": -1}}]}",
       "/sequences/0/refresh/threshold_px"},
      // A name the OS refuses (ENAMETOOLONG) is an InputError, not a filesystem_error.
      {"{\"scene\": \"" + std::string(300, 'a') + "\", \"sequences\": []}", "/scene"},
      {"{\"scene\": \"" + scenes + "/hills.json\", \"sequences\": [{\"path\": \"" + scenes +
           "/paths/tx.json\", \"candidate\": \"" + std::string(300, 'b') + "\"}]}",
       "/sequences/0/candidate"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string file = writeTemp("bad" + std::to_string(i) + ".json", cases[i].text);
    try {
      loadExperiment(file);
      ADD_FAILURE() << "accepted case " << i;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.where(), cases[i].where) << e.what();
    }
  }
}

TEST(Experiment, ParsesFromJsonValueRelativeToItsFile) {
  const std::string file = WARPCHECK_SOURCE_DIR "/scenes/experiments/in-memory.json";
  const nlohmann::json j = {{"scene", "../hills.json"},
                            {"sequences", {{{"path", "../paths/tz.json"}, {"name", "Tz"}}}}};
  const ExperimentConfig c = parseExperiment(j, file);
  EXPECT_EQ(c.file, file);
  EXPECT_EQ(c.name, "in-memory");
  EXPECT_EQ(c.sceneFile, WARPCHECK_SOURCE_DIR "/scenes/hills.json");
  ASSERT_EQ(c.sequences.size(), 1u);
  EXPECT_EQ(c.sequences[0].pathFile, WARPCHECK_SOURCE_DIR "/scenes/paths/tz.json");
}

TEST(ExperimentRunner, ReportsProgressThroughItsCallbackAndDrawsNothing) {
  ExperimentConfig config =
      loadExperiment(WARPCHECK_SOURCE_DIR "/tests/cases/paper-small/experiment.json");
  config.frameLimit = 2;
  config.sequences.resize(2);  // Tx, Ty
  struct Call {
    std::string label;
    long long done, total;
  };
  std::vector<Call> calls;
  runExperiment(config, "test", [&](const std::string& label, long long done, long long total) {
    calls.push_back({label, done, total});
  });
  ASSERT_FALSE(calls.empty());
  for (size_t i = 1; i < calls.size(); ++i) EXPECT_GE(calls[i].done, calls[i - 1].done);
  for (const Call& c : calls) EXPECT_EQ(c.total, 4);
  EXPECT_EQ(calls.front().label, "paper-small [Tx]");
  EXPECT_EQ(calls.back().label, "paper-small [Ty]");
  EXPECT_EQ(calls.back().done, 4);
}

}  // namespace
}  // namespace warpcheck
