#include <warpcheck/validate/sweep/sweep_runner.h>

#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/experiment/experiment_runner.h>
#include <warpcheck/validate/report/csv_text.h>
#include <warpcheck/validate/report/results_writer.h>

namespace warpcheck {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kManifestFormat = "warpcheck-sweep/1";

/// A JSON file's text; bytes that are not UTF-8 (a file name's) become U+FFFD rather than
/// ending the sweep (issue 25 item 4).
std::string fileText(const json& j) {
  return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n";
}

RefreshPolicy refreshFrom(const json& r) {
  RefreshPolicy p;
  p.kind = r["policy"] == "closed" ? RefreshPolicy::Kind::Closed : RefreshPolicy::Kind::Open;
  p.interval = r["interval"].get<int>();
  p.thresholdPx = r["threshold_px"].get<double>();
  p.predictor = r["predictor"] == "bound" ? RefreshPolicy::Predictor::Bound
                                          : RefreshPolicy::Predictor::Sample;
  p.sampleStridePx = r["sample_stride_px"].get<int>();
  p.initialInterval = r["initial_interval"].get<int>();
  p.maxInterval = r["max_interval"].get<int>();
  return p;
}

/// The experiment of one job: its resolved scene and path, written beside it in `dir`.
ExperimentConfig experimentFor(const SweepJob& job, const std::string& dir) {
  const json& c = job.config;
  const json& run = c["run"];
  ExperimentConfig e;
  e.file = dir + "/job.json";
  e.name = job.id;
  e.sceneFile = dir + "/scene.json";
  SequenceSpec s;
  s.name = c["path"]["name"].get<std::string>();
  s.pathFile = dir + "/path.json";
  s.refresh = refreshFrom(c["refresh"]);
  const std::string rule = c["linearization"].get<std::string>();
  s.linearization = rule == "start" ? LinearizationRule::kStart
                    : rule == "end" ? LinearizationRule::kEnd
                                    : LinearizationRule::kHalf;
  e.sequences.push_back(s);
  e.occlusion = run["occlusion"].get<bool>();
  e.imageMetrics = run["image_metrics"].get<bool>();
  e.timingRepeats = run["timing_repeats"].get<int>();
  e.searchLongestInterval = run["search_longest_interval"].get<bool>();
  e.frameLimit = run["frame_limit"].get<int>();
  return e;
}

/// Mean over warped frames (refreshes excluded: their error is 0 by construction) of the
/// per-frame mean EPE on the `all` set; NaN when nothing was warped.
double meanOverWarped(const SequenceResult& r, Comparison c) {
  double sum = 0;
  size_t n = 0;
  for (const FrameRecord& f : r.frames) {
    if (f.refreshed) continue;
    sum += f.metrics[c].all.meanPx;
    ++n;
  }
  return n ? sum / double(n) : NAN;
}

std::string numberField(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);  // shortest round trip: the CSV reads back bit for bit
}

/// summary.csv's values for a finished run (sweepSummaryColumns order).
std::vector<std::string> summaryValues(const ExperimentOutcome& out) {
  const SequenceResult& r = out.sequences.front();
  return {"ok",
          "",
          std::to_string(r.frames.size()),
          std::to_string(r.bases.size()),
          numberField(r.refreshAvg),
          numberField(r.maxMeanPx[kTotal]),
          numberField(r.maxMeanPx[kSmallRotation]),
          numberField(r.maxMeanPx[kLinearization]),
          numberField(meanOverWarped(r, kTotal)),
          numberField(meanOverWarped(r, kSmallRotation)),
          numberField(meanOverWarped(r, kLinearization)),
          std::to_string(r.longestIntervalUnderThreshold),
          r.longestIntervalCapped ? "1" : "0",
          numberField(r.gains.opsModel),
          numberField(r.gains.measured),
          numberField(r.gains.measuredVsIncrementalDi),
          numberField(out.metadata.wallSeconds)};
}

std::vector<std::string> failedValues(const std::string& error) {
  std::vector<std::string> v(sweepSummaryColumns().size(), "nan");
  v[0] = "failed";
  v[1] = error;
  return v;
}

std::vector<std::string> jobIds(const json& manifest) {
  std::vector<std::string> ids;
  for (const json& j : manifest.at("jobs")) ids.push_back(j.at("id").get<std::string>());
  return ids;
}

/// Entries of DIR other than this project's hidden temporaries.
bool hasVisibleEntries(const std::string& dir) {
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind(".wc-", 0) != 0) return true;
  }
  return false;
}

