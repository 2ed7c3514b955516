#include "cli_sweep.h"

#include <fmt/format.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/report/sweep_report.h>
#include <warpcheck/validate/sweep/sweep_file.h>
#include <warpcheck/validate/sweep/sweep_merge.h>
#include <warpcheck/validate/sweep/sweep_runner.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "progress.h"

namespace warpcheck {

namespace {

struct SweepArgs {
  std::string sweep, out, shard;
  bool resume = false, list = false, shardGiven = false;
  int jobs = 1;
};

/// --shard, else the Slurm array task's shard, else the whole sweep (docs/sweeps.md).
Shard chosenShard(const SweepArgs& args) {
  // Given means given: --shard "" is a bad shard, not the whole sweep.
  if (args.shardGiven) return parseShard(args.shard);
  if (const auto slurm = shardFromSlurm(processEnv)) return *slurm;
  return Shard{};
}

void runSweepCommand(const SweepArgs& args) {
  const Shard shard = chosenShard(args);
  const SweepSpec spec = loadSweep(args.sweep);
  if (args.list) {
    std::cout << sweepJobListing(spec, shard);
    return;
  }
  if (args.out.empty()) throw InputError("", "--out", "required unless --list is given");
  ProgressLine progress(fmt::format("sweep {} [shard {}/{}]", spec.name, shard.index, shard.count));
  SweepRunOptions options;
  options.shard = shard;
  options.resume = args.resume;
  options.parallelJobs = args.jobs;
  options.onProgress = [&progress](long long done, long long total) {
    progress.setTotal(total);
    progress.update(done);
  };
  const SweepRunOutcome outcome = runSweep(spec, args.out, options);
  progress.finish();
  std::cout << fmt::format("shard {}/{}: ran {} jobs, skipped {} complete, {} failed\n",
                           shard.index, shard.count, outcome.ran, outcome.skipped, outcome.failed);
  if (!outcome.sweepComplete) {
    std::cout << fmt::format("the sweep is not complete yet in {}; when every shard is done, "
                             "merge with: warpcheck report {}\n",
                             args.out, args.out);
    return;
  }
  // Every job is complete: this run merges (the same result as `warpcheck report DIR`).
  writeSweepCsv(args.out);
  writeSweepReport(args.out);
  cli::reportOutput(args.out + "/sweep.csv");
  cli::reportOutput(args.out + "/report/sweep.html");
}

}  // namespace

void addSweepCommand(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Run a sweep file's jobs (per-DOF grids of speed, refresh interval, resolution, …) into "
      "DIR/jobs/<id>/; merges DIR/sweep.csv and the sweep report once every job is complete");
  cmd->add_option("sweep", args->sweep, "Sweep JSON (scenes/sweeps/*.json)")->required();
  cmd->add_option("--out", args->out, "Output directory (required unless --list)");
  CLI::Option* shard = cmd->add_option("--shard", args->shard,
                  "Run shard i of N (i = 1..N); default: the Slurm array task's "
                  "(SLURM_ARRAY_TASK_ID - MIN + 1 of COUNT), else all jobs");
  cmd->add_flag("--resume", args->resume, "Skip jobs that are complete in DIR");
  cmd->add_option("--jobs", args->jobs, "Jobs run at once (they share --threads)")
      ->check(CLI::Range(1, 256));
  cmd->add_flag("--list", args->list, "Print the jobs (id and axis values) without running them");
  cmd->callback([args, shard] {
    args->shardGiven = shard->count() > 0;
    runSweepCommand(*args);
  });
}

}  // namespace warpcheck
