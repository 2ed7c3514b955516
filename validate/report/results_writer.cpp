#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/validate/report/csv_text.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/results_writer.h>
#include <warpcheck/validate/report/table3_columns.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

namespace warpcheck {

namespace {

using report::roundTripText;

nlohmann::json jnum(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json motionJson(const Motion& m) {
  return nlohmann::json::array({m[0], m[1], m[2], m[3], m[4], m[5]});
}

std::string policyName(const RefreshPolicy& r) {
  return r.kind == RefreshPolicy::Kind::Open ? "open" : "closed";
}

std::vector<std::string> csvHeader() {
  std::vector<std::string> h = {"sequence", "frame", "base_frame", "refreshed"};
  for (const char* c : kComparisonNames)
    for (std::string_view set : kSetNames)
      for (std::string_view stat : kStatNames) h.push_back(columnName(c, set, stat));
  for (const char* extra : {"predicted_sample_total_px",
                            "predicted_bound_total_px",
                            "predicted_linearization_px",
                            "predicted_small_rotation_px",
                            "psnr_db",
                            "hole_frac",
                            "count_visible",
                            "count_occluded",
                            "count_out_of_frame",
                            "count_behind",
                            "count_sky",
                            "total_all_max_i",
                            "total_all_max_j",
                            "p_tx",
                            "p_ty",
                            "p_tz",
                            "p_rx",
                            "p_ry",
                            "p_rz",
                            "gt_s",
                            "di_s",
                            "di_incremental_s",
                            "lf_s",
                            "lf_incremental_s"}) {
    h.push_back(extra);
  }
  for (std::string_view set : kSetNames) h.push_back(columnName("candidate", set, "density"));
  return h;
}

void appendFrameRow(std::string& out, const SequenceResult& seq, const FrameRecord& r) {
  std::vector<std::string> cells = {seq.spec.name, std::to_string(r.frame),
                                    std::to_string(r.baseFrame), r.refreshed ? "1" : "0"};
  for (int c = 0; c < kComparisonCount; ++c) {
    const bool present = c != kCandidate || r.hasCandidate;
    for (const auto& [name, value] : frameColumns(kComparisonNames[c], r.metrics[size_t(c)])) {
      cells.push_back(present ? roundTripText(value) : "");
    }
  }
  for (double v :
       {r.predictedSample.totalPx(), r.predictedBound.totalPx(), r.predictedSample.linearizationPx,
        r.predictedSample.smallRotationPx, r.psnrDb, r.holeFraction}) {
    cells.push_back(roundTripText(v));
  }
  const MaskCounts& n = r.metrics[kTotal].counts;
  for (size_t c : {n.visible, n.occluded, n.outOfFrame, n.behind, n.sky}) {
    cells.push_back(std::to_string(c));
  }
  cells.push_back(std::to_string(r.metrics[kTotal].all.maxI));
  cells.push_back(std::to_string(r.metrics[kTotal].all.maxJ));
  for (int i = 0; i < 6; ++i) cells.push_back(roundTripText(r.p[i]));
  for (double v : {r.groundTruthS, r.diS, r.diIncrementalS, r.lfS, r.lfIncrementalS}) {
    cells.push_back(roundTripText(v));
  }
  const FrameMetrics& candidate = r.metrics[kCandidate];
  for (const FlowStats* set : {&candidate.all, &candidate.noc}) {
    cells.push_back(r.hasCandidate ? roundTripText(estimateDensity(*set)) : "");
  }
  out += report::csvRow(cells);
}

nlohmann::json perFrameArrays(const SequenceResult& seq) {
  // Every array has one entry per frame; a candidate's entries are null where it was not
  // judged (no file for the pair, or a refresh frame). Without any candidate file its arrays
  // are left out.
  const bool anyCandidate = std::any_of(seq.frames.begin(), seq.frames.end(),
                                        [](const FrameRecord& r) { return r.hasCandidate; });
  nlohmann::json a;
  for (const FrameRecord& r : seq.frames) {
    a["frame"].push_back(r.frame);
    a["base_frame"].push_back(r.baseFrame);
    a["refreshed"].push_back(r.refreshed);
    for (int c = 0; c < kComparisonCount; ++c) {
      if (c == kCandidate && !anyCandidate) continue;
      const bool judged = c != kCandidate || r.hasCandidate;
      const auto entry = [judged](nlohmann::json v) { return judged ? v : nlohmann::json(); };
      const FrameMetrics& m = r.metrics[size_t(c)];
      for (const auto& [name, value] : frameColumns(kComparisonNames[c], m)) {
        a[name].push_back(entry(jnum(value)));
      }
      // Where the largest error is (pixel column i, row j; -1 for an empty set).
      a[columnName(kComparisonNames[c], "all", "max_i")].push_back(entry(m.all.maxI));
      a[columnName(kComparisonNames[c], "all", "max_j")].push_back(entry(m.all.maxJ));
      a[columnName(kComparisonNames[c], "noc", "max_i")].push_back(entry(m.noc.maxI));
      a[columnName(kComparisonNames[c], "noc", "max_j")].push_back(entry(m.noc.maxJ));
      if (c == kCandidate) {
        a[columnName("candidate", "all", "density")].push_back(entry(jnum(estimateDensity(m.all))));
        a[columnName("candidate", "noc", "density")].push_back(entry(jnum(estimateDensity(m.noc))));
      }
    }
    // Pixels per mask class of the ground truth (docs/design.md §5 classes).
    const MaskCounts& n = r.metrics[kTotal].counts;
    a["count_visible"].push_back(n.visible);
    a["count_occluded"].push_back(n.occluded);
    a["count_out_of_frame"].push_back(n.outOfFrame);
    a["count_behind"].push_back(n.behind);
    a["count_sky"].push_back(n.sky);
    a["predicted_sample_total_px"].push_back(jnum(r.predictedSample.totalPx()));
    a["predicted_bound_total_px"].push_back(jnum(r.predictedBound.totalPx()));
    a["psnr_db"].push_back(jnum(r.psnrDb));
    a["hole_frac"].push_back(jnum(r.holeFraction));
    a["p"].push_back(motionJson(r.p));
    a["p0"].push_back(motionJson(r.p0));
  }
  return a;
}

nlohmann::json sequenceJson(const SequenceResult& s) {
  nlohmann::json j;
  j["name"] = s.spec.name;
  j["path"] = s.spec.pathFile;
  j["refresh"] = {
      {"policy", policyName(s.spec.refresh)},
      {"interval", s.spec.refresh.interval},
      {"threshold_px", s.spec.refresh.thresholdPx},
      {"predictor",
       s.spec.refresh.predictor == RefreshPolicy::Predictor::Sample ? "sample" : "bound"},
      {"sample_stride_px", s.spec.refresh.sampleStridePx}};
  j["width"] = s.width;
  j["height"] = s.height;
  j["fps"] = s.fps;
  j["frames"] = s.frames.size();
  j["bases"] = s.bases;
  j["refresh_avg"] = s.refreshAvg;
  for (int c = 0; c < kComparisonCount; ++c) {
    j["max_mean_px"][kComparisonNames[c]] = jnum(s.maxMeanPx[size_t(c)]);
  }
  j["gains"] = {{"ops_model", jnum(s.gains.opsModel)},
                {"measured", jnum(s.gains.measured)},
                {"measured_vs_incremental_di", jnum(s.gains.measuredVsIncrementalDi)}};
  j["timings_s"] = {{"depth_image_warp", s.timings.depthImageWarpS},
                    {"incremental_depth_image_warp", s.timings.incrementalDepthImageWarpS},
                    {"linearized_flow", s.timings.linearizedFlowS},
                    {"incremental_linearized_flow", s.timings.incrementalLinearizedFlowS}};
  j["fallback_rays"] = s.fallback.hits;
  j["fallback_traced_rays"] = s.fallback.traced;
  j["predictor_max_abs_error_px"] = {{"sample", s.predictorErrorSamplePx},
                                     {"bound", s.predictorErrorBoundPx}};
  if (s.longestIntervalUnderThreshold > 0) {
    j["longest_interval_under_threshold"] = {
        {"frames", s.longestIntervalUnderThreshold},
        {"capped_by_sequence_length", s.longestIntervalCapped}};
  }
  if (s.spec.hasPaperValues) {
    j["paper"] = {{"refresh", s.spec.paperRefresh},
                  {"max_mse_px", s.spec.paperMaxMsePx},
                  {"gain", s.spec.paperGain}};
  }
  j["per_frame"] = perFrameArrays(s);
  return j;
}

/// sequences/<name>/worst_frame.exr: the flows, images and masks of the worst frame.
void writeWorstFrame(const std::string& dir, const SequenceResult& s) {
  const WorstFrame& w = s.worst;
  if (w.frame < 0) return;
  const size_t n = w.gt.pixelCount();
  std::vector<float> mask(n), covered(w.covered.size());
  for (size_t i = 0; i < n; ++i) mask[i] = w.gt.mask.empty() ? 0.0f : float(w.gt.mask[i]);
  for (size_t i = 0; i < covered.size(); ++i) covered[i] = float(w.covered[i]);
  std::vector<ExrChannelOut> ch = {
      {"gt.u", ExrSampleType::Float, w.gt.u.data()}, {"gt.v", ExrSampleType::Float, w.gt.v.data()},
      {"di.u", ExrSampleType::Float, w.di.u.data()}, {"di.v", ExrSampleType::Float, w.di.v.data()},
      {"lf.u", ExrSampleType::Float, w.lf.u.data()}, {"lf.v", ExrSampleType::Float, w.lf.v.data()},
      {"mask", ExrSampleType::Float, mask.data()}};
  const auto addRgb = [&](const char* prefix, const std::vector<float>& rgb) {
    if (rgb.size() != 3 * n) return;
    for (int c = 0; c < 3; ++c) {
      ch.push_back({fmt::format("{}.{}", prefix, "RGB"[c]), ExrSampleType::Float, rgb.data() + c,
                    nullptr, 3});
    }
  };
  addRgb("base", w.baseRgb);
  addRgb("frame", w.frameRgb);
  addRgb("splat", w.splatRgb);
  if (covered.size() == n) ch.push_back({"covered", ExrSampleType::Float, covered.data()});
  ExrAttributes attrs;
  attrs.ints = {{"frame", w.frame}, {"base_frame", w.baseFrame}};
  attrs.strings = {{"conventions", conventionsText()}, {"sequence", s.spec.name}};
  const std::string seqDir = dir + "/sequences/" + s.spec.name;
  std::filesystem::create_directories(seqDir);
  writeExrChannels(seqDir + "/worst_frame.exr", w.gt.width, w.gt.height, attrs, ch);
}

}  // namespace

std::string framesCsv(const std::vector<SequenceResult>& results) {
  std::string out = report::csvRow(csvHeader());
  for (const SequenceResult& s : results)
    for (const FrameRecord& r : s.frames) appendFrameRow(out, s, r);
  return out;
}

/// The `--profile` phase breakdown (docs/performance.md): seconds per phase, the wall time and
/// the part of it no phase covers.
nlohmann::json profileJson(const RunMetadata& meta) {
  nlohmann::json phases = nlohmann::json::array();
  double covered = 0;
  for (const PhaseTime& p : meta.phases) {
    phases.push_back({{"phase", p.name}, {"seconds", p.seconds}, {"calls", p.calls}});
    covered += p.seconds;
  }
  return {{"phases", phases},
          {"wall_seconds", meta.wallSeconds},
          {"unaccounted_seconds", meta.wallSeconds - covered}};
}

std::string resultsJson(const ExperimentConfig& c, const std::vector<SequenceResult>& results,
                        const RunMetadata& meta) {
  nlohmann::json j;
  j["format"] = "warpcheck-results";
  j["version"] = 1;
  j["metadata"] = {{"warpcheck_version", meta.warpcheckVersion},
                   {"git_commit", meta.gitCommit},
                   {"machine", meta.machine},
                   {"date", meta.date},
                   {"command", meta.command},
                   {"wall_seconds", meta.wallSeconds},
                   {"conventions", conventionsText()}};
  nlohmann::json config = {{"file", c.file},
                           {"name", c.name},
                           {"scene", c.sceneFile},
                           {"occlusion", c.occlusion},
                           {"image_metrics", c.imageMetrics},
                           {"timing_repeats", c.timingRepeats},
                           {"search_longest_interval", c.searchLongestInterval},
                           {"frame_limit", c.frameLimit}};
  if (c.widthOverride > 0) config["resolution"] = {c.widthOverride, c.heightOverride};
  j["config"] = config;
  j["timing_method"] =
      "std::chrono::steady_clock around each model's warp passes over every interval of the "
      "sequence (setup included for the linearized flow), minimum of timing_repeats runs, "
      "summed over intervals; timings vary between runs, every error metric is bit-identical";
  j["sequences"] = nlohmann::json::array();
  ExactFallbackCounts fallback;
  for (const SequenceResult& s : results) {
    j["sequences"].push_back(sequenceJson(s));
    fallback += s.fallback;
  }
  j["fallback_rays"] = fallback.hits;
  j["fallback_traced_rays"] = fallback.traced;
  if (!meta.phases.empty()) j["profile"] = profileJson(meta);
  return j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

const std::vector<std::string>& resultsEntries() {
  static const std::vector<std::string> names = {"results.json", "frames.csv", "table3.csv",
                                                 "sequences", "report"};
  return names;
}

void writeResults(const std::string& dir, const ExperimentConfig& config,
                  const std::vector<SequenceResult>& results, const RunMetadata& meta,
                  Table3File table3) {
  std::filesystem::create_directories(dir);
  writeFileAtomically(dir + "/results.json", resultsJson(config, results, meta));
  writeFileAtomically(dir + "/frames.csv", framesCsv(results));
  if (table3 == Table3File::kWrite)
    writeFileAtomically(dir + "/table3.csv", report::table3Csv(report::table3Rows(results)));
  // One file per sequence, each compressed on its own core (ZIP is most of the write time);
  // their common parent first, so that no two threads race to create it.
  if (std::any_of(results.begin(), results.end(),
                  [](const SequenceResult& s) { return s.worst.frame >= 0; }))
    std::filesystem::create_directories(dir + "/sequences");
  tbb::parallel_for(size_t(0), results.size(), [&](size_t k) { writeWorstFrame(dir, results[k]); });
}

}  // namespace warpcheck
