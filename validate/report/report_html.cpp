#include <fmt/format.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/report_pages.h>
#include <warpcheck/validate/report/table3_columns.h>

namespace warpcheck::report {

namespace {

constexpr const char* kCssText = R"(
body { font-family: "DejaVu Sans", Arial, Helvetica, sans-serif; margin: 20px auto; max-width: 1180px; color: #111; line-height: 1.4; padding: 0 12px; }
h1 { font-size: 24px; margin-bottom: 4px; }
h2 { font-size: 20px; border-bottom: 2px solid #0072B2; padding-bottom: 2px; margin-top: 32px; }
h3 { font-size: 16px; margin-bottom: 6px; }
table { border-collapse: collapse; margin: 8px 0 12px 0; font-size: 13px; display: block; max-width: 100%; overflow-x: auto; }
th, td { border: 1px solid #bbb; padding: 3px 7px; }
th { background: #eef3f8; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.paper, th.paper { background: #f6f6f6; color: #444; }
table.meta td:first-child { font-weight: bold; background: #f6f6f6; }
.charts, .images { display: flex; flex-wrap: wrap; gap: 14px; align-items: flex-start; }
figure { margin: 0 0 10px 0; }
.charts figure { width: 575px; max-width: 100%; }
figure svg { max-width: 100%; height: auto; }
figure.image { width: 360px; }
figure.image img { width: 100%; height: auto; image-rendering: pixelated; border: 1px solid #999; }
figure.wheel img { width: 129px; height: 129px; }
figcaption { font-size: 12px; color: #333; max-width: 760px; }
p.note { background: #fff6e0; border-left: 4px solid #E69F00; padding: 4px 8px; font-size: 13px; }
p.facts { font-size: 13px; }
pre { background: #f6f6f6; padding: 8px; font-size: 12px; overflow-x: auto; white-space: pre-wrap; }
nav a { margin-right: 10px; }
)";

}  // namespace

const char* reportCss() { return kCssText; }

namespace {

std::string metadataTable(const ResultsData& r, const std::string& resultsDir) {
  std::string h = "<table class=\"meta\">\n";
  const auto row = [&](const char* k, const std::string& v) {
    h += fmt::format("<tr><td>{}</td><td>{}</td></tr>\n", k, esc(v.empty() ? "not recorded" : v));
  };
  row("warpcheck version", r.warpcheckVersion);
  row("git commit", r.gitCommit);
  row("machine", r.machine);
  row("date (UTC)", r.date);
  row("command", r.command);
  row("wall time", std::isfinite(r.wallSeconds) ? fmt::format("{:.1f} s", r.wallSeconds) : "");
  row("results directory", resultsDir);
  h += "</table>\n";
  return h;
}

/// Table 3 from the column model (table3_columns.h): group headings over the columns shown,
/// the paper's columns grey beside ours.
std::string table3Html(const std::vector<SequenceOutput>& outs) {
  std::vector<Table3Row> rows;
  for (const SequenceOutput& o : outs) rows.push_back(table3Row(*o.data));
  const std::vector<const Table3Column*> shown = shownTable3Columns(rows);
  const auto paperClass = [](const Table3Column* c) {
    return c->paper() ? " class=\"paper\"" : "";
  };

  std::string groups = "<tr><th rowspan=\"2\">sequence</th>", subheadings = "<tr>";
  for (size_t i = 0; i < shown.size();) {
    size_t end = i;
    while (end < shown.size() && shown[end]->group == shown[i]->group) ++end;
    const std::string heading = esc(table3GroupHeading(shown[i]->group));
    if (end - i == 1 && shown[i]->subheading.empty()) {
      groups += fmt::format("<th rowspan=\"2\">{}</th>", heading);
    } else {
      groups += fmt::format("<th colspan=\"{}\">{}</th>", end - i, heading);
      for (size_t k = i; k < end; ++k)
        subheadings +=
            fmt::format("<th{}>{}</th>", paperClass(shown[k]), esc(shown[k]->subheading));
    }
    i = end;
  }
  std::string h = "<table class=\"table3\">\n" + groups + "</tr>\n" + subheadings + "</tr>\n";
  for (size_t r = 0; r < outs.size(); ++r) {
    h += fmt::format("<tr><td><a href=\"#seq-{}\">{}</a></td>", outs[r].id, esc(rows[r].motion));
    for (const Table3Column* c : shown) {
      h += fmt::format("<td class=\"num{}\">{}</td>", c->paper() ? " paper" : "",
                       esc(table3CellText(*c, rows[r])));
    }
    h += "</tr>\n";
  }
  return h + "</table>\n";
}

std::string imageFigure(const std::string& src, const std::string& alt, int width, int height,
                        const std::string& caption, const std::string& extra = "") {
  return fmt::format(
      "<figure class=\"image\"><img src=\"{}\" alt=\"{}\" width=\"{}\" height=\"{}\"/>{}"
      "<figcaption>{}</figcaption></figure>\n",
      esc(src), esc(alt), width, height, extra, esc(caption));
}

std::string sequenceFacts(const SequenceData& s, size_t markers) {
  std::string bases;
  for (size_t i = 0; i < s.bases.size(); ++i) bases += (i ? ", " : "") + std::to_string(s.bases[i]);
  std::string h = fmt::format(
      "<p class=\"facts\">{} \u00B7 {} frames at {} fps \u00B7 {}\u00D7{} px \u00B7 path {} "
      "\u00B7 {} refreshes (base frames {}) \u00B7 refresh average {} frames",
      esc(refreshText(s)), s.frames, shortText(s.fps), s.width, s.height,
      esc(s.path.empty() ? "not recorded" : s.path), markers, esc(bases),
      fixedText(s.refreshAvg, 2));
  if (s.closedLoop()) {
    for (const auto& [name, v] : s.predictorMaxAbsErrorPx) {
      h += fmt::format(" \u00B7 largest |predicted \u2212 measured| ({}): {} px", esc(name),
                       pixelText(v));
    }
  }
  return h + "</p>\n";
}

std::string worstFrameHtml(const SequenceOutput& o) {
  const SequenceData& s = *o.data;
  std::string h;
  for (const std::string& n : o.notes) h += fmt::format("<p class=\"note\">{}</p>\n", esc(n));
  if (!o.hasWorstFrame) return h;
  h += fmt::format("<h3>Worst frame: frame {} (base frame {})</h3>\n",
                   esc(o.worstFrame.empty() ? "?" : o.worstFrame),
                   esc(o.worstBase.empty() ? "?" : o.worstBase));
  h += fmt::format("<p class=\"facts\">The frame with the largest total mean error, from {}.</p>\n",
                   esc(o.worstFramePath));
  const int w = s.width, ht = s.height;
  if (!o.errorPng.empty()) {
    h += "<div class=\"images\">\n";
    h += imageFigure(
        o.errorPng, "per-pixel endpoint error heatmap", w, ht,
        fmt::format("Per-pixel endpoint error |lf \u2212 gt| of the linearized flow at the base "
                    "pixels (viridis, 0 to {} px{}). Grey: outside the all set (sky, behind the "
                    "camera); black: no estimate. Over the {} pixels of the all set: mean {} px "
                    "(results.json total_all_mean_px of this frame: {} px), p99 {} px, max {} px.",
                    readableText(o.error.scaleMaxPx),
                    o.error.clipped ? "; larger errors show in the top colour" : "", o.error.pixels,
                    pixelText(o.error.meanPx), pixelText(o.resultsTotalMeanPx),
                    pixelText(o.error.p99Px), pixelText(o.error.maxPx)),
        "<br/>" + o.colourBarSvg);
    h +=
        imageFigure(o.gtFlowPng, "ground-truth flow, Middlebury colour coding", w, ht,
                    fmt::format("Ground-truth flow (ray traced, exact rotation), Middlebury colour "
                                "coding normalised to {} px.",
                                fixedText(o.flowRadiusPx, 2)));
    h += imageFigure(o.lfFlowPng, "linearized flow, Middlebury colour coding", w, ht,
                     fmt::format("Linearized flow, same normalisation ({} px) as the ground truth "
                                 "beside it.",
                                 fixedText(o.flowRadiusPx, 2)));
    h += fmt::format(
        "<figure class=\"wheel\"><img src=\"images/colour_wheel.png\" alt=\"flow colour wheel "
        "legend\" width=\"{0}\" height=\"{0}\"/><figcaption>Colour wheel: hue = direction "
        "(+u right, +v down), saturation = length; the rim is {1} px for this sequence; longer "
        "vectors are darkened.</figcaption></figure>\n",
        kWheelSize, fixedText(o.flowRadiusPx, 2));
    h += "</div>\n";
  }
  if (!o.basePng.empty() || !o.splatPng.empty() || !o.framePng.empty() || !o.holesPng.empty()) {
    h += "<div class=\"images\">\n";
    if (!o.basePng.empty()) {
      h += imageFigure(o.basePng, "base image", w, ht,
                       fmt::format("Base image (ray traced at frame {}).", o.worstBase));
    }
    if (!o.splatPng.empty()) {
      h += imageFigure(o.splatPng, "splatted image", w, ht,
                       "The base image splatted by the linearized flow (nearest pixel, z-test; "
                       "docs/design.md \u00A73).");
    }
    if (!o.framePng.empty()) {
      h += imageFigure(o.framePng, "ray-traced frame", w, ht,
                       fmt::format("The ray-traced frame {} (the target).", o.worstFrame));
    }
    if (!o.holesPng.empty()) {
      h += imageFigure(o.holesPng, "hole mask", w, ht,
                       fmt::format("Hole mask of the splat: white where nothing landed "
                                   "({:.2f} % of the frame; results.json hole_frac: {}).",
                                   o.imageHoleFrac * 100, readableText(o.resultsHoleFrac)));
    }
    h += "</div>\n";
  }
  return h;
}

std::string plotCaption(const SequenceData& s) {
  std::string c =
      "Mean endpoint error per frame over the all set (finite depth, in front of the camera). "
      "Total = ray-traced ground truth vs linearized flow; its two parts are the small-rotation "
      "error (truth vs depth-image warp) and the linearization error (depth-image warp vs "
      "linearized flow) \u2014 per pixel the total is at most their sum. Stars mark refreshes "
      "(a new base frame is ray traced, its error is 0), as in the paper's Figs. 3\u20136.";
  if (s.closedLoop()) {
    c += " The predicted total is made one frame ahead without ground truth; the loop refreshes "
         "when it exceeds the threshold line.";
  }
  return esc(c);
}

std::string dataLinks(DataCopies data) {
  std::string h =
      "<ul>\n<li><a href=\"data/results.json\">results.json</a> (configuration echo, "
      "per-sequence summary, per-frame arrays)</li>\n";
  if (data.frames) {
    h += "<li><a href=\"data/frames.csv\">frames.csv</a> (one row per sequence and frame, every "
         "comparison, set and statistic)</li>\n";
  }
  if (data.table3) h += "<li><a href=\"data/table3.csv\">table3.csv</a> (Table 3 rows)</li>\n";
  h += "<li><a href=\"summary.md\">summary.md</a> (these tables in Markdown)</li>\n</ul>\n";
  return h;
}

}  // namespace

std::string indexHtml(const ResultsData& r, const std::string& resultsDir,
                      const std::vector<SequenceOutput>& outs, const DofCharts& charts,
                      DataCopies data) {
  const std::string name =
      r.config.is_object() && r.config.contains("name") && r.config["name"].is_string()
          ? r.config["name"].get<std::string>()
          : std::string("results");
  std::string h = "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n";
  h += fmt::format(
      "<head>\n<meta charset=\"utf-8\"/>\n<title>warpcheck report: {}</title>\n"
      "<style>{}</style>\n</head>\n<body>\n",
      esc(name), reportCss());
  h += fmt::format("<h1>warpcheck report: {}</h1>\n", esc(name));
  h += "<nav>Sequences: ";
  for (const SequenceOutput& o : outs) {
    h += fmt::format("<a href=\"#seq-{}\">{}</a>", o.id, esc(o.data->name));
  }
  h += "<a href=\"#run\">run metadata</a></nav>\n";
  h += "<h2 id=\"summary\">Summary (the paper's Table 3)</h2>\n";
  h += table3Html(outs);
  h += "<p class=\"facts\">Errors are the largest per-frame mean endpoint error (the paper calls "
       "it MSE; its eq. 11 is a per-pixel mean of endpoint errors) over the frames of each "
       "sequence. Gains are reported by name: the operation-count model of the paper's "
       "\u00A73.4, and measured warp wall-clock against the per-frame and the incremental "
       "depth-image warp. The paper's values (grey columns) are shown beside ours, never "
       "instead of them.</p>\n";
  h += "<div class=\"charts\">\n";
  h += fmt::format(
      "<figure>{}<figcaption>Per sequence: the total error and its two parts; "
      "open bars are the paper's Table 3.</figcaption></figure>\n",
      charts.errorSvg);
  h += fmt::format(
      "<figure>{}<figcaption>Gain = depth-image warp cost / linearized flow cost; "
      "open bars are the paper's Table 3.</figcaption></figure>\n",
      charts.gainSvg);
  h += "</div>\n";
  for (const SequenceOutput& o : outs) {
    h += fmt::format("<section id=\"seq-{}\" class=\"sequence\">\n<h2>{}</h2>\n", o.id,
                     esc(o.data->name));
    h += sequenceFacts(*o.data, o.refreshMarkers);
    h += fmt::format(
        "<figure class=\"plot\">{}<figcaption>{} <a href=\"{}\">SVG file</a>."
        "</figcaption></figure>\n",
        o.plotSvg, plotCaption(*o.data), o.plotFile);
    h += worstFrameHtml(o);
    h += "</section>\n";
  }
  h += "<h2 id=\"run\">Run metadata</h2>\n" + metadataTable(r, resultsDir);
  h += "<h3>Data</h3>\n" + dataLinks(data);
  if (!r.timingMethod.empty()) {
    h += fmt::format("<h3>Timing method</h3>\n<p class=\"facts\">{}</p>\n", esc(r.timingMethod));
  }
  h += fmt::format("<h3>Conventions</h3>\n<pre>{}</pre>\n",
                   esc(r.conventions.empty() ? "not recorded" : r.conventions));
  h += fmt::format("<h3>Configuration</h3>\n<pre>{}</pre>\n",
                   esc(r.config.is_null() ? "not recorded" : r.config.dump(2)));
  h += "</body>\n</html>\n";
  return h;
}

}  // namespace warpcheck::report
