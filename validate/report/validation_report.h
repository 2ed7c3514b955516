#pragma once
/// The HTML report of `warpcheck validate` (docs/validate-your-warp.md "The report"), in the
/// style of the run report (report.h): the verdict of the gates, the summary over pairs, the
/// error against the frame offset k − b and against each DOF's magnitude, the worst pair's
/// error heatmap and colour-coded flow beside the truth, the per-sequence summaries and a table
/// of the pairs that are missing or failed.
#include <warpcheck/validate/warps/validation.h>

#include <string>
#include <vector>

namespace warpcheck::report {

/// Writes `reportDir`/index.html and its images (`reportDir`/images/*.png) for `result`.
/// `reportDir` must exist (it is inside the staged output directory).
void writeValidationReport(const std::string& reportDir, const ValidationResult& result,
                           const std::vector<Gate>& gates, const GateVerdict& verdict);

/// The report page alone (no images are written): for tests and for writeValidationReport.
/// `worstImages` says whether the worst pair's PNGs exist beside it.
std::string validationIndexHtml(const ValidationResult& result, const std::vector<Gate>& gates,
                                const GateVerdict& verdict, bool worstImages);

}  // namespace warpcheck::report
