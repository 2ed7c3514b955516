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
/// The whole of DIR/report/ is written into a staging directory beside it and moved into place
/// last (raytrace/io/staged_directory.h, docs/design.md §8): a failed or killed report leaves the
/// previous report, complete, or none. docs/report-notes.md describes every element.
#include <string>
#include <vector>

namespace warpcheck {

/// Writes `resultsDir`/report/. Throws InputError when results.json is missing or malformed, or
/// a worst-frame EXR is corrupt; a missing worst-frame EXR only leaves its section out (with a
/// note in the report). `shownDir` is the results directory the pages name (default
/// `resultsDir`; `run` writes the report while its results are still staged).
void writeReport(const std::string& resultsDir, const std::string& shownDir = "");

/// The entries writeReport() writes into DIR/report/.
inline const std::vector<std::string>& reportEntries() {
  static const std::vector<std::string> names = {"index.html", "summary.md", "plots", "images",
                                                 "data"};
  return names;
}

}  // namespace warpcheck
