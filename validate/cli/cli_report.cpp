#include "cli_report.h"

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/report/report.h>
#include <warpcheck/validate/report/sweep_report.h>
#include <warpcheck/validate/sweep/sweep_merge.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"

namespace warpcheck {

namespace {

struct ReportArgs {
  std::vector<std::string> dirs;
};

void runReport(const ReportArgs& args) {
  // Check every directory before writing any report (docs/design.md §8: validate before work).
  for (const std::string& dir : args.dirs) {
    std::error_code ec;
    if (!std::filesystem::exists(dir, ec)) throw InputError(dir, "DIR", "does not exist");
    if (!std::filesystem::is_directory(dir, ec)) {
      throw InputError(dir, "DIR", "is not a directory (give a results directory)");
    }
    // A sweep directory (DIR/sweep.json, docs/sweeps.md) is merged instead: sweep.csv first.
    if (isSweepDirectory(dir)) {
      sweepCsv(dir);  // throws for a job that is not complete, before anything is written
      continue;
    }
    if (!std::filesystem::exists(dir + "/results.json", ec)) {
      throw InputError(dir, "DIR",
                       "no results.json in this directory (write one with "
                       "`warpcheck run` or `warpcheck paper`)");
    }
  }
  for (const std::string& dir : args.dirs) {
    if (isSweepDirectory(dir)) {
      writeSweepCsv(dir);
      writeSweepReport(dir);
      cli::reportOutput(dir + "/sweep.csv");
      cli::reportOutput(dir + "/report/sweep.html");
      continue;
    }
    writeReport(dir);
    cli::reportOutput(dir + "/report/index.html");
  }
}

}  // namespace

void addReportCommand(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Write DIR/report/ (index.html with inline SVG plots, PNG images, summary.md, "
      "data copies) for each results directory");
  cmd->add_option("dirs", args->dirs, "Results directories (each holding results.json), or sweep directories (sweep.json: merged into sweep.csv)")
      ->required()
      ->expected(1, -1);
  cmd->callback([args] { runReport(*args); });
}

}  // namespace warpcheck
