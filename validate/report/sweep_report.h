#pragma once
/// The sweep report (docs/sweeps.md): DIR/report/sweep.html from DIR/sweep.csv and the manifest
/// DIR/sweep.json, in the style of the run report (report.h) with its SVG charts (report_svg.h):
///
///   1. the planner table — per DOF and speed (and any other axis that varies), the longest
///      open-loop refresh interval of the sweep whose max error stays under the threshold, and
///      the measured gain at that interval: the answer a user came for, first;
///   2. per DOF, error against speed for each refresh interval, the small-rotation and the
///      linearization part each (the paper's Figs. 3–6 across speeds), and a heat map of the
///      total error over speed × interval with the threshold's contour;
///   3. every job of sweep.csv, and the failed jobs with their error.
///
/// Self-contained XHTML-parsable markup (inline SVG and CSS, no script); DIR/report/ is staged
/// and moved into place last (raytrace/io/staged_directory.h).
#include <string>
#include <vector>

namespace warpcheck {

/// Writes DIR/report/sweep.html. InputError when sweep.csv or sweep.json is missing or malformed.
void writeSweepReport(const std::string& sweepDir);

/// The page itself (for tests): from the text of sweep.csv and sweep.json.
std::string sweepReportHtml(const std::string& sweepCsvText, const std::string& manifestText,
                            const std::string& shownDir);

/// RFC 4180 fields of a CSV text (quoted fields may hold commas, quotes and newlines).
std::vector<std::vector<std::string>> parseCsv(const std::string& text);

}  // namespace warpcheck
