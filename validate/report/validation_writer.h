#pragma once
/// Output of `warpcheck validate` (docs/design.md §5 "Validation", docs/validate-your-warp.md):
/// `OUT/pairs.csv` (one row per pair) and `OUT/results.json` (the same per pair, a summary, the
/// candidate and the gates). OUT appears complete or not at all: the files are written into a
/// hidden staging directory beside OUT, which then replaces OUT by rename.
#include <warpcheck/validate/warps/validation.h>

#include <string>
#include <vector>

namespace warpcheck {

/// Format name and version of the validation results.json.
inline constexpr const char* kValidationFormat = "warpcheck-validation";
inline constexpr int kValidationVersion = 1;

/// The pairs.csv columns, in order: base, target, offset, status, p_tx … p_rz, then for flow
/// warps candidate_<set>_<stat> for set in kSetNames and stat in kStatNames, then
/// candidate_<set>_density for each set; for image warps instead the image statistics
/// (gateStatNames(kImage): image_psnr_db, image_ssim, image_hole_frac, then the same with
/// _covisible, then with _disoccluded). The flow columns are omitted in image mode, not left
/// empty: an image warp has no flow, and an empty cell already means "pair not ok".
std::vector<std::string> validationCsvHeader(WarpProduct product = WarpProduct::kFlow);

/// pairs.csv text (numbers round-trip; non-ok pairs have empty statistic cells; a statistic
/// that cannot be computed is "nan").
std::string validationCsv(const ValidationResult& result);

/// results.json text (non-finite numbers are null). No time stamps: the same inputs give the
/// same bytes for any thread count.
std::string validationJson(const ValidationResult& result, const std::vector<Gate>& gates,
                           const GateVerdict& verdict);

/// Checks before any work that `outDir` can be written (a writable directory, or missing with a
/// writable nearest ancestor); InputError naming "--out" otherwise.
void checkValidationOut(const std::string& outDir);

/// `DATASET/validation/<warp name>`, the default OUT; InputError (exit 2) if DATASET/validation
/// is a symbolic link (the default would leave the dataset; issue 25 item 16).
std::string defaultValidationOut(const std::string& datasetDir, const std::string& warpName);

/// Whether the HTML report (OUT/report/, validation_report.h) is written beside the data.
enum class ValidationReport : bool { kNo, kYes };

/// The entries a validation writes into OUT (pairs.csv, results.json, report): an existing OUT
/// holding anything else is refused (raytrace/io/staged_directory.h).
std::vector<std::string> validationEntries();

/// Writes pairs.csv, results.json and (with kYes) report/ into the existing directory `dir`
/// (the staging directory of OUT).
void writeValidationFiles(const std::string& dir, const ValidationResult& result,
                          const std::vector<Gate>& gates, const GateVerdict& verdict,
                          ValidationReport report);

/// Writes the validation into `outDir` (created with its parents), replacing an earlier OUT as
/// a whole through a staging directory (raytrace/io/staged_directory.h). On failure nothing
/// partial is left under OUT.
void writeValidation(const std::string& outDir, const ValidationResult& result,
                     const std::vector<Gate>& gates, const GateVerdict& verdict,
                     ValidationReport report = ValidationReport::kYes);

}  // namespace warpcheck