/// create_directories, with a one-line exit 2 naming the directory (a /proc path, a read-only
/// file system) instead of a raw filesystem_error.
void createOutDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(dir, "--out",
                     fmt::format("cannot create the directory ({})",
                                 ec ? ec.message() : "a file of that name exists"));
  }
}

void checkManifest(const SweepSpec& spec, const std::string& dir, const std::string& manifestFile) {
  json existing;
  try {
    existing = loadJsonFile(manifestFile);
    if (existing.value("format", "") != kManifestFormat) throw InputError(manifestFile, "/format", "");
    jobIds(existing);
  } catch (const std::exception&) {
    throw InputError(manifestFile, "--out",
                     fmt::format("{} is not a readable sweep manifest ({}); use another --out",
                                 manifestFile, kManifestFormat));
  }
  const json mine = sweepManifest(spec);
  if (jobIds(existing) == jobIds(mine)) return;
  throw InputError(spec.file, "--out",
                   fmt::format("{} was made by a different sweep file, {} ({} jobs; this one has "
                               "{}, or other ids); use another --out or the same sweep file",
                               dir, existing.value("sweep_file", std::string("?")),
                               existing["jobs"].size(), mine["jobs"].size()));
}

}  // namespace

const std::vector<std::string>& sweepSummaryColumns() {
  static const std::vector<std::string> columns = {
      "status", "error", "frames", "bases", "refresh_avg", "max_total_px",
      "max_small_rotation_px", "max_linearization_px", "mean_total_px", "mean_small_rotation_px",
      "mean_linearization_px", "longest_interval_under_threshold", "longest_interval_capped",
      "gain_ops_model",
      // Timing columns last (kSweepTimingColumns): they differ between runs of the same job.
      "gain_measured", "gain_measured_vs_incremental_di", "job_wall_s"};
  return columns;
}

std::vector<std::string> sweepCsvHeader() {
  std::vector<std::string> h = {"id"};
  h.insert(h.end(), std::begin(kSweepAxes), std::end(kSweepAxes));
  h.insert(h.end(), sweepSummaryColumns().begin(), sweepSummaryColumns().end());
  return h;
}

const std::vector<std::string>& sweepJobEntries() {
  static const std::vector<std::string> names = {"job.json", "scene.json", "path.json",
                                                 "frames.csv", "summary.csv", "summary.json"};
  return names;
}

json sweepManifest(const SweepSpec& spec) {
  json jobs = json::array();
  for (const SweepJob& job : spec.jobs) jobs.push_back({{"id", job.id}, {"axes", job.axisText}});
  return {{"format", kManifestFormat},
          {"sweep_file", spec.file},
          {"name", spec.name},
          {"description", spec.description},
          {"threshold_px", spec.thresholdPx},
          {"warpcheck_version", WARPCHECK_VERSION},
          {"axes", std::vector<std::string>(std::begin(kSweepAxes), std::end(kSweepAxes))},
          {"jobs", jobs}};
}

void prepareSweepDirectory(const SweepSpec& spec, const std::string& dir) {
  std::error_code ec;
  const std::string manifestFile = dir + "/sweep.json";
  // The rule of every output directory (raytrace/io/staged_directory.h): not a link.
  if (fs::is_symlink(fs::symlink_status(dir, ec))) {
    throw InputError(dir, "--out", symlinkProblem(dir));
  }
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw InputError(dir, "--out", "exists and is not a directory");
    if (fs::exists(manifestFile, ec)) {
      checkManifest(spec, dir, manifestFile);
    } else if (hasVisibleEntries(dir)) {
      throw InputError(dir, "--out",
                       "is not empty and holds no sweep.json (not a sweep directory); use an "
                       "empty or new directory");
    }
  } else {
    checkOutputPath(dir, "--out");  // its parent exists and is writable
    createOutDirectory(dir);
  }
  // The manifest comes before jobs/, so a shard starting at the same moment sees either an
  // empty directory or the manifest (the same bytes from every shard of one sweep).
  writeFileAtomically(manifestFile, fileText(sweepManifest(spec)));
  createOutDirectory(dir + "/jobs");
}

std::string jobDirectory(const std::string& dir, const std::string& id) {
  return dir + "/jobs/" + id;
}

bool jobComplete(const std::string& dir, const std::string& id) {
  std::error_code ec;
  return fs::is_regular_file(jobDirectory(dir, id) + "/summary.json", ec);
}

