#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/report.h>
#include <warpcheck/validate/report/report_pages.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace warpcheck {

namespace report {

std::string refreshText(const SequenceData& s) {
  if (s.closedLoop()) {
    return fmt::format("closed loop: refresh when the {} predictor's mean error exceeds {} px",
                       s.predictor.empty() ? "error" : s.predictor, shortText(s.thresholdPx));
  }
  if (std::isfinite(s.interval))
    return fmt::format("open loop: refresh every {} frames", s.interval);
  return s.policy.empty() ? "refresh policy not recorded" : s.policy;
}

}  // namespace report

namespace {

namespace fs = std::filesystem;
using namespace report;

/// Strips of the heatmap colour bar: more than the eye separates, few enough to stay small.
constexpr int kColourBarStrips = 64;

/// A file-name-safe form of a sequence name (letters, digits, '-' and '_'), unique in `used`.
std::string safeName(const std::string& name, std::set<std::string>& used) {
  std::string s;
  for (unsigned char c : name) s += (std::isalnum(c) || c == '-' || c == '_') ? char(c) : '_';
  if (s.empty()) s = "sequence";
  std::string unique = s;
  for (int k = 2; used.contains(unique); ++k) unique = fmt::format("{}_{}", s, k);
  used.insert(unique);
  return unique;
}

// ---- worst-frame images ------------------------------------------------------------------

void writeWorstFrameImages(const std::string& resultsDir, const std::string& reportDir,
                           SequenceOutput& out) {
  const SequenceData& s = *out.data;
  out.worstFramePath = fmt::format("sequences/{}/worst_frame.exr", s.name);
  const std::string exr = resultsDir + "/" + out.worstFramePath;
  if (!fs::is_regular_file(exr)) {
    out.notes.push_back(
        fmt::format("No worst-frame images: {} does not exist.", out.worstFramePath));
    return;
  }
  const report::WorstFrame w = report::readWorstFrame(exr);
  if (s.width > 0 && s.height > 0 && (w.width != s.width || w.height != s.height)) {
    throw InputError(exr, "data window",
                     fmt::format("image size {}x{} differs from the sequence's {}x{} in "
                                 "results.json",
                                 w.width, w.height, s.width, s.height));
  }
  out.hasWorstFrame = true;
  out.worstFrame = w.frame;
  out.worstBase = w.baseFrame;
  const auto& frames = s.column("frame");
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!w.frame.empty() && fmt::format("{}", frames[i]) == w.frame) {
      out.resultsTotalMeanPx = s.column("total_all_mean_px")[i];
      if (!s.column("hole_frac").empty()) out.resultsHoleFrac = s.column("hole_frac")[i];
    }
  }
  const std::string dir = "images/" + out.id;
  fs::create_directories(reportDir + "/" + dir);
  const auto file = [&](const char* name) { return dir + "/" + name; };

  if (w.hasFlows()) {
    out.error = report::errorStats(w);
    out.errorPng = file("error.png");
    report::writeErrorHeatmap(reportDir + "/" + out.errorPng, w, out.error);
    out.colourBarSvg = svg::renderColourBar({"endpoint error |lf \u2212 gt| (px)",
                                             report::viridisStrip(kColourBarStrips),
                                             out.error.scaleMaxPx, out.error.clipped});
    out.flowRadiusPx = report::flowMaxRadius(w);
    out.gtFlowPng = file("flow_gt.png");
    out.lfFlowPng = file("flow_lf.png");
    report::writeFlowImage(reportDir + "/" + out.gtFlowPng, w.width, w.height, w.gtU, w.gtV,
                           out.flowRadiusPx);
    report::writeFlowImage(reportDir + "/" + out.lfFlowPng, w.width, w.height, w.lfU, w.lfV,
                           out.flowRadiusPx);
  } else {
    out.notes.push_back(
        "The worst-frame EXR has no gt.u, gt.v, lf.u, lf.v channels: no error "
        "heatmap or flow images.");
  }
  const auto rgb = [&](const std::vector<float>& px, const char* name, std::string& target) {
    if (px.empty()) return;
    target = file(name);
    report::writeLinearRgb(reportDir + "/" + target, w.width, w.height, px);
  };
  rgb(w.baseRgb, "base.png", out.basePng);
  rgb(w.splatRgb, "splat.png", out.splatPng);
  rgb(w.frameRgb, "frame.png", out.framePng);
  if (!w.covered.empty()) {
    out.holesPng = file("holes.png");
    out.imageHoleFrac =
        report::writeHoleMask(reportDir + "/" + out.holesPng, w.width, w.height, w.covered);
  }
}

