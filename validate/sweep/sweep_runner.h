#pragma once
/// Running a sweep's jobs (docs/sweeps.md): each job is one experiment run (the existing engine,
/// validate/experiment/experiment_runner.h) written into DIR/jobs/<id>/ through a staging directory moved
/// into place last (raytrace/io/staged_directory.h), with its summary written last inside it: a job
/// is complete exactly when DIR/jobs/<id>/summary.json exists, and a killed run leaves no
/// truncated file under a final name.
///
/// DIR/sweep.json, the manifest, lists the sweep's jobs (ids and axis values in grid order); it
/// is what `warpcheck report DIR` merges from, and it tells a directory made by another sweep.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <warpcheck/validate/sweep/sweep_file.h>
#include <warpcheck/validate/sweep/sweep_shard.h>

namespace warpcheck {

/// The per-job summary columns of summary.csv and sweep.csv, after the id and the axes.
/// Deterministic columns first; the last kSweepTimingColumns depend on timing.
const std::vector<std::string>& sweepSummaryColumns();
inline constexpr size_t kSweepTimingColumns = 3;

/// The header of summary.csv and sweep.csv: "id", the axes (kSweepAxes), the summary columns.
std::vector<std::string> sweepCsvHeader();

/// The entries a job writes into DIR/jobs/<id>/.
const std::vector<std::string>& sweepJobEntries();

/// The manifest for `spec`: format, sweep file and name, threshold, version, and per job its id
/// and axis values.
nlohmann::json sweepManifest(const SweepSpec& spec);

/// Checks DIR before any job runs and writes the manifest: a DIR made by a different sweep
/// (another job list) is refused naming both sweep files; a non-empty DIR that is not a sweep
/// directory is refused. Safe when several shards start at once.
void prepareSweepDirectory(const SweepSpec& spec, const std::string& dir);

std::string jobDirectory(const std::string& dir, const std::string& id);
bool jobComplete(const std::string& dir, const std::string& id);

struct SweepRunOptions {
  Shard shard;
  bool resume = false;    ///< skip complete jobs
  int parallelJobs = 1;   ///< jobs run at once (each uses the shared TBB pool)
  /// Called after each job of the shard with (jobs done, jobs in the shard).
  std::function<void(long long done, long long total)> onProgress;
};

struct SweepRunOutcome {
  size_t ran = 0, skipped = 0, failed = 0;
  bool sweepComplete = false;  ///< every job of the whole sweep is complete in DIR
};

/// Runs the jobs of `options.shard` into `dir` (prepareSweepDirectory first). A job whose
/// experiment fails is complete too, with status "failed" and the error in its summary.
SweepRunOutcome runSweep(const SweepSpec& spec, const std::string& dir,
                         const SweepRunOptions& options);

/// Runs one job into DIR/jobs/<id>/ (replacing what is there).
void runSweepJob(const SweepSpec& spec, const SweepJob& job, const std::string& dir);

/// `--list`: one line per job of `shard`: id, then axis=value for every axis.
std::string sweepJobListing(const SweepSpec& spec, Shard shard);

}  // namespace warpcheck
