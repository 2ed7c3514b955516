#include "cli_run.h"

#include <fmt/format.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/validate/experiment/experiment_runner.h>
#include <warpcheck/validate/report/report.h>
#include <warpcheck/validate/report/results_writer.h>
#include <warpcheck/validate/report/table3_columns.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "progress.h"

namespace warpcheck {

namespace {

/// Largest --frames: the experiment key "frame_limit" has the same cap.
constexpr long long kMaxFrameLimit = 1000000;

/// The options `run` and `paper` share; `experiment` is positional for `run` and an option
/// for `paper`.
struct RunArgs {
  std::string experiment, out;
  int frameLimit = 0;
  bool noReport = false;
  bool profile = false;
};

/// What differs between `run` and `paper` once the experiment file is known.
struct RunFlavour {
  std::string command;  ///< echoed into results.json
  Table3File table3 = Table3File::kOmit;
};

void addSharedOptions(CLI::App& cmd, RunArgs& args) {
  // A validator of our own: CLI11's NonNegativeNumber prints its bound, DBL_MAX, in full.
  cmd.add_option("--frames", args.frameLimit, "Run at most this many frames per path (0 = all)")
      ->check(CLI::Validator(
          [](const std::string& value) -> std::string {
            long long n = -1;
            if (!CLI::detail::lexical_cast(value, n) || n < 0 || n > kMaxFrameLimit) {
              return fmt::format("must be an integer >= 0 (at most {}), got '{}'", kMaxFrameLimit,
                                 value);
            }
            return {};
          },
          "INT >= 0"));
  cmd.add_flag("--no-report", args.noReport, "Skip writing DIR/report/");
  cmd.add_flag("--profile", args.profile,
               "Print the wall time of each phase of the run (also written to results.json)");
}

/// Checks that the output directory can be written (or created) before any work starts,
/// without creating it: a run that fails on its inputs leaves nothing behind.
void checkOutputDir(const std::string& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec)) {
    throw InputError(dir, "--out", "exists and is not a directory");
  }
  if (std::filesystem::is_directory(dir)) {
    checkOutputPath(dir + "/results.json", "--out");
  } else {
    checkOutputPath(dir, "--out");  // its parent must exist and be writable
  }
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

ExperimentOutcome runWithProgressLine(const ExperimentConfig& config, const std::string& command) {
  ProgressLine progress(config.name);
  ExperimentOutcome outcome = runExperiment(
      config, command, [&progress](const std::string& label, long long done, long long total) {
        progress.setLabel(label);
        progress.setTotal(total);
        progress.update(done);
      });
  progress.finish();
  return outcome;
}

/// Runs the experiment, writes its results (and report), prints Table 3 and the written files.
void runAndWrite(ExperimentConfig config, const RunArgs& args, const RunFlavour& flavour) {
  const auto started = std::chrono::steady_clock::now();
  if (args.frameLimit > 0) config.frameLimit = args.frameLimit;
  checkOutputDir(args.out);
  // Everything goes to a staging directory beside --out, moved into place last
  // (docs/design.md §8): --out holds one complete run, never a mix of two.
  StagedDirectory staged(args.out, "--out", resultsEntries());
  ExperimentOutcome outcome = runWithProgressLine(config, flavour.command);
  if (args.profile) outcome.metadata.phases = outcome.profile.phases();
  {
    ScopedPhase phase(&outcome.profile, "write_results");
    writeResults(staged.path(), config, outcome.sequences, outcome.metadata, flavour.table3);
  }
  if (!args.noReport) {
    ScopedPhase phase(&outcome.profile, "write_report");
    writeReport(staged.path(), args.out);
  }
  staged.commit();

  report::printTable3(std::cout, report::table3Rows(outcome.sequences));
  if (flavour.table3 == Table3File::kWrite) {
    std::cout << fmt::format("paper run took {:.1f} s\n", outcome.metadata.wallSeconds);
    cli::reportOutput(args.out + "/table3.csv");
  }
  if (args.profile) {
    // The engine's phases plus the writing, against the wall time up to here.
    std::cout << "profile (wall seconds per phase; results.json holds the engine's part):\n"
              << phaseTable(outcome.profile, secondsSince(started));
  }
  cli::reportOutput(args.out + "/results.json");
  cli::reportOutput(args.out + "/frames.csv");
  if (!args.noReport) cli::reportOutput(args.out + "/report/index.html");
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run",
                                     "Run an experiment file: every sequence, every "
                                     "model, metrics per frame; writes results.json and "
                                     "frames.csv");
  cmd->add_option("experiment", args->experiment, "Experiment JSON (scenes/experiments/*.json)")
      ->required();
  cmd->add_option("--out", args->out, "Output directory")->required();
  addSharedOptions(*cmd, *args);
  cmd->callback([args] {
    runAndWrite(loadExperiment(args->experiment), *args,
                {"warpcheck run " + args->experiment, Table3File::kOmit});
  });
}

void addPaperCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  args->out = "reports/paper";
  CLI::App* cmd = app.add_subcommand(
      "paper",
      "Reproduce the paper's Table 3 with ray-traced ground truth: seven sequences on "
      "scenes/hills.json at 320x240 (the main job)");
  cmd->add_option("--out", args->out, "Output directory");
  cmd->add_option("--experiment", args->experiment,
                  "Experiment file to run instead of scenes/experiments/paper.json");
  addSharedOptions(*cmd, *args);
  cmd->callback([args] {
    const std::string file =
        args->experiment.empty() ? scenesDirectory() + "/experiments/paper.json" : args->experiment;
    runAndWrite(loadExperiment(file), *args, {"warpcheck paper", Table3File::kWrite});
  });
}

}  // namespace warpcheck
