#include <fmt/format.h>
#include <fmt/ranges.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/validate/report/validation_report.h>
#include <warpcheck/validate/report/validation_writer.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <warpcheck/validate/report/number_text.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

using report::roundTripText;

/// The motion columns, named as in frames.csv (docs/design.md §5).
constexpr const char* kMotionColumns[] = {"p_tx", "p_ty", "p_tz", "p_rx", "p_ry", "p_rz"};

nlohmann::ordered_json jnum(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

/// (gate stat name, value) of an ok pair, in validationCsvHeader() order after the motion.
std::vector<std::pair<std::string, double>> pairStats(const PairValidation& pair,
                                                      WarpProduct product) {
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& name : gateStatNames(product))
    out.emplace_back(name, pairStat(pair, name));
  return out;
}

/// Per pair of an image warp, per set: the counts and the MSE behind the statistics (the MSE
/// stays finite where PSNR is +inf, which JSON writes as null).
nlohmann::ordered_json imageSetCounts(const ImageMetrics& m) {
  nlohmann::ordered_json j;
  for (int s = 0; s < 3; ++s) {
    const ImageSetStats& st = m.set(s);
    j[std::string(kImageSetNames[s])] = {{"pixels", st.pixels},
                                         {"holes", st.holes},
                                         {"ssim_pixels", st.ssimPixels},
                                         {"mse", jnum(st.mse)}};
    // The covisible pixels no base pixel centre lands on (docs/validate-your-warp.md).
    if (s == 1) j["covisible"]["unreached"] = st.unreached;
  }
  return j;
}

}  // namespace

std::vector<std::string> validationCsvHeader(WarpProduct product) {
  std::vector<std::string> h = {"base", "target", "offset", "status"};
  for (const char* c : kMotionColumns) h.emplace_back(c);
  for (const std::string& name : gateStatNames(product)) {
    // The image statistics are named as they are (image_…), the flow ones candidate_<set>_….
    h.push_back(product == WarpProduct::kImage ? name : fmt::format("candidate_{}", name));
  }
  return h;
}

std::string validationCsv(const ValidationResult& result) {
  std::string text = fmt::format("{}\n", fmt::join(validationCsvHeader(result.product), ","));
  const size_t statCount = gateStatNames(result.product).size();
  for (const PairValidation& pair : result.pairs) {
    text += fmt::format("{},{},{},{}", pair.base, pair.target, pair.target - pair.base,
                        warpStatusName(pair.status));
    for (int i = 0; i < 6; ++i) text += fmt::format(",{}", roundTripText(pair.p[i]));
    if (pair.status == WarpStatus::kOk) {
      for (const auto& [name, value] : pairStats(pair, result.product))
        text += fmt::format(",{}", roundTripText(value));
    } else {
      text += std::string(statCount, ',');
    }
    text += "\n";
  }
  return text;
}

