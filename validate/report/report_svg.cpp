#include <fmt/format.h>
#include <warpcheck/validate/report/report_svg.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace warpcheck::svg {

namespace {

constexpr double kFontSize = 12;
constexpr double kTitleFontSize = 15;
constexpr double kTitleLineHeight = 19;
/// Average advance of a sans-serif glyph at 12 px, for laying out legends without a font
/// engine; generous so labels never overlap.
constexpr double kCharWidth = 7.0;
constexpr double kLegendRowHeight = 18;
constexpr double kLegendSwatch = 26;
constexpr const char* kGridColour = "#dddddd";
constexpr const char* kAxisColour = "#333333";
constexpr const char* kFont = "font-family=\"DejaVu Sans, Arial, Helvetica, sans-serif\"";

std::string coord(double v) { return fmt::format("{:.2f}", v); }

double textWidth(std::string_view text) {
  // Count code points, not bytes: labels contain "Ω", "×", "−".
  size_t points = 0;
  for (unsigned char c : text) points += (c & 0xC0) != 0x80;
  return double(points) * kCharWidth;
}

/// A bold title centred at x, wrapped at spaces to `maxWidth` (textWidth scaled to the title
/// size); returns the markup and how many extra lines it took.
std::pair<std::string, int> titleText(double x, double y, std::string_view title, double maxWidth) {
  const std::vector<std::string> lines = wrapSvgText(title, maxWidth, kTitleFontSize);
  std::string out;
  for (size_t i = 0; i < lines.size(); ++i) {
    out += fmt::format(
        "<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"middle\" "
        "font-weight=\"bold\">{}</text>\n",
        coord(x), coord(y + double(i) * kTitleLineHeight), kTitleFontSize, escapeXml(lines[i]));
  }
  return {out, int(lines.size()) - 1};
}

std::string text(double x, double y, std::string_view content, std::string_view anchor = "start",
                 double size = kFontSize, std::string_view extra = "") {
  return fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{}\"{}{}>{}</text>\n",
                     coord(x), coord(y), size, anchor, extra.empty() ? "" : " ", extra,
                     escapeXml(content));
}

std::string line(double x1, double y1, double x2, double y2, std::string_view stroke,
                 double width = 1, std::string_view dash = "") {
  return fmt::format(
      "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"{}\"{}/>\n",
      coord(x1), coord(y1), coord(x2), coord(y2), stroke, width,
      dash.empty() ? std::string() : fmt::format(" stroke-dasharray=\"{}\"", dash));
}

/// The 10 vertices of a five-pointed star centred on (cx, cy).
std::string starPoints(double cx, double cy, double outer) {
  constexpr double kInnerRatio = 0.45;
  std::string pts;
  for (int k = 0; k < 10; ++k) {
    const double r = (k % 2 == 0) ? outer : outer * kInnerRatio;
    const double a = -std::numbers::pi / 2 + k * std::numbers::pi / 5;
    pts += fmt::format("{}{},{}", k ? " " : "", coord(cx + r * std::cos(a)),
                       coord(cy + r * std::sin(a)));
  }
  return pts;
}

std::string svgOpen(int width, int height, std::string_view title) {
  return fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" role=\"img\" {2}>\n<title>{3}</title>\n"
      "<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n",
      width, height, kFont, escapeXml(title));
}

/// One legend entry: how to draw its swatch at (x, y) (y is the text baseline).
struct LegendItem {
  std::string label;
  std::string swatch;  ///< "line", "star", "box"
  std::string colour, dash, stroke;
};

