#pragma once
/// A small SVG writer for the report's plots: line plots with refresh markers and
/// threshold lines, grouped bar charts and colour bars. No plotting library in Debian's C++
/// package set fits (they need a GUI toolkit, a Python runtime or write raster images only), so
/// the few chart types a report needs are written here directly as SVG 1.1 text.
///
/// Every chart has a title, axis labels with units, tick labels at "nice" values (1, 2, 5 × 10^k,
/// Heckbert, Graphics Gems I, "Nice numbers for graph labels") and a legend; colours are the
/// Okabe–Ito colour-blind-safe palette, and series also differ by dash pattern so the chart
/// reads in grey scale too. Output is well-formed XML (every element closed, text escaped) so
/// it can be inlined into the XHTML-parsable index.html and checked by an XML parser.
///
/// Elements carry classes and data-* attributes a test (or a reader's script) can check against
/// the data: `refresh-marker` polygons with `data-frame`, `series` polylines with `data-series`
/// and `data-points`, `bar` rectangles with `data-series`, `data-category`, `data-value`.
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck::svg {

/// Okabe & Ito (2008), "Color Universal Design": eight colours distinguishable under the common
/// colour-vision deficiencies.
namespace okabe_ito {
inline constexpr const char* kBlack = "#000000";
inline constexpr const char* kOrange = "#E69F00";
inline constexpr const char* kSkyBlue = "#56B4E9";
inline constexpr const char* kBluishGreen = "#009E73";
inline constexpr const char* kYellow = "#F0E442";
inline constexpr const char* kBlue = "#0072B2";
inline constexpr const char* kVermillion = "#D55E00";
inline constexpr const char* kReddishPurple = "#CC79A7";
}  // namespace okabe_ito

/// Escapes &, <, >, " and ' for XML text and attribute values.
std::string escapeXml(std::string_view text);

/// `text` split at spaces into lines no wider than `maxWidthPx` at `fontSizePx` (the layout's
/// generous glyph-width estimate; a single word wider than that stays whole): SVG text does
/// not wrap by itself, and a title wider than its plot is cut at the plot's edge.
std::vector<std::string> wrapSvgText(std::string_view text, double maxWidthPx, double fontSizePx);

/// Axis ticks at 1, 2 or 5 × 10^k covering [lo, hi]: `lo`/`hi` are widened to multiples of the
/// step (the axis range), `values` are the tick positions.
struct Ticks {
  double lo = 0, hi = 1, step = 1;
  std::vector<double> values;
};
/// About `target` ticks. A degenerate range (lo == hi) is widened around it; non-finite input
/// gives the default [0, 1].
Ticks niceTicks(double lo, double hi, int target);
/// Tick label: as many decimals as the step needs (at most 4), otherwise scientific notation.
std::string formatTick(double value, double step);

/// A polyline series; NaN y values break the line (missing or undefined values are not joined).
struct Series {
  std::string key;    ///< data-series attribute, e.g. "total"
  std::string label;  ///< legend text
  std::vector<double> x, y;
  std::string colour = okabe_ito::kBlue;
  std::string dash;  ///< stroke-dasharray, empty for solid
  double strokeWidth = 1.5;
};

/// Star markers (the paper's Figs. 3–6 mark refreshes with stars), one per point, each with
/// class `cssClass` and data-frame = its x value.
struct Markers {
  std::string label;
  std::string cssClass = "refresh-marker";
  std::vector<double> x, y;
  std::string colour = okabe_ito::kVermillion;
  std::string xName = "frame";  ///< the tooltip reads "<label> at <xName> <x>"
};

/// A horizontal reference line (e.g. the closed-loop threshold).
struct ReferenceLine {
  std::string label;
  double y = 0;
  std::string colour = okabe_ito::kBlack;
  std::string dash = "2 4";
};

struct LinePlot {
  std::string title, xLabel, yLabel;
  std::vector<Series> series;  ///< legend order; the first is drawn last (on top)
  std::vector<Markers> markers;
  std::vector<ReferenceLine> references;
  int width = 760, height = 380;
  bool yFromZero = true;  ///< errors are non-negative: start the y axis at 0
  double minXStep = 0;    ///< smallest x tick step (1 for frame numbers and offsets)
  int xTickTarget = 9;    ///< about this many x ticks (fewer on narrow plots)
};
/// The plot as an `<svg>` element (no XML declaration, so it can be inlined).
std::string renderLinePlot(const LinePlot& plot);

/// Grouped bars: values[s][c] is series s at category c. NaN values draw no bar but an "n/a"
/// label, so a missing value is never shown as zero.
struct BarSeries {
  std::string key, label;
  std::vector<double> values;
  std::string fill = okabe_ito::kBlue;
  std::string stroke = "none";
};
struct BarChart {
  std::string title, xLabel, yLabel;
  std::vector<std::string> categories;
  std::vector<BarSeries> series;
  int width = 760, height = 360;
};
std::string renderBarChart(const BarChart& chart);

/// A horizontal colour bar for an image's colour map: `colours` are sampled evenly from the
/// low to the high end of [0, maxValue]; ticks and the label (with unit) below it. With
/// `clippedTop`, the last tick reads "≥ max" because larger values are shown in the top colour.
struct ColourBar {
  std::string label;
  std::vector<std::string> colours;  ///< "#RRGGBB", low to high
  double maxValue = 1;
  bool clippedTop = false;
  int width = 360, height = 64;
};
std::string renderColourBar(const ColourBar& bar);

/// The standalone-file form of an inline `<svg>` element: XML declaration + element + newline.
std::string svgDocument(const std::string& svgElement);

}  // namespace warpcheck::svg