std::string validationJson(const ValidationResult& result, const std::vector<Gate>& gates,
                           const GateVerdict& verdict) {
  nlohmann::ordered_json j;
  j["format"] = kValidationFormat;
  j["version"] = kValidationVersion;
  j["warpcheck_version"] = WARPCHECK_VERSION;
  j["conventions"] = conventionsText();
  j["dataset"] = result.dataset;
  j["candidate"] = {{"name", result.candidateName},
                    {"description", result.candidateDescription},
                    {"product", result.product == WarpProduct::kImage ? "image" : "flow"}};
  if (result.product == WarpProduct::kImage) j["scene_file"] = result.sceneFile;

  // Summary over the ok pairs: per statistic the mean and the extremes of its finite values,
  // and how many ok pairs had none (NaN: an empty set or no estimate at all).
  nlohmann::ordered_json summary;
  summary["pairs"] = result.pairs.size();
  summary["ok"] = result.ok;
  summary["missing"] = result.missing;
  summary["failed"] = result.failed;
  summary["timeout"] = result.timeout;
  nlohmann::ordered_json stats;
  for (const std::string& name : gateStatNames(result.product)) {
    double sum = 0, lo = INFINITY, hi = -INFINITY;
    int finite = 0, nan = 0;
    for (const PairValidation& pair : result.pairs) {
      if (pair.status != WarpStatus::kOk) continue;
      const double v = pairStat(pair, name);
      if (!std::isfinite(v)) {
        ++nan;
        continue;
      }
      ++finite;
      sum += v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    stats[name] = {{"mean", jnum(finite ? sum / finite : NAN)},
                   {"min", jnum(finite ? lo : NAN)},
                   {"max", jnum(finite ? hi : NAN)},
                   {"non_finite_pairs", nan}};
  }
  summary["stats"] = std::move(stats);
  j["summary"] = std::move(summary);

  nlohmann::ordered_json sequences = nlohmann::ordered_json::array();
  const HeadlineStat headline = headlineStat(result.product);
  for (const SequenceSummary& seq : sequenceSummaries(result)) {
    sequences.push_back({{"base", seq.base},
                         {"pairs", seq.pairs},
                         {"ok", seq.ok},
                         {"missing", seq.missing},
                         {"failed", seq.failed},
                         {"timeout", seq.timeout},
                         {"stat", headline.name},
                         {"mean", jnum(seq.mean)},
                         {"worst", jnum(seq.worst)},
                         {"worst_target", seq.worstTarget < 0
                                              ? nlohmann::ordered_json()
                                              : nlohmann::ordered_json(seq.worstTarget)}});
    if (result.product == WarpProduct::kFlow) {
      sequences.back()["all_mean_px_max"] = jnum(seq.allMeanMax);
    }
  }
  j["sequences"] = std::move(sequences);

  nlohmann::ordered_json gateList = nlohmann::ordered_json::array();
  for (const Gate& g : gates) {
    gateList.push_back(
        {{"stat", g.stat}, {"kind", g.above ? "fail_above" : "fail_below"}, {"bound", g.bound}});
  }
  j["gates"] = {{"bounds", std::move(gateList)},
                {"crossed", verdict.crossed},
                {"crossings", verdict.crossings},
                {"summary", verdict.summary}};

  nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
  for (const PairValidation& pair : result.pairs) {
    nlohmann::ordered_json r;
    r["base"] = pair.base;
    r["target"] = pair.target;
    r["offset"] = pair.target - pair.base;
    r["status"] = warpStatusName(pair.status);
    r["p"] = nlohmann::ordered_json::array();
    for (int i = 0; i < 6; ++i) r["p"].push_back(pair.p[i]);
    r["file"] = pair.file;
    r["message"] = pair.message;
    if (pair.status == WarpStatus::kOk) {
      nlohmann::ordered_json s;
      for (const auto& [name, value] : pairStats(pair, result.product)) s[name] = jnum(value);
      r["candidate"] = std::move(s);
      if (result.product == WarpProduct::kImage) {
        r["image_sets"] = imageSetCounts(pair.image);
      } else {
        r["count_all"] = pair.metrics.all.count;
        r["count_noc"] = pair.metrics.noc.count;
        r["no_estimate_all"] = pair.metrics.all.missing;
        r["no_estimate_noc"] = pair.metrics.noc.missing;
      }
    }
    pairs.push_back(std::move(r));
  }
  j["pairs"] = std::move(pairs);
  return j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void checkValidationOut(const std::string& outDir) { checkDatasetDirectory(outDir); }

std::string defaultValidationOut(const std::string& datasetDir, const std::string& warpName) {
  // The default stays inside the dataset: a validation/ that is a link would send it elsewhere.
  const std::string parent = datasetDir + "/validation";
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(parent, ec))) {
    throw InputError(parent, "--out",
                     symlinkProblem(parent) + "; or give --out to write the results there");
  }
  return parent + "/" + warpName;
}

std::vector<std::string> validationEntries() { return {"pairs.csv", "results.json", "report"}; }

void writeValidationFiles(const std::string& dir, const ValidationResult& result,
                          const std::vector<Gate>& gates, const GateVerdict& verdict,
                          ValidationReport report) {
  writeFileAtomically(dir + "/pairs.csv", validationCsv(result));
  writeFileAtomically(dir + "/results.json", validationJson(result, gates, verdict));
  if (report == ValidationReport::kNo) return;
  const std::string reportDir = dir + "/report";
  fs::create_directories(reportDir);
  report::writeValidationReport(reportDir, result, gates, verdict);
}

void writeValidation(const std::string& outDir, const ValidationResult& result,
                     const std::vector<Gate>& gates, const GateVerdict& verdict,
                     ValidationReport report) {
  StagedDirectory staged(outDir, "--out", validationEntries());
  writeValidationFiles(staged.path(), result, gates, verdict, report);
  staged.commit();
}

}  // namespace warpcheck