/// Lays the legend out in rows from (left, top) within `width`; returns the SVG and the number
/// of rows used.
std::pair<std::string, int> renderLegend(const std::vector<LegendItem>& items, double left,
                                         double top, double width) {
  std::string out = "<g class=\"legend\">\n";
  double x = left;
  int row = 0;
  for (const LegendItem& item : items) {
    const double w = kLegendSwatch + 6 + textWidth(item.label) + 18;
    if (x > left && x + w > left + width) {
      x = left;
      ++row;
    }
    const double y = top + row * kLegendRowHeight + 12;
    if (item.swatch == "star") {
      out += fmt::format(
          "<polygon class=\"legend-marker\" points=\"{}\" fill=\"{}\" "
          "stroke=\"#000000\" stroke-width=\"0.6\"/>\n",
          starPoints(x + kLegendSwatch / 2, y - 4, 6), item.colour);
    } else if (item.swatch == "box") {
      out += fmt::format(
          "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"10\" fill=\"{}\" "
          "stroke=\"{}\"/>\n",
          coord(x + 4), coord(y - 9), coord(kLegendSwatch - 8), item.colour,
          item.stroke.empty() ? "none" : item.stroke);
    } else {
      out += line(x, y - 4, x + kLegendSwatch, y - 4, item.colour, 2.5, item.dash);
    }
    out += text(x + kLegendSwatch + 6, y, item.label);
    x += w;
  }
  out += "</g>\n";
  return {out, items.empty() ? 0 : row + 1};
}

int legendRows(const std::vector<LegendItem>& items, double width) {
  return renderLegend(items, 0, 0, width).second;
}

/// Maps data to pixels for one axis.
struct Scale {
  double d0, d1, p0, p1;
  double operator()(double v) const { return p0 + (v - d0) * (p1 - p0) / (d1 - d0); }
};

struct Frame {
  double left, right, top, bottom;
};

/// Whether the x axis carries numbered ticks (line plots) or category names drawn by the
/// caller (bar charts).
enum class XTicks { kNumbered, kCategories };

/// Grid, axes, ticks and axis labels of an x–y chart.
std::string axes(const Frame& f, const Scale& sx, const Ticks& xt, const Scale& sy, const Ticks& yt,
                 std::string_view xLabel, std::string_view yLabel,
                 XTicks xTicks = XTicks::kNumbered) {
  std::string out = "<g class=\"axes\">\n";
  for (double v : yt.values) {
    const double y = sy(v);
    out += line(f.left, y, f.right, y, kGridColour);
    out += line(f.left - 5, y, f.left, y, kAxisColour);
    out += text(f.left - 8, y + 4, formatTick(v, yt.step), "end");
  }
  if (xTicks == XTicks::kNumbered) {
    for (double v : xt.values) {
      const double x = sx(v);
      out += line(x, f.top, x, f.bottom, kGridColour);
      out += line(x, f.bottom, x, f.bottom + 5, kAxisColour);
      out += text(x, f.bottom + 18, formatTick(v, xt.step), "middle");
    }
  }
  out += line(f.left, f.bottom, f.right, f.bottom, kAxisColour);
  out += line(f.left, f.top, f.left, f.bottom, kAxisColour);
  out +=
      text((f.left + f.right) / 2, f.bottom + 38, xLabel, "middle", kFontSize, "class=\"x-label\"");
  const double cy = (f.top + f.bottom) / 2;
  out += text(16, cy, yLabel, "middle", kFontSize,
              fmt::format("class=\"y-label\" transform=\"rotate(-90 16 {})\"", coord(cy)));
  out += "</g>\n";
  return out;
}

/// The polyline(s) of one series: consecutive finite points are joined, NaN breaks the line.
std::string seriesPolylines(const Series& s, const Scale& sx, const Scale& sy) {
  std::string out;
  size_t total = 0;
  for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) total += std::isfinite(s.y[i]);
  std::string pts;
  size_t run = 0;
  auto flush = [&] {
    if (run == 0) return;
    // A single isolated point still gets drawn: a zero-length line with round caps is a dot.
    if (run == 1) pts += " " + pts;
    out += fmt::format(
        "<polyline class=\"series\" data-series=\"{}\" data-points=\"{}\" fill=\"none\" "
        "stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{} "
        "points=\"{}\"/>\n",
        escapeXml(s.key), total, s.colour, s.strokeWidth,
        s.dash.empty() ? std::string() : fmt::format(" stroke-dasharray=\"{}\"", s.dash), pts);
    pts.clear();
    run = 0;
  };
  for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    if (!std::isfinite(s.y[i]) || !std::isfinite(s.x[i])) {
      flush();
      continue;
    }
    pts += fmt::format("{}{},{}", run ? " " : "", coord(sx(s.x[i])), coord(sy(s.y[i])));
    ++run;
  }
  flush();
  return out;
}

