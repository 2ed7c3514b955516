#pragma once
/// The report a person reads: turns a results directory (results.json, frames.csv,
/// table3.csv and sequences/<name>/worst_frame.exr, docs/design.md §5) into DIR/report/:
///
///   index.html      self-contained (inline SVG and CSS, PNGs beside it, no script, no network),
///                   well-formed XHTML-parsable markup: run metadata, Table 3 with the paper's
///                   values beside ours, per-DOF charts of max error and gain, per sequence the
///                   per-frame error plot with refresh stars (the paper's Figs. 3–6), the
///                   worst frame's error heatmap, Middlebury flow images, and the splatted
///                   image beside the ray-traced frame with its hole mask
///   summary.md      the same tables in Markdown, linking the plots and images
///   plots/*.svg     every chart as a standalone SVG file
///   images/*.png    colour-wheel legend; images/<sequence>/*.png per sequence
///   data/*          copies of results.json, frames.csv and table3.csv
///
/// Files are written atomically (docs/design.md §8), index.html last, so an index never points at a
/// file that is not complete. docs/report-notes.md describes every element.
#include <string>

namespace warpcheck {

/// Writes `resultsDir`/report/. Throws InputError when results.json is missing or malformed, or
/// a worst-frame EXR is corrupt; a missing worst-frame EXR only leaves its section out (with a
/// note in the report).
void writeReport(const std::string& resultsDir);

}  // namespace warpcheck
