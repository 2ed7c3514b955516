// The sweep layer's overhead against the jobs it runs (docs/sweeps.md "Scaling"): parsing and
// expanding the shipped per-DOF sweep (which includes resolving and parsing every job's scene and
// camera path, and hashing its configuration), one job id, and the merge of a 140-job directory,
// beside one real job of that sweep (320x240, 48 frames).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/validate/report/csv_text.h>
#include <warpcheck/validate/sweep/sweep_file.h>
#include <warpcheck/validate/sweep/sweep_merge.h>
#include <warpcheck/validate/sweep/sweep_runner.h>

#include <filesystem>
#include <unistd.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

const std::string kPerDof = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/sweeps/per-dof.json";

void BM_SweepParseExpandHash(benchmark::State& state) {
  size_t jobs = 0;
  for (auto _ : state) {
    const SweepSpec spec = loadSweep(kPerDof);
    jobs = spec.jobs.size();
    benchmark::DoNotOptimize(spec.jobs.back().id);
  }
  state.counters["jobs"] = double(jobs);
}
BENCHMARK(BM_SweepParseExpandHash)->Unit(benchmark::kMillisecond);

void BM_SweepJobId(benchmark::State& state) {
  const SweepSpec spec = loadSweep(kPerDof);
  for (auto _ : state) benchmark::DoNotOptimize(jobId(spec.jobs[17].config, WARPCHECK_VERSION));
}
BENCHMARK(BM_SweepJobId)->Unit(benchmark::kMicrosecond);

/// A complete sweep directory of per-dof's 140 jobs with synthetic summaries: the merge reads
/// the same files whatever their numbers.
std::string syntheticSweepDir(const SweepSpec& spec) {
  const std::string dir = fs::temp_directory_path() / fmt::format("wc_bench_sweep_{}", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir + "/jobs");
  writeFileAtomically(dir + "/sweep.json", sweepManifest(spec).dump(1));
  const auto header = sweepCsvHeader();
  for (const SweepJob& job : spec.jobs) {
    fs::create_directories(jobDirectory(dir, job.id));
    std::vector<std::string> row = {job.id};
    row.insert(row.end(), job.axisText.begin(), job.axisText.end());
    row.push_back("ok");
    row.push_back("");
    while (row.size() < header.size()) row.push_back("0.123456789012345");
    writeFileAtomically(jobDirectory(dir, job.id) + "/summary.csv",
                        report::csvRow(header) + report::csvRow(row));
    writeFileAtomically(jobDirectory(dir, job.id) + "/summary.json", "{}");
  }
  return dir;
}

void BM_SweepMerge(benchmark::State& state) {
  const SweepSpec spec = loadSweep(kPerDof);
  const std::string dir = syntheticSweepDir(spec);
  for (auto _ : state) writeSweepCsv(dir);
  state.counters["jobs"] = double(spec.jobs.size());
  fs::remove_all(dir);
}
BENCHMARK(BM_SweepMerge)->Unit(benchmark::kMillisecond);

/// One real job of the shipped sweep (Tz at 1x, refresh 12): what the overhead is measured against.
void BM_SweepOneJob(benchmark::State& state) {
  const SweepSpec spec = loadSweep(kPerDof);
  const std::string dir = fs::temp_directory_path() / fmt::format("wc_bench_job_{}", getpid());
  fs::remove_all(dir);
  prepareSweepDirectory(spec, dir);
  const SweepJob& job = spec.jobs[2 * 20 + 1 * 4 + 1];  // Tz (3rd dof), speed 1x, refresh 12
  for (auto _ : state) runSweepJob(spec, job, dir);
  state.SetLabel(fmt::format("{} {} refresh {}", job.axisText[0], job.axisText[1], job.axisText[2]));
  fs::remove_all(dir);
}
BENCHMARK(BM_SweepOneJob)->Unit(benchmark::kSecond)->Iterations(3);

}  // namespace
}  // namespace warpcheck

BENCHMARK_MAIN();
