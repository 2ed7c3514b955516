#pragma once
/// The pages of the report (internal to validate/report): what writeReport (report.cpp)
/// gathers per sequence, and the charts (report_charts.cpp), index.html (report_html.cpp) and
/// summary.md (report_markdown.cpp) made from it.
#include <warpcheck/validate/report/report_images.h>
#include <warpcheck/validate/report/report_results.h>
#include <warpcheck/validate/report/report_svg.h>

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck::report {

/// What the report writes for one sequence, relative to report/.
struct SequenceOutput {
  const SequenceData* data = nullptr;
  std::string id;                 ///< file-safe name, also the HTML anchor "seq-<id>"
  std::string plotFile, plotSvg;  ///< plots/<id>_error.svg and its inline element
  size_t refreshMarkers = 0;
  // Worst frame (present only when the EXR exists).
  bool hasWorstFrame = false;
  std::string worstFramePath;  ///< the EXR, relative to the results directory
  std::string worstFrame, worstBase;
  double resultsTotalMeanPx = NAN, resultsHoleFrac = NAN;
  ErrorImageStats error;
  std::string errorPng, colourBarSvg;
  double flowRadiusPx = NAN;
  std::string gtFlowPng, lfFlowPng;
  std::string basePng, splatPng, framePng, holesPng;
  double imageHoleFrac = NAN;
  std::vector<std::string> notes;
};

/// Side of the colour-wheel legend PNG (written by report.cpp, sized in index.html).
inline constexpr int kWheelSize = 129;

/// Which data files the report copied into report/data/ (results.json always).
struct DataCopies {
  bool frames = false, table3 = false;
};

/// The two per-DOF bar charts, as inline SVG elements.
struct DofCharts {
  std::string errorSvg, gainSvg;
};

inline std::string esc(std::string_view s) { return svg::escapeXml(s); }

/// The report's style sheet, shared by the run report and the validation report.
const char* reportCss();

/// "open loop: refresh every N frames" or the closed-loop rule, for captions and facts.
std::string refreshText(const SequenceData& s);

/// The per-frame error plot of one sequence, with its refreshes as stars (paper Figs. 3-6).
svg::LinePlot sequencePlot(const SequenceData& s);
/// Max per-frame mean error per sequence: the total and its two parts, the paper's beside.
svg::BarChart errorChart(const ResultsData& r);
/// Gains per sequence, by name, the paper's beside.
svg::BarChart gainChart(const ResultsData& r);

std::string indexHtml(const ResultsData& r, const std::string& resultsDir,
                      const std::vector<SequenceOutput>& outs, const DofCharts& charts,
                      DataCopies data);
std::string summaryMarkdown(const ResultsData& r, const std::string& resultsDir,
                            const std::vector<SequenceOutput>& outs, DataCopies data);

}  // namespace warpcheck::report