template <class Fn>
void forFinite(const std::vector<double>& values, Fn fn) {
  for (double v : values)
    if (std::isfinite(v)) fn(v);
}

}  // namespace

std::string escapeXml(std::string_view textIn) {
  std::string out;
  out.reserve(textIn.size());
  for (char c : textIn) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        // Control characters other than tab/newline are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

Ticks niceTicks(double lo, double hi, int target) {
  Ticks t;
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo <= std::abs(hi) * 1e-12 || hi == lo) {
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.5;
    lo -= lo == 0 ? 0 : pad;
    hi += pad;
  }
  target = std::max(target, 2);
  // Heckbert's nice numbers: a raw step rounded to 1, 2 or 5 × 10^k.
  const double raw = (hi - lo) / double(target - 1);
  const double exponent = std::floor(std::log10(raw));
  const double magnitude = std::pow(10.0, exponent);
  const double f = raw / magnitude;
  const double nice = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  t.step = nice * magnitude;
  t.lo = std::floor(lo / t.step) * t.step;
  t.hi = std::ceil(hi / t.step) * t.step;
  const int count = int(std::lround((t.hi - t.lo) / t.step));
  for (int i = 0; i <= count; ++i) {
    double v = t.lo + i * t.step;
    if (std::abs(v) < t.step * 1e-9) v = 0;  // no "-0" or 1e-17 labels
    t.values.push_back(v);
  }
  return t;
}

std::string formatTick(double value, double step) {
  const int decimals = std::max(0, int(-std::floor(std::log10(step) + 1e-9)));
  if (decimals > 4) return value == 0 ? std::string("0") : fmt::format("{:.1e}", value);
  return fmt::format("{:.{}f}", value, decimals);
}

