#include <fmt/format.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/report_pages.h>

namespace warpcheck::report {

namespace {

namespace oi = svg::okabe_ito;

/// Per-sequence plots span the page: a 200-frame sequence needs the room.
constexpr int kSequencePlotWidth = 1140;
/// Width of each per-DOF bar chart: two fit side by side in the 1180 px page.
constexpr int kChartWidth = 575;

std::vector<std::string> categories(const ResultsData& r) {
  std::vector<std::string> c;
  for (const SequenceData& s : r.sequences) c.push_back(s.name);
  return c;
}

template <class Fn>
std::vector<double> perSequence(const ResultsData& r, Fn fn) {
  std::vector<double> v;
  for (const SequenceData& s : r.sequences) v.push_back(fn(s));
  return v;
}

svg::BarSeries paperSeries(const ResultsData& r, std::string key, double PaperValues::*field) {
  return {std::move(key), "paper (Table 3)",
          perSequence(r, [&](const SequenceData& s) { return s.paper ? (*s.paper).*field : NAN; }),
          "#FFFFFF", oi::kBlack};
}

/// An empty bar chart with one group of bars per sequence.
svg::BarChart perSequenceChart(const ResultsData& r, std::string title, std::string yLabel) {
  svg::BarChart c;
  c.title = std::move(title);
  c.width = kChartWidth;
  c.xLabel = "sequence";
  c.yLabel = std::move(yLabel);
  c.categories = categories(r);
  return c;
}

}  // namespace

svg::LinePlot sequencePlot(const SequenceData& s) {
  svg::LinePlot plot;
  plot.title = fmt::format("{}: per-frame mean endpoint error", s.name);
  plot.xLabel = "frame";
  plot.yLabel = "mean endpoint error, set all (px)";
  plot.width = kSequencePlotWidth;
  std::vector<double> frames = s.column("frame");
  const auto add = [&](const std::string& column, const std::string& key, const std::string& label,
                       const char* colour, const char* dash, double width) {
    if (s.column(column).empty()) return;
    plot.series.push_back({key, label, frames, s.column(column), colour, dash, width});
  };
  add("total_all_mean_px", "total", "total: truth vs linearized flow", oi::kBlue, "", 2.2);
  add("small_rotation_all_mean_px", "small_rotation", "part: small rotation (truth vs DI warp)",
      oi::kOrange, "7 4", 1.6);
  add("linearization_all_mean_px", "linearization", "part: linearization (DI warp vs LF)",
      oi::kBluishGreen, "2 3", 1.8);
  add("candidate_all_mean_px", "candidate", "candidate: truth vs your warp", oi::kReddishPurple, "",
      1.6);
  if (s.closedLoop()) {
    add("predicted_sample_total_px", "predicted_sample",
        "predicted total (sampled DI warp, one frame ahead)", oi::kReddishPurple, "9 3 2 3", 1.6);
    if (s.predictor == "bound") {
      add("predicted_bound_total_px", "predicted_bound", "predicted total (analytic bound)",
          oi::kSkyBlue, "4 2", 1.6);
    }
    if (std::isfinite(s.thresholdPx)) {
      plot.references.push_back(
          {fmt::format("refresh threshold {} px", shortText(s.thresholdPx)), s.thresholdPx});
    }
  }
  svg::Markers stars;
  stars.label = "refresh (new base frame ray traced)";
  const auto& refreshed = s.column("refreshed");
  const auto& total = s.column("total_all_mean_px");
  for (size_t i = 0; i < refreshed.size(); ++i) {
    if (refreshed[i] != 1.0) continue;
    stars.x.push_back(frames[i]);
    stars.y.push_back(total[i]);
  }
  plot.markers.push_back(stars);
  return plot;
}

svg::BarChart errorChart(const ResultsData& r) {
  svg::BarChart c = perSequenceChart(r, "Max per-frame mean error per sequence",
                                     "max mean endpoint error, set all (px)");
  c.series.push_back({"total", "total (truth vs LF)",
                      perSequence(r, [](const SequenceData& s) { return s.maxMean("total"); }),
                      oi::kBlue});
  c.series.push_back(
      {"small_rotation", "small-rotation part",
       perSequence(r, [](const SequenceData& s) { return s.maxMean("small_rotation"); }),
       oi::kOrange});
  c.series.push_back(
      {"linearization", "linearization part",
       perSequence(r, [](const SequenceData& s) { return s.maxMean("linearization"); }),
       oi::kBluishGreen});
  if (r.anyPaperValues()) c.series.push_back(paperSeries(r, "paper", &PaperValues::maxMsePx));
  return c;
}

svg::BarChart gainChart(const ResultsData& r) {
  svg::BarChart c = perSequenceChart(r, "Computational gain per sequence",
                                     "gain over the depth-image warp (\u00D7)");
  c.series.push_back({"ops_model", "operation count model (paper \u00A73.4)",
                      perSequence(r, [](const SequenceData& s) { return s.gainOpsModel; }),
                      oi::kBlue});
  c.series.push_back({"measured", "measured time vs DI warp",
                      perSequence(r, [](const SequenceData& s) { return s.gainMeasured; }),
                      oi::kVermillion});
  c.series.push_back(
      {"measured_vs_incremental_di", "measured time vs incremental DI warp",
       perSequence(r, [](const SequenceData& s) { return s.gainMeasuredVsIncrementalDi; }),
       oi::kSkyBlue});
  if (r.anyPaperValues()) c.series.push_back(paperSeries(r, "paper", &PaperValues::gain));
  return c;
}

}  // namespace warpcheck::report
