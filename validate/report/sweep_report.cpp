#include <warpcheck/validate/report/report_pages.h>
#include <warpcheck/validate/report/sweep_report.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/report_svg.h>

namespace warpcheck {

namespace {

using report::pixelText;
using report::shortText;

std::string esc(std::string_view s) { return svg::escapeXml(s); }

/// The run report's style sheet (report_pages.h) plus the planner's over-threshold cells.
std::string sweepCss() { return std::string(report::reportCss()) + "td.over { background: #fde0d0; }\n"; }

/// One row of sweep.csv by column name.
struct JobRow {
  std::map<std::string, std::string> field;
  const std::string& text(const std::string& key) const {
    static const std::string none;
    const auto it = field.find(key);
    return it == field.end() ? none : it->second;
  }
  /// The leading number of a field ("2x" → 2, "150kmh" → 150); NaN if none.
  double number(const std::string& key) const {
    const std::string& t = text(key);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    return end == t.c_str() ? NAN : v;
  }
  bool ok() const { return text("status") == "ok"; }
  bool openLoop() const { return text("refresh").rfind("closed:", 0) != 0; }
};

/// Axes other than dof, speed and refresh: what a planner row and a chart hold fixed.
constexpr const char* kOtherAxes[] = {"linearization", "resolution", "hfov_deg", "fps",
                                      "scene",         "scene_seed", "altitude_agl_m"};

std::string otherAxesKey(const JobRow& r) {
  std::string key;
  for (const char* a : kOtherAxes) key += fmt::format("{}={} ", a, r.text(a));
  return key;
}

/// The other axes that vary in the sweep (shown as a column / in headings).
std::vector<std::string> varyingOtherAxes(const std::vector<JobRow>& rows) {
  std::vector<std::string> out;
  for (const char* a : kOtherAxes) {
    std::set<std::string> values;
    for (const JobRow& r : rows) values.insert(r.text(a));
    if (values.size() > 1) out.push_back(a);
  }
  return out;
}

std::string settingsText(const JobRow& r, const std::vector<std::string>& varying) {
  std::string t;
  for (const std::string& a : varying) t += fmt::format("{}{}={}", t.empty() ? "" : ", ", a, r.text(a));
  return t;
}

/// A DOF with fixed other axes: the unit of the charts and of a block of the planner table.
struct Group {
  std::string dof, settings;
  std::vector<const JobRow*> rows;  ///< sweep.csv order
  std::vector<std::string> speeds;  ///< distinct speed texts by their number
  std::vector<int> intervals;       ///< distinct open-loop intervals, ascending
};

std::vector<Group> groupsOf(const std::vector<JobRow>& rows) {
  const std::vector<std::string> varying = varyingOtherAxes(rows);
  std::vector<Group> groups;
  std::map<std::string, size_t> at;
  for (const JobRow& r : rows) {
    const std::string key = r.text("dof") + "|" + otherAxesKey(r);
    auto it = at.find(key);
    if (it == at.end()) {
      it = at.emplace(key, groups.size()).first;
      groups.push_back({r.text("dof"), settingsText(r, varying), {}, {}, {}});
    }
    groups[it->second].rows.push_back(&r);
  }
  for (Group& g : groups) {
    std::map<std::pair<double, std::string>, int> speeds;
    std::set<int> intervals;
    for (const JobRow* r : g.rows) {
      speeds[{r->number("speed"), r->text("speed")}] = 1;
      if (r->openLoop()) intervals.insert(int(r->number("refresh")));
    }
    for (const auto& [k, v] : speeds) g.speeds.push_back(k.second);
    g.intervals.assign(intervals.begin(), intervals.end());
  }
  return groups;
}

const JobRow* jobAt(const Group& g, const std::string& speed, int interval) {
  for (const JobRow* r : g.rows) {
    if (r->text("speed") == speed && r->openLoop() && int(r->number("refresh")) == interval) return r;
  }
  return nullptr;
}

// ---- planner ---------------------------------------------------------------------------------

std::string plannerTable(const std::vector<Group>& groups, double threshold) {
  std::string h =
      "<table class=\"planner\">\n<tr><th>DOF</th><th>settings</th><th>speed</th>"
      "<th>longest refresh interval under the threshold (frames)</th><th>max error there (px)</th>"
      "<th>small-rotation / linearization (px)</th><th>gain ops model</th><th>gain measured</th>"
      "<th>engine's longest N (search)</th></tr>\n";
  for (const Group& g : groups) {
    for (const std::string& speed : g.speeds) {
      const JobRow* best = nullptr;
      int bestN = 0;
      for (const int n : g.intervals) {
        const JobRow* r = jobAt(g, speed, n);
        if (r && r->ok() && r->number("max_total_px") <= threshold) best = r, bestN = n;
      }
      h += fmt::format("<tr data-dof=\"{}\" data-speed=\"{}\" data-longest=\"{}\"><td>{}</td><td>{}</td><td>{}</td>",
                       esc(g.dof), esc(speed), bestN, esc(g.dof), esc(g.settings), esc(speed));
      if (!best) {
        h += fmt::format("<td class=\"num over\">none of {}</td><td></td><td></td><td></td><td></td><td></td></tr>\n",
                         g.intervals.empty() ? std::string("(no open-loop jobs)")
                                             : fmt::format("{}", fmt::join(g.intervals, ", ")));
        continue;
      }
      const std::string searched = best->text("longest_interval_under_threshold");
      h += fmt::format(
          "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{} / {}</td>"
          "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}{}</td></tr>\n",
          bestN, pixelText(best->number("max_total_px")),
          pixelText(best->number("max_small_rotation_px")),
          pixelText(best->number("max_linearization_px")),
          report::fixedText(best->number("gain_ops_model"), 2),
          report::fixedText(best->number("gain_measured"), 2),
          best->text("longest_interval_capped") == "1" ? "≥ " : "",
          searched == "0" ? std::string("not searched") : esc(searched));
    }
  }
  return h + "</table>\n";
}

// ---- charts --------------------------------------------------------------------------------

constexpr const char* kPalette[] = {svg::okabe_ito::kBlue,       svg::okabe_ito::kOrange,
                                    svg::okabe_ito::kBluishGreen, svg::okabe_ito::kVermillion,
                                    svg::okabe_ito::kReddishPurple, svg::okabe_ito::kSkyBlue,
                                    svg::okabe_ito::kBlack};
constexpr const char* kDashes[] = {"", "6 3", "2 3", "8 3 2 3"};

svg::LinePlot partPlot(const Group& g, const char* column, const char* part, double threshold) {
  svg::LinePlot plot;
  plot.title = fmt::format("{} {}: {} error against speed", g.dof, g.settings, part);
  plot.xLabel = "speed (multiplier, km/h or deg/s as listed)";
  plot.yLabel = "max per-frame mean error (px)";
  for (size_t i = 0; i < g.intervals.size(); ++i) {
    svg::Series s;
    s.key = fmt::format("N{}", g.intervals[i]);
    s.label = fmt::format("refresh every {} frames", g.intervals[i]);
    s.colour = kPalette[i % std::size(kPalette)];
    s.dash = kDashes[i % std::size(kDashes)];
    for (const std::string& speed : g.speeds) {
      const JobRow* r = jobAt(g, speed, g.intervals[i]);
      if (!r) continue;
      s.x.push_back(r->number("speed"));
      s.y.push_back(r->ok() ? r->number(column) : NAN);
    }
    plot.series.push_back(std::move(s));
  }
  plot.references.push_back({fmt::format("threshold {} px (on the total)", shortText(threshold)),
                             threshold});
  return plot;
}

/// White → Okabe–Ito blue, linear in the value up to `maxValue`.
std::string heatColour(double v, double maxValue) {
  if (!std::isfinite(v)) return "#dddddd";
  const double t = std::clamp(maxValue > 0 ? v / maxValue : 0.0, 0.0, 1.0);
  const auto mix = [t](int from, int to) { return int(std::lround(from + (to - from) * t)); };
  return fmt::format("#{:02X}{:02X}{:02X}", mix(255, 0x00), mix(255, 0x72), mix(255, 0xB2));
}

/// Total max error over speed (columns) × open-loop interval (rows), each cell labelled; the
/// threshold contour is drawn on the cell edges between a cell under it and one over it.
std::string heatMap(const Group& g, double threshold) {
  const int cell = 64, left = 120, cols = int(g.speeds.size()), rowsN = int(g.intervals.size());
  const int width = left + cols * cell + 20;
  // The title wraps to the map's width (SVG text does not): a long one would be cut.
  const std::vector<std::string> title = svg::wrapSvgText(
      fmt::format("{} {}: total max error (px), speed × refresh interval; thick line: {} px "
                  "contour",
                  g.dof, g.settings, shortText(threshold)),
      width - 16, 13);
  const int top = 46 + 17 * (int(title.size()) - 1), height = top + rowsN * cell + 50;
  std::vector<std::vector<double>> v(size_t(rowsN), std::vector<double>(size_t(cols), NAN));
  double maxValue = threshold * 2;
  for (int r = 0; r < rowsN; ++r)
    for (int c = 0; c < cols; ++c)
      if (const JobRow* j = jobAt(g, g.speeds[size_t(c)], g.intervals[size_t(r)]); j && j->ok())
        v[size_t(r)][size_t(c)] = j->number("max_total_px");
  std::string s = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"heatmap\" width=\"{}\" height=\"{}\" "
      "viewBox=\"0 0 {} {}\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"11\">\n",
      width, height, width, height);
  for (size_t i = 0; i < title.size(); ++i) {
    s += fmt::format("<text x=\"8\" y=\"{}\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
                     18 + 17 * int(i), esc(title[i]));
  }
  for (int r = 0; r < rowsN; ++r) {
    s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">N = {}</text>\n", left - 6,
                     top + r * cell + cell / 2 + 4, g.intervals[size_t(r)]);
    for (int c = 0; c < cols; ++c) {
      const double x = v[size_t(r)][size_t(c)];
      s += fmt::format(
          "<rect class=\"cell\" data-speed=\"{}\" data-interval=\"{}\" data-value=\"{}\" x=\"{}\" "
          "y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\" stroke=\"#ffffff\"/>\n",
          esc(g.speeds[size_t(c)]), g.intervals[size_t(r)], report::roundTripText(x),
          left + c * cell, top + r * cell, cell, cell, heatColour(x, maxValue));
      s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"{}\">{}</text>\n",
                       left + c * cell + cell / 2, top + r * cell + cell / 2 + 4,
                       std::isfinite(x) && x > maxValue * 0.55 ? "#ffffff" : "#000000",
                       esc(pixelText(x)));
    }
  }
  for (int c = 0; c < cols; ++c) {
    s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                     left + c * cell + cell / 2, top + rowsN * cell + 16, esc(g.speeds[size_t(c)]));
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">speed</text>\n",
                   left + cols * cell / 2, top + rowsN * cell + 36);
  const auto under = [&](int r, int c) {
    return std::isfinite(v[size_t(r)][size_t(c)]) && v[size_t(r)][size_t(c)] <= threshold;
  };
  const auto edge = [&](int x1, int y1, int x2, int y2) {
    s += fmt::format("<line class=\"threshold-contour\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" "
                     "stroke=\"#000000\" stroke-width=\"3\"/>\n",
                     x1, y1, x2, y2);
  };
  for (int r = 0; r < rowsN; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (c + 1 < cols && under(r, c) != under(r, c + 1)) {
        const int x = left + (c + 1) * cell;
        edge(x, top + r * cell, x, top + (r + 1) * cell);
      }
      if (r + 1 < rowsN && under(r, c) != under(r + 1, c)) {
        const int y = top + (r + 1) * cell;
        edge(left + c * cell, y, left + (c + 1) * cell, y);
      }
    }
  }
  return s + "</svg>";
}