std::string renderLinePlot(const LinePlot& plot) {
  std::vector<LegendItem> legend;
  for (const Series& s : plot.series) legend.push_back({s.label, "line", s.colour, s.dash, ""});
  for (const Markers& m : plot.markers) legend.push_back({m.label, "star", m.colour, "", ""});
  for (const ReferenceLine& r : plot.references) {
    legend.push_back({r.label, "line", r.colour, r.dash, ""});
  }
  const double left = 78, right = plot.width - 20.0;
  const int rows = legendRows(legend, right - left);
  const auto [title, titleExtra] = titleText(plot.width / 2.0, 22, plot.title, plot.width - 16.0);
  const double titleShift = titleExtra * kTitleLineHeight;
  const Frame f{left, right, 36 + titleShift + rows * kLegendRowHeight + 10, plot.height - 52.0};

  // Ranges: x exactly spans the data (frames), y is widened to nice ticks and covers the
  // markers and reference lines too.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : plot.series) {
    forFinite(s.x, [&](double v) { x0 = std::min(x0, v), x1 = std::max(x1, v); });
    forFinite(s.y, [&](double v) { y0 = std::min(y0, v), y1 = std::max(y1, v); });
  }
  for (const Markers& m : plot.markers) {
    forFinite(m.x, [&](double v) { x0 = std::min(x0, v), x1 = std::max(x1, v); });
    forFinite(m.y, [&](double v) { y0 = std::min(y0, v), y1 = std::max(y1, v); });
  }
  for (const ReferenceLine& r : plot.references) y0 = std::min(y0, r.y), y1 = std::max(y1, r.y);
  if (!(x0 <= x1)) x0 = 0, x1 = 1;
  if (x0 == x1) x1 = x0 + 1;
  if (!(y0 <= y1)) y0 = 0, y1 = 1;
  if (plot.yFromZero) y0 = std::min(y0, 0.0);
  if (y1 <= y0) y1 = y0 + 1;
  const Ticks yt = niceTicks(y0, y1, 6);
  Ticks xt = niceTicks(x0, x1, plot.xTickTarget);
  if (xt.step < plot.minXStep) {
    xt.step = plot.minXStep;
    xt.values.clear();
    for (double v = std::ceil(x0 / xt.step) * xt.step; v <= x1 + 1e-9; v += xt.step)
      xt.values.push_back(v);
  }
  std::erase_if(xt.values, [&](double v) { return v < x0 - 1e-9 || v > x1 + 1e-9; });
  const Scale sx{x0, x1, f.left, f.right};
  const Scale sy{yt.lo, yt.hi, f.bottom, f.top};

  std::string out = svgOpen(plot.width, plot.height, plot.title);
  out += title;
  out += renderLegend(legend, f.left, 32 + titleShift, f.right - f.left).first;
  out += axes(f, sx, xt, sy, yt, plot.xLabel, plot.yLabel);
  for (const ReferenceLine& r : plot.references) {
    out += fmt::format("<g class=\"reference\" data-value=\"{}\">\n", r.y);
    out += line(f.left, sy(r.y), f.right, sy(r.y), r.colour, 1.2, r.dash);
    out += "</g>\n";
  }
  // Listed first = most important = drawn last, on top (the total over its parts).
  for (auto it = plot.series.rbegin(); it != plot.series.rend(); ++it) {
    out += seriesPolylines(*it, sx, sy);
  }
  for (const Markers& m : plot.markers) {
    for (size_t i = 0; i < m.x.size() && i < m.y.size(); ++i) {
      const double y = std::isfinite(m.y[i]) ? m.y[i] : yt.lo;
      out += fmt::format(
          "<polygon class=\"{}\" data-frame=\"{}\" points=\"{}\" fill=\"{}\" stroke=\"#000000\" "
          "stroke-width=\"0.6\"><title>{} at {} {}</title></polygon>\n",
          escapeXml(m.cssClass), m.x[i], starPoints(sx(m.x[i]), sy(y), 6.5), m.colour,
          escapeXml(m.label), escapeXml(m.xName), fmt::format("{:.4g}", m.x[i]));
    }
  }
  out += "</svg>";
  return out;
}

