#include <fmt/format.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/report_pages.h>
#include <warpcheck/validate/report/validation_report.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

namespace warpcheck::report {

namespace {

namespace fs = std::filesystem;

constexpr int kColourBarStrips = 64;
constexpr const char* kHeatmapPng = "images/worst_error.png";
constexpr const char* kCandidateFlowPng = "images/worst_flow_candidate.png";
constexpr const char* kTruthFlowPng = "images/worst_flow_truth.png";
constexpr const char* kWheelPng = "images/colour_wheel.png";

/// The six DOFs of p (docs/design.md §3 order) as the charts name them; rotations are shown in
/// degrees (p holds radians).
struct DofAxis {
  const char* name;
  const char* unit;
  double scale;
};
constexpr DofAxis kDofAxes[6] = {{"Tx", "m", 1.0},
                                 {"Ty", "m", 1.0},
                                 {"Tz", "m", 1.0},
                                 {"\u03A9x", "deg", 180.0 / std::numbers::pi},
                                 {"\u03A9y", "deg", 180.0 / std::numbers::pi},
                                 {"\u03A9z", "deg", 180.0 / std::numbers::pi}};

/// The worst pair as the run report's image code reads a worst frame: the truth as "gt", the
/// candidate as "lf" (the estimate judged), the truth's mask.
WorstFrame worstFrameOf(const WorstPair& worst) {
  WorstFrame w;
  w.width = worst.truth.width;
  w.height = worst.truth.height;
  w.gtU = worst.truth.u;
  w.gtV = worst.truth.v;
  w.lfU = worst.estimate.u;
  w.lfV = worst.estimate.v;
  w.mask.assign(worst.truth.mask.begin(), worst.truth.mask.end());
  return w;
}

bool isOk(const PairValidation& p) { return p.status == WarpStatus::kOk; }

/// The mean of statistic `name`'s finite values over `pairs` (NaN when none).
double meanOf(const std::vector<const PairValidation*>& pairs, const std::string& name) {
  double sum = 0;
  int n = 0;
  for (const PairValidation* p : pairs) {
    const double v = pairStat(*p, name);
    if (std::isfinite(v)) sum += v, ++n;
  }
  return n ? sum / n : NAN;
}

/// The worst finite value of the headline statistic over `pairs` (NaN when none).
double worstOf(const std::vector<const PairValidation*>& pairs, const HeadlineStat& headline) {
  double worst = NAN;
  for (const PairValidation* p : pairs) {
    const double v = pairStat(*p, headline.name);
    if (!std::isfinite(v)) continue;
    if (std::isnan(worst) || (headline.largerIsWorse ? v > worst : v < worst)) worst = v;
  }
  return worst;
}

/// The error against the offset k − b: per offset the mean over its pairs (flow: noc and all
/// mean EPE; images: PSNR of all, covisible and disoccluded pixels) and the worst pair there.
svg::LinePlot offsetPlot(const ValidationResult& r) {
  std::map<int, std::vector<const PairValidation*>> byOffset;
  for (const PairValidation& p : r.pairs) {
    if (isOk(p)) byOffset[p.target - p.base].push_back(&p);
  }
  const bool image = r.product == WarpProduct::kImage;
  const HeadlineStat headline = headlineStat(r.product);
  struct Line {
    std::string stat, label;
  };
  const std::vector<Line> means =
      image ? std::vector<Line>{{"image_psnr_db", "PSNR, all pixels, mean over pairs"},
                                {"image_psnr_db_covisible", "PSNR, covisible, mean over pairs"},
                                {"image_psnr_db_disoccluded", "PSNR, disoccluded, mean over pairs"}}
            : std::vector<Line>{{"noc_mean_px", "noc mean EPE, mean over pairs"},
                                {"all_mean_px", "all mean EPE, mean over pairs"}};
  const char* colours[] = {svg::okabe_ito::kBlue, svg::okabe_ito::kBluishGreen,
                           svg::okabe_ito::kReddishPurple};
  const char* dashes[] = {"", "2 3", "8 3 2 3"};
  std::vector<svg::Series> series;
  for (size_t k = 0; k < means.size(); ++k) {
    series.push_back({means[k].stat, means[k].label, {}, {}, colours[k], dashes[k]});
  }
  svg::Series worst{"worst_pair", fmt::format("{}, worst pair", image ? "PSNR, all pixels" : "noc mean EPE"),
                    {}, {}, svg::okabe_ito::kVermillion, "6 3"};
  for (const auto& [offset, pairs] : byOffset) {
    for (size_t k = 0; k < means.size(); ++k) {
      series[k].x.push_back(offset);
      series[k].y.push_back(meanOf(pairs, means[k].stat));
    }
    worst.x.push_back(offset);
    worst.y.push_back(worstOf(pairs, headline));
  }
  series.insert(series.begin() + 1, worst);
  svg::LinePlot plot;
  plot.title = image ? "Image quality against the frame offset" : "Error against the frame offset";
  plot.xLabel = "frame offset k \u2212 b (frames)";
  plot.yLabel = image ? "PSNR (dB)" : "mean endpoint error (px)";
  plot.series = std::move(series);
  plot.minXStep = 1;
  plot.yFromZero = !image;
  return plot;
}

/// Each ok pair's headline statistic against |p_dof|, or nothing when the DOF is 0 in every pair.
std::optional<svg::LinePlot> dofPlot(const ValidationResult& r, int dof) {
  const DofAxis& axis = kDofAxes[dof];
  const HeadlineStat headline = headlineStat(r.product);
  svg::Markers points;
  points.label = fmt::format("pair ({})", headline.name);
  points.cssClass = "pair-point";
  points.colour = svg::okabe_ito::kBlue;
  points.xName = fmt::format("|{}| =", axis.name);
  double largest = 0;
  for (const PairValidation& p : r.pairs) {
    if (!isOk(p)) continue;
    const double v = pairStat(p, headline.name);
    if (!std::isfinite(v)) continue;
    const double magnitude = std::abs(p.p[dof]) * axis.scale;
    largest = std::max(largest, magnitude);
    points.x.push_back(magnitude);
    points.y.push_back(v);
  }
  // Below 1e-9 (m or rad) a component is rounding noise of the poses, not motion.
  if (!(largest > 1e-9 * axis.scale)) return std::nullopt;
  svg::LinePlot plot;
  plot.title = fmt::format("Error against |{}|", axis.name);
  plot.xLabel = fmt::format("|{}| of the pair ({})", axis.name, axis.unit);
  plot.yLabel = headline.largerIsWorse ? "noc mean endpoint error (px)" : "PSNR, all pixels (dB)";
  plot.markers = {points};
  plot.yFromZero = headline.largerIsWorse;
  plot.width = 370;
  plot.height = 290;
  plot.xTickTarget = 4;
  return plot;
}

std::string verdictHtml(const ValidationResult& r, const std::vector<Gate>& gates,
                        const GateVerdict& verdict) {
  std::string h = fmt::format(
      "<p class=\"facts\">{} pairs: {} ok, {} missing, {} failed, {} timeout.</p>\n",
      r.pairs.size(), r.ok, r.missing, r.failed, r.timeout);
  if (gates.empty()) return h + "<p class=\"facts\">No --fail-above/--fail-below bounds.</p>\n";
  h += "<table class=\"gates\"><tr><th>bound</th><th>pairs crossing it</th></tr>\n";
  for (const Gate& g : gates) {
    int crossing = 0;
    for (const PairValidation& p : r.pairs) {
      if (!isOk(p)) continue;
      const double v = pairStat(p, g.stat);
      crossing += std::isnan(v) || (g.above ? v > g.bound : v < g.bound);
    }
    h += fmt::format("<tr><td>{} {} {}</td><td class=\"num\">{}</td></tr>\n", esc(g.stat),
                     g.above ? "&gt;" : "&lt;", shortText(g.bound), crossing);
  }
  h += "</table>\n";
  h += verdict.crossed ? fmt::format("<p class=\"note\">Failed: {}</p>\n", esc(verdict.summary))
                       : std::string("<p class=\"facts\">Every bound holds on every judged pair.</p>\n");
  return h;
}

/// Whether a smaller value of statistic `name` is the worse one (densities, PSNR, SSIM).
bool smallerIsWorse(const std::string& name) {
  return name.ends_with("_density") || name.starts_with("image_psnr") ||
         name.starts_with("image_ssim");
}

/// Mean and worst of a statistic's finite values over the ok pairs, and how many ok pairs have
/// no finite value (for PSNR: +inf, an exact image, is counted there too).
struct Spread {
  double mean = NAN, worst = NAN;
  int nonFinite = 0;
};
Spread spreadOf(const ValidationResult& r, const std::string& name) {
  Spread out;
  const bool smaller = smallerIsWorse(name);
  double sum = 0;
  int n = 0;
  for (const PairValidation& p : r.pairs) {
    if (!isOk(p)) continue;
    const double v = pairStat(p, name);
    if (!std::isfinite(v)) {
      ++out.nonFinite;
      continue;
    }
    sum += v, ++n;
    if (std::isnan(out.worst) || (smaller ? v < out.worst : v > out.worst)) out.worst = v;
  }
  if (n) out.mean = sum / n;
  return out;
}

/// The statistics as rows and the pixel sets as column groups, for either product.
struct StatGrid {
  std::vector<std::string> stats, sets, setTitles;
  std::string name(const std::string& stat, const std::string& set) const {
    if (stats.front() != "psnr_db") return fmt::format("{}_{}", set, stat);
    return set == "all" ? fmt::format("image_{}", stat) : fmt::format("image_{}_{}", stat, set);
  }
};
StatGrid statGrid(WarpProduct product) {
  if (product == WarpProduct::kImage) {
    return {{"psnr_db", "ssim", "hole_frac"},
            {"all", "covisible", "disoccluded"},
            {"all pixels", "covisible (seen from the base)", "disoccluded (no source)"}};
  }
  StatGrid g{std::vector<std::string>(std::begin(kStatNames), std::end(kStatNames)),
             {"all", "noc"},
             {"all (every pixel with a truth)", "noc (visible in both frames)"}};
  g.stats.emplace_back("density");
  return g;
}

std::string summaryTable(const ValidationResult& r) {
  const StatGrid grid = statGrid(r.product);
  std::string h = "<table class=\"summary\"><tr><th rowspan=\"2\">statistic</th>";
  std::string sub = "<tr>";
  for (const std::string& title : grid.setTitles) {
    h += fmt::format("<th colspan=\"3\">{}</th>", esc(title));
    sub += "<th>mean over pairs</th><th>worst pair</th><th>pairs without a finite value</th>";
  }
  h += "</tr>\n" + sub + "</tr>\n";
  const auto cell = [](double v) {
    return fmt::format("<td class=\"num\">{}</td>", std::isfinite(v) ? fmt::format("{:.4g}", v) : "n/a");
  };
  for (const std::string& stat : grid.stats) {
    h += fmt::format("<tr><td>{}</td>", esc(stat));
    for (const std::string& set : grid.sets) {
      const Spread s = spreadOf(r, grid.name(stat, set));
      h += cell(s.mean) + cell(s.worst) + fmt::format("<td class=\"num\">{}</td>", s.nonFinite);
    }
    h += "</tr>\n";
  }
  return h + "</table>\n<p class=\"facts\">Worst pair: the largest value, or the smallest for "
             "densities, PSNR and SSIM. Gate names as in pairs.csv without the candidate_ "
             "prefix, e.g. noc_mean_px or image_psnr_db_covisible.</p>\n";
}

std::string sequencesTable(const ValidationResult& r) {
  const std::string stat = headlineStat(r.product).name;
  std::string h = fmt::format(
      "<table class=\"sequences\"><tr><th>base frame</th><th>pairs</th><th>ok</th>"
      "<th>missing</th><th>failed</th><th>timeout</th><th>{0}, mean</th><th>{0}, worst</th>"
      "<th>worst target</th></tr>\n",
      esc(stat));
  for (const SequenceSummary& s : sequenceSummaries(r)) {
    h += fmt::format(
        "<tr><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
        s.base, s.pairs, s.ok, s.missing, s.failed, s.timeout, fixedText(s.mean, 4), fixedText(s.worst, 4),
        s.worstTarget < 0 ? "n/a" : std::to_string(s.worstTarget));
  }
  return h + "</table>\n";
}

std::string notJudgedTable(const ValidationResult& r) {
  if (r.ok == int(r.pairs.size())) return "<p class=\"facts\">Every pair was judged.</p>\n";
  std::string h =
      "<table class=\"failed\"><tr><th>pair</th><th>status</th><th>file</th><th>message</th>"
      "</tr>\n";
  for (const PairValidation& p : r.pairs) {
    if (isOk(p)) continue;
    h += fmt::format("<tr><td>{:06d}-{:06d}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                     p.base, p.target, warpStatusName(p.status), esc(p.file), esc(p.message));
  }
  return h + "</table>\n";
}

/// A chart with its caption, as wide as the chart (the run report's figures are fixed-width).
std::string figure(const svg::LinePlot& plot, const std::string& caption) {
  return fmt::format(
      "<figure style=\"width: {0}px\">{1}<figcaption style=\"max-width: {0}px\">{2}"
      "</figcaption></figure>\n",
      plot.width, svg::renderLinePlot(plot), esc(caption));
}

std::string imageFigure(const std::string& src, const std::string& alt, int w, int h,
                        const std::string& caption, const std::string& extra = "") {
  return fmt::format(
      "<figure class=\"image\"><img src=\"{}\" alt=\"{}\" width=\"{}\" height=\"{}\"/>{}"
      "<figcaption>{}</figcaption></figure>\n",
      esc(src), esc(alt), w, h, extra, esc(caption));
}

/// Image warps: the pair with the lowest finite PSNR, named (the run report shows images).
std::string worstImagePairHtml(const ValidationResult& r) {
  std::vector<const PairValidation*> ok;
  for (const PairValidation& p : r.pairs) {
    if (isOk(p)) ok.push_back(&p);
  }
  const HeadlineStat headline = headlineStat(r.product);
  const double worst = worstOf(ok, headline);
  for (const PairValidation* p : ok) {
    if (pairStat(*p, headline.name) != worst) continue;
    return fmt::format(
        "<p class=\"facts\">Pair {:06d}-{:06d} (offset {}) has the lowest PSNR: {} dB "
        "(covisible {} dB, disoccluded {} dB; SSIM {}; holes {}){}.</p>\n",
        p->base, p->target, p->target - p->base, fixedText(worst, 2),
        fixedText(pairStat(*p, "image_psnr_db_covisible"), 2),
        fixedText(pairStat(*p, "image_psnr_db_disoccluded"), 2),
        fixedText(pairStat(*p, "image_ssim"), 4), fixedText(pairStat(*p, "image_hole_frac"), 4),
        p->file.empty() ? "" : fmt::format(", from {}", esc(p->file)));
  }
  return "<p class=\"facts\">No judged pair has a finite PSNR (an exact image has +inf).</p>\n";
}

std::string worstPairHtml(const ValidationResult& r, bool images) {
  if (r.product == WarpProduct::kImage) return worstImagePairHtml(r);
  if (!r.worst) return "<p class=\"facts\">No judged pair has a finite noc mean error.</p>\n";
  const WorstPair& worst = *r.worst;
  const PairValidation& pair = r.pairs[size_t(worst.pairIndex)];
  const WorstFrame w = worstFrameOf(worst);
  const ErrorImageStats stats = errorStats(w);
  const double radius = flowMaxRadius(w);
  std::string h = fmt::format(
      "<p class=\"facts\">Pair {:06d}-{:06d} (offset {}) has the largest noc mean endpoint "
      "error: {} px{}.</p>\n",
      pair.base, pair.target, pair.target - pair.base, pixelText(worst.nocMeanPx),
      pair.file.empty() ? "" : fmt::format(", from {}", esc(pair.file)));
  if (!images) return h;
  const std::string bar = svg::renderColourBar({"endpoint error |candidate \u2212 truth| (px)",
                                                viridisStrip(kColourBarStrips), stats.scaleMaxPx,
                                                stats.clipped});
  h += "<div class=\"images\">\n";
  h += imageFigure(
      kHeatmapPng, "per-pixel endpoint error heatmap of the worst pair", w.width, w.height,
      fmt::format("Endpoint error |candidate \u2212 truth| at the base pixels (viridis, 0 to {} "
                  "px{}). Grey: outside the all set (sky, behind the camera); black: no "
                  "estimate. Over the {} pixels of the all set with an estimate: mean {} px, "
                  "p99 {} px, max {} px.",
                  readableText(stats.scaleMaxPx),
                  stats.clipped ? "; larger errors show in the top colour" : "", stats.pixels,
                  pixelText(stats.meanPx), pixelText(stats.p99Px), pixelText(stats.maxPx)),
      "<br/>" + bar);
  h += imageFigure(kCandidateFlowPng, "candidate flow, Middlebury colour coding", w.width,
                   w.height,
                   fmt::format("The candidate's flow, Middlebury colour coding normalised to {} px "
                               "(black: no estimate).",
                               fixedText(radius, 2)));
  h += imageFigure(kTruthFlowPng, "ground-truth flow, Middlebury colour coding", w.width, w.height,
                   fmt::format("The exact ground truth (ray traced), same normalisation ({} px).",
                               fixedText(radius, 2)));
  h += fmt::format(
      "<figure class=\"wheel\"><img src=\"{0}\" alt=\"flow colour wheel legend\" width=\"{1}\" "
      "height=\"{1}\"/><figcaption>Colour wheel: hue = direction (+u right, +v down), saturation "
      "= length; the rim is {2} px.</figcaption></figure>\n",
      kWheelPng, kWheelSize, fixedText(radius, 2));
  return h + "</div>\n";
}

std::string chartsHtml(const ValidationResult& r) {
  std::string h = "<div class=\"charts\">\n";
  h += figure(offsetPlot(r),
              "The judged pairs against the frame offset k \u2212 b: the mean over the pairs at "
              "that offset for each pixel set, and the worst pair there.");
  std::string still;
  for (int dof = 0; dof < 6; ++dof) {
    if (const auto plot = dofPlot(r, dof)) {
      h += figure(*plot,
                  fmt::format("Each judged pair's {} against the magnitude of its {} component.",
                              headlineStat(r.product).name, kDofAxes[dof].name));
    } else {
      still += fmt::format("{}{}", still.empty() ? "" : ", ", kDofAxes[dof].name);
    }
  }
  h += "</div>\n";
  if (!still.empty()) {
    h += fmt::format("<p class=\"facts\">Zero in every judged pair (no chart): {}.</p>\n",
                     esc(still));
  }
  return h;
}

}  // namespace

std::string validationIndexHtml(const ValidationResult& r, const std::vector<Gate>& gates,
                                const GateVerdict& verdict, bool worstImages) {
  std::string h = "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n";
  h += fmt::format(
      "<head>\n<meta charset=\"utf-8\"/>\n<title>warpcheck validate: {}</title>\n"
      "<style>{}</style>\n</head>\n<body>\n",
      esc(r.candidateName), reportCss());
  h += fmt::format("<h1>warpcheck validate: {}</h1>\n", esc(r.candidateName));
  h += fmt::format("<p class=\"facts\">{} \u00B7 dataset {} \u00B7 data: "
                   "<a href=\"../pairs.csv\">pairs.csv</a>, "
                   "<a href=\"../results.json\">results.json</a></p>\n",
                   esc(r.candidateDescription), esc(r.dataset));
  h += "<h2 id=\"verdict\">Verdict</h2>\n" + verdictHtml(r, gates, verdict);
  h += "<h2 id=\"charts\">Error against offset and motion</h2>\n" + chartsHtml(r);
  h += "<h2 id=\"worst\">Worst pair</h2>\n" + worstPairHtml(r, worstImages);
  h += "<h2 id=\"summary\">Every statistic over the judged pairs</h2>\n" + summaryTable(r);
  h += "<h2 id=\"sequences\">Per sequence (base frame)</h2>\n" + sequencesTable(r);
  h += "<h2 id=\"not-judged\">Missing and failed pairs</h2>\n" + notJudgedTable(r);
  return h + "</body>\n</html>\n";
}

void writeValidationReport(const std::string& reportDir, const ValidationResult& result,
                           const std::vector<Gate>& gates, const GateVerdict& verdict) {
  const bool images = result.worst.has_value();
  if (images) {
    fs::create_directories(fs::path(reportDir) / "images");
    const WorstFrame w = worstFrameOf(*result.worst);
    const double radius = flowMaxRadius(w);
    writeErrorHeatmap(reportDir + "/" + kHeatmapPng, w, errorStats(w));
    writeFlowImage(reportDir + "/" + kCandidateFlowPng, w.width, w.height, w.lfU, w.lfV, radius);
    writeFlowImage(reportDir + "/" + kTruthFlowPng, w.width, w.height, w.gtU, w.gtV, radius);
    writeColourWheel(reportDir + "/" + kWheelPng, kWheelSize);
  }
  writeFileAtomically(reportDir + "/index.html",
                      validationIndexHtml(result, gates, verdict, images));
}

}  // namespace warpcheck::report