// ---- tables of jobs ------------------------------------------------------------------------

std::string jobsTable(const std::vector<std::string>& header, const std::vector<JobRow>& rows) {
  std::string h = "<table class=\"jobs\">\n<tr>";
  for (const std::string& c : header)
    if (c != "error") h += "<th>" + esc(c) + "</th>";
  h += "</tr>\n";
  for (const JobRow& r : rows) {
    h += "<tr>";
    for (const std::string& c : header)
      if (c != "error") h += "<td>" + esc(r.text(c)) + "</td>";
    h += "</tr>\n";
  }
  return h + "</table>\n";
}

std::string failedTable(const std::vector<JobRow>& rows) {
  std::string h;
  for (const JobRow& r : rows) {
    if (r.ok()) continue;
    h += fmt::format("<tr class=\"failed\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                     esc(r.text("id")), esc(r.text("dof")), esc(r.text("speed")) + " / " +
                     esc(r.text("refresh")), esc(r.text("error")));
  }
  if (h.empty()) return "<p>No job failed.</p>\n";
  return "<table class=\"failed\">\n<tr><th>id</th><th>dof</th><th>speed / refresh</th>"
         "<th>error</th></tr>\n" + h + "</table>\n";
}

}  // namespace

std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (quoted) {
      if (ch == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        field += ch;
      }
      continue;
    }
    any = true;
    if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      row.push_back(std::move(field));
      field.clear();
    } else if (ch == '\n') {
      row.push_back(std::move(field));
      field.clear();
      rows.push_back(std::move(row));
      row.clear();
      any = false;
    } else if (ch != '\r') {
      field += ch;
    }
  }
  if (any) {
    row.push_back(std::move(field));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string sweepReportHtml(const std::string& csvText, const std::string& manifestText,
                            const std::string& shownDir) {
  const nlohmann::json manifest = parseJsonText(manifestText, shownDir + "/sweep.json");
  const double threshold = manifest.value("threshold_px", 0.5);
  const auto table = parseCsv(csvText);
  if (table.empty()) throw InputError(shownDir + "/sweep.csv", "line 1", "empty (no header)");
  const std::vector<std::string>& header = table.front();
  std::vector<JobRow> rows;
  for (size_t i = 1; i < table.size(); ++i) {
    if (table[i].size() != header.size()) {
      throw InputError(shownDir + "/sweep.csv", fmt::format("line {}", i + 1),
                       fmt::format("{} fields, the header has {}", table[i].size(), header.size()));
    }
    JobRow r;
    for (size_t c = 0; c < header.size(); ++c) r.field[header[c]] = table[i][c];
    rows.push_back(std::move(r));
  }
  const std::vector<Group> groups = groupsOf(rows);
  size_t failed = 0;
  for (const JobRow& r : rows) failed += r.ok() ? 0 : 1;

  const std::string name = manifest.value("name", std::string("sweep"));
  std::string h = "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n"
                  "<head><meta charset=\"utf-8\"/><title>warpcheck sweep " + esc(name) +
                  "</title><style>" + sweepCss() + "</style></head>\n<body>\n";
  h += fmt::format("<h1>warpcheck sweep: {}</h1>\n<p>{}</p>\n", esc(name),
                   esc(manifest.value("description", std::string())));
  h += fmt::format("<p>{} jobs ({} failed) from {}, warpcheck {}; threshold {} px (max over "
                   "frames of the per-frame mean endpoint error, pixel set <code>all</code>). "
                   "Directory: {}.</p>\n",
                   rows.size(), failed, esc(manifest.value("sweep_file", std::string("?"))),
                   esc(manifest.value("warpcheck_version", std::string("?"))),
                   shortText(threshold), esc(shownDir));
  h += "<nav><a href=\"#planner\">planner</a><a href=\"#per-dof\">per DOF</a>"
       "<a href=\"#jobs\">jobs</a><a href=\"#failed\">failed jobs</a></nav>\n";
  h += "<h2 id=\"planner\">Planner: the longest refresh interval under the threshold</h2>\n";
  h += "<p>Per DOF and speed, the longest open-loop refresh interval among the sweep's whose "
       "max total error stays at or under the threshold, the error and gains measured there, "
       "and the engine's own longest-interval search (doubling and bisection over N).</p>\n";
  h += plannerTable(groups, threshold);
  h += "<h2 id=\"per-dof\">Per DOF: error against speed and refresh interval</h2>\n";
  for (const Group& g : groups) {
    h += fmt::format("<h3>{} {}</h3>\n<div class=\"charts\">\n", esc(g.dof), esc(g.settings));
    if (g.intervals.empty()) {
      h += "<p class=\"note\">No open-loop jobs: nothing to chart.</p>\n</div>\n";
      continue;
    }
    h += "<figure>" + svg::renderLinePlot(partPlot(g, "max_small_rotation_px", "small-rotation", threshold)) +
         "<figcaption>Small-rotation part (ground truth vs depth-image warp).</figcaption></figure>\n";
    h += "<figure>" + svg::renderLinePlot(partPlot(g, "max_linearization_px", "linearization", threshold)) +
         "<figcaption>Linearization part (depth-image warp vs linearized flow).</figcaption></figure>\n";
    h += "<figure>" + heatMap(g, threshold) +
         "<figcaption>Total error (ground truth vs linearized flow).</figcaption></figure>\n</div>\n";
  }
  h += "<h2 id=\"jobs\">Every job</h2>\n" + jobsTable(header, rows);
  h += "<h2 id=\"failed\">Failed jobs</h2>\n" + failedTable(rows);
  return h + "</body>\n</html>\n";
}

void writeSweepReport(const std::string& sweepDir) {
  const std::string csv = readInputFile(sweepDir + "/sweep.csv", kMaxJsonFileBytes);
  const std::string manifest = readInputFile(sweepDir + "/sweep.json", kMaxJsonFileBytes);
  const std::string html = sweepReportHtml(csv, manifest, sweepDir);
  // Two shards finishing at once both merge: the second waits for the first.
  StagedDirectory staged(sweepDir + "/report", "DIR/report", {"sweep.html"}, LockWait::kWait);
  writeFileAtomically(staged.path() + "/sweep.html", html);
  staged.commit();
}

}  // namespace warpcheck