std::string renderBarChart(const BarChart& chart) {
  std::vector<LegendItem> legend;
  for (const BarSeries& s : chart.series) legend.push_back({s.label, "box", s.fill, "", s.stroke});
  const double left = 78, right = chart.width - 20.0;
  const int rows = legendRows(legend, right - left);
  const Frame f{left, right, 36 + rows * kLegendRowHeight + 10, chart.height - 52.0};

  double y1 = 0;
  for (const BarSeries& s : chart.series)
    forFinite(s.values, [&](double v) { y1 = std::max(y1, v); });
  if (y1 <= 0) y1 = 1;
  const Ticks yt = niceTicks(0, y1, 6);
  const Scale sy{yt.lo, yt.hi, f.bottom, f.top};
  const size_t nCat = std::max<size_t>(chart.categories.size(), 1);
  const double groupWidth = (f.right - f.left) / double(nCat);
  const Scale sx{0, double(nCat), f.left, f.right};

  std::string out = svgOpen(chart.width, chart.height, chart.title);
  out += text(chart.width / 2.0, 22, chart.title, "middle", kTitleFontSize, "font-weight=\"bold\"");
  out += renderLegend(legend, f.left, 32, f.right - f.left).first;
  out += axes(f, sx, Ticks{}, sy, yt, chart.xLabel, chart.yLabel, XTicks::kCategories);
  const double pad = groupWidth * 0.12;
  const double barWidth = (groupWidth - 2 * pad) / double(std::max<size_t>(chart.series.size(), 1));
  for (size_t c = 0; c < chart.categories.size(); ++c) {
    const double gx = f.left + double(c) * groupWidth;
    out += text(gx + groupWidth / 2, f.bottom + 18, chart.categories[c], "middle");
    for (size_t s = 0; s < chart.series.size(); ++s) {
      const BarSeries& series = chart.series[s];
      const double v = c < series.values.size() ? series.values[c] : NAN;
      const double bx = gx + pad + double(s) * barWidth;
      if (!std::isfinite(v)) {
        out += text(bx + barWidth / 2, f.bottom - 4, "n/a", "middle", 9,
                    fmt::format("class=\"bar-missing\" data-series=\"{}\" data-category=\"{}\"",
                                escapeXml(series.key), escapeXml(chart.categories[c])));
        continue;
      }
      const double top = sy(std::max(v, 0.0));
      // Zero-height bars (a true 0, e.g. Tx's error) get a 1 px sliver so they are visible.
      const double h = std::max(f.bottom - top, 1.0);
      out += fmt::format(
          "<rect class=\"bar\" data-series=\"{}\" data-category=\"{}\" data-value=\"{}\" "
          "x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\" stroke=\"{}\">"
          "<title>{}, {}: {}</title></rect>\n",
          escapeXml(series.key), escapeXml(chart.categories[c]), v, coord(bx + 0.5),
          coord(f.bottom - h), coord(std::max(barWidth - 1, 1.0)), coord(h), series.fill,
          series.stroke, escapeXml(chart.categories[c]), escapeXml(series.label),
          fmt::format("{:.4g}", v));
    }
  }
  out += "</svg>";
  return out;
}

std::string renderColourBar(const ColourBar& bar) {
  const double left = 16, right = bar.width - 24.0, top = 6, bottom = 24;
  std::string out = svgOpen(bar.width, bar.height, bar.label);
  const size_t n = std::max<size_t>(bar.colours.size(), 1);
  const double w = (right - left) / double(n);
  for (size_t i = 0; i < bar.colours.size(); ++i) {
    // Overlap by half a pixel so no background seams show between the strips.
    out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>\n",
                       coord(left + double(i) * w), coord(top), coord(w + 0.5), coord(bottom - top),
                       bar.colours[i]);
  }
  out += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
      "stroke=\"{}\"/>\n",
      coord(left), coord(top), coord(right - left), coord(bottom - top), kAxisColour);
  const double maxValue = bar.maxValue > 0 && std::isfinite(bar.maxValue) ? bar.maxValue : 1;
  const Ticks t = niceTicks(0, maxValue, 5);
  const Scale sx{0, maxValue, left, right};
  for (double v : t.values) {
    if (v > maxValue * (1 + 1e-9)) continue;
    const bool last = std::abs(v - maxValue) <= maxValue * 1e-9;
    out += line(sx(v), bottom, sx(v), bottom + 4, kAxisColour);
    out +=
        text(sx(v), bottom + 16, (last && bar.clippedTop ? "\u2265 " : "") + formatTick(v, t.step),
             "middle", 11, "class=\"tick\"");
  }
  out += text((left + right) / 2, bottom + 34, bar.label, "middle", 11);
  out += "</svg>";
  return out;
}

std::string svgDocument(const std::string& svgElement) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + svgElement + "\n";
}

std::vector<std::string> wrapSvgText(std::string_view text, double maxWidthPx, double fontSizePx) {
  const double scale = fontSizePx / kFontSize;
  std::vector<std::string> lines;
  std::string current;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t space = std::min(text.find(' ', at), text.size());
    const std::string word(text.substr(at, space - at));
    const std::string joined = current.empty() ? word : current + " " + word;
    if (!current.empty() && textWidth(joined) * scale > maxWidthPx) {
      lines.push_back(current);
      current = word;
    } else {
      current = joined;
    }
    at = space + 1;
  }
  if (!current.empty() || lines.empty()) lines.push_back(current);
  return lines;
}

}  // namespace warpcheck::svg