void runSweepJob(const SweepSpec& spec, const SweepJob& job, const std::string& dir) {
  StagedDirectory staged(jobDirectory(dir, job.id), "--out", sweepJobEntries());
  const std::string at = staged.path();
  writeFileAtomically(at + "/job.json",
                      fileText({{"id", job.id},
                                {"index", job.index},
                                {"sweep_file", spec.file},
                                {"axes", job.axisText},
                                {"config", job.config}}));
  writeFileAtomically(at + "/scene.json", fileText(job.config["scene"]));
  writeFileAtomically(at + "/path.json", fileText(job.config["path"]));
  std::vector<std::string> values;
  try {
    const ExperimentOutcome out =
        runExperiment(experimentFor(job, at), "warpcheck sweep " + spec.file + " job " + job.id);
    writeFileAtomically(at + "/frames.csv", framesCsv(out.sequences));
    values = summaryValues(out);
  } catch (const std::exception& e) {
    // A job that cannot run is a result too (listed in the report with its error); the rest of
    // the sweep goes on.
    // The engine names the staged files; name them where they will be once the job is complete.
    std::string message = e.what();
    for (size_t pos; (pos = message.find(staged.path())) != std::string::npos;) {
      message.replace(pos, staged.path().size(), staged.finalPath());
    }
    values = failedValues(message);
  }
  std::vector<std::string> row = {job.id};
  row.insert(row.end(), job.axisText.begin(), job.axisText.end());
  row.insert(row.end(), values.begin(), values.end());
  const std::vector<std::string> header = sweepCsvHeader();
  writeFileAtomically(at + "/summary.csv", report::csvRow(header) + report::csvRow(row));
  json summary = json::object();
  for (size_t i = 0; i < header.size(); ++i) summary[header[i]] = row[i];
  // Written last: its presence marks the job complete (docs/sweeps.md).
  writeFileAtomically(at + "/summary.json", fileText(summary));
  staged.commit();
}

SweepRunOutcome runSweep(const SweepSpec& spec, const std::string& dir,
                         const SweepRunOptions& options) {
  prepareSweepDirectory(spec, dir);
  std::vector<size_t> todo;
  SweepRunOutcome outcome;
  for (const size_t j : shardJobs(spec.jobs.size(), options.shard)) {
    if (options.resume && jobComplete(dir, spec.jobs[j].id)) {
      ++outcome.skipped;
    } else {
      todo.push_back(j);
    }
  }
  const long long total = (long long)(todo.size() + outcome.skipped);
  std::atomic<size_t> next{0};
  std::mutex mutex;
  long long done = (long long)outcome.skipped;
  if (options.onProgress) options.onProgress(done, total);
  std::exception_ptr firstFailure;
  const auto worker = [&] {
    for (size_t k = next++; k < todo.size(); k = next++) {
      try {
        runSweepJob(spec, spec.jobs[todo[k]], dir);
      } catch (...) {
        // Not a job's own failure (that is recorded in its summary) but the sweep's, e.g. a
        // full disk: stop handing out jobs and rethrow once every worker has stopped.
        const std::lock_guard lock(mutex);
        if (!firstFailure) firstFailure = std::current_exception();
        next = todo.size();
        return;
      }
      const std::lock_guard lock(mutex);
      ++outcome.ran;
      if (options.onProgress) options.onProgress(++done, total);
    }
  };
  const int threads = std::max(1, std::min<int>(options.parallelJobs, int(todo.size())));
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::jthread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  }
  if (firstFailure) std::rethrow_exception(firstFailure);
  outcome.sweepComplete = true;
  for (const SweepJob& job : spec.jobs) {
    if (!jobComplete(dir, job.id)) {
      outcome.sweepComplete = false;
      break;
    }
  }
  for (const size_t j : todo) {
    const json s = loadJsonFile(jobDirectory(dir, spec.jobs[j].id) + "/summary.json");
    if (s.value("status", "") != "ok") ++outcome.failed;
  }
  return outcome;
}

std::string sweepJobListing(const SweepSpec& spec, Shard shard) {
  std::string out;
  for (const size_t j : shardJobs(spec.jobs.size(), shard)) {
    const SweepJob& job = spec.jobs[j];
    out += job.id;
    for (size_t a = 0; a < kSweepAxisCount; ++a) {
      out += fmt::format(" {}={}", kSweepAxes[a], job.axisText[a]);
    }
    out += "\n";
  }
  return out;
}

}  // namespace warpcheck