// ---- files ------------------------------------------------------------------------------

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Copies results-directory data files into report/data/ so the report folder stands alone.
bool copyData(const std::string& resultsDir, const std::string& reportDir, const char* name) {
  const std::string src = resultsDir + "/" + name;
  if (!fs::is_regular_file(src)) return false;
  writeFileAtomically(reportDir + "/data/" + name, readWholeFile(src));
  return true;
}

}  // namespace

void writeReport(const std::string& resultsDirIn, const std::string& shownDirIn) {
  std::string resultsDir = resultsDirIn;
  while (resultsDir.size() > 1 && resultsDir.back() == '/') resultsDir.pop_back();
  if (!fs::is_directory(resultsDir)) {
    throw InputError(resultsDir, "",
                     "not a directory (expected a results directory with "
                     "results.json)");
  }
  const std::string shownDir = shownDirIn.empty() ? resultsDir : shownDirIn;
  const ResultsData results = report::readResults(resultsDir + "/results.json");
  StagedDirectory staged(resultsDir + "/report", "DIR", reportEntries());
  const std::string reportDir = staged.path();
  for (const char* sub : {"", "/plots", "/images", "/data"}) {
    std::error_code ec;
    fs::create_directories(reportDir + sub, ec);
    if (ec) throw InputError(reportDir + sub, "", "cannot create directory: " + ec.message());
  }

  std::vector<SequenceOutput> outs;
  std::set<std::string> used;
  bool anyFlowImages = false;
  for (const SequenceData& s : results.sequences) {
    SequenceOutput o;
    o.data = &s;
    o.id = safeName(s.name, used);
    const svg::LinePlot plot = sequencePlot(s);
    o.refreshMarkers = plot.markers.front().x.size();
    o.plotSvg = svg::renderLinePlot(plot);
    o.plotFile = "plots/" + o.id + "_error.svg";
    writeFileAtomically(reportDir + "/" + o.plotFile, svg::svgDocument(o.plotSvg));
    outs.push_back(std::move(o));
  }
  // Each sequence's images (EXR read, PNG compression) on its own core: separate files.
  tbb::parallel_for(size_t(0), outs.size(),
                    [&](size_t k) { writeWorstFrameImages(resultsDir, reportDir, outs[k]); });
  for (const SequenceOutput& o : outs) anyFlowImages |= !o.gtFlowPng.empty();
  if (anyFlowImages) report::writeColourWheel(reportDir + "/images/colour_wheel.png", kWheelSize);

  const DofCharts charts{svg::renderBarChart(errorChart(results)),
                         svg::renderBarChart(gainChart(results))};
  writeFileAtomically(reportDir + "/plots/dof_error.svg", svg::svgDocument(charts.errorSvg));
  writeFileAtomically(reportDir + "/plots/dof_gain.svg", svg::svgDocument(charts.gainSvg));

  copyData(resultsDir, reportDir, "results.json");
  const DataCopies data{copyData(resultsDir, reportDir, "frames.csv"),
                        copyData(resultsDir, reportDir, "table3.csv")};

  writeFileAtomically(reportDir + "/summary.md", summaryMarkdown(results, shownDir, outs, data));
  writeFileAtomically(reportDir + "/index.html", indexHtml(results, shownDir, outs, charts, data));
  staged.commit();
}

}  // namespace warpcheck
