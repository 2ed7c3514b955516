#include <warpcheck/validate/sweep/sweep_merge.h>

#include <fmt/format.h>

#include <filesystem>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/report/csv_text.h>
#include <warpcheck/validate/sweep/sweep_runner.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

/// Largest summary.csv read back (one header and one row; the error text is the only long field).
constexpr size_t kMaxSummaryBytes = 1 << 20;

std::vector<std::string> manifestIds(const std::string& manifestFile) {
  const nlohmann::json m = loadJsonFile(manifestFile);
  std::vector<std::string> ids;
  try {
    for (const auto& job : m.at("jobs")) ids.push_back(job.at("id").get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(manifestFile, "/jobs", fmt::format("not a sweep manifest: {}", e.what()));
  }
  return ids;
}

}  // namespace

bool isSweepDirectory(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir + "/sweep.json", ec);
}

std::string sweepCsv(const std::string& dir) {
  const std::string manifest = dir + "/sweep.json";
  const std::vector<std::string> ids = manifestIds(manifest);
  size_t missing = 0;
  std::string firstMissing;
  for (const std::string& id : ids) {
    if (jobComplete(dir, id)) continue;
    if (missing++ == 0) firstMissing = id;
  }
  if (missing > 0) {
    throw InputError(dir, "jobs/",
                     fmt::format("{} of {} jobs are not complete (first: jobs/{}); run the "
                                 "missing shards, or the sweep again with --resume",
                                 missing, ids.size(), firstMissing));
  }
  const std::string header = report::csvRow(sweepCsvHeader());
  std::string csv = header;
  for (const std::string& id : ids) {
    const std::string file = jobDirectory(dir, id) + "/summary.csv";
    const std::string text = readInputFile(file, kMaxSummaryBytes);
    if (text.compare(0, header.size(), header) != 0) {
      throw InputError(file, "line 1",
                       "the header is not this warpcheck's sweep.csv header (a job written by "
                       "another version?); re-run it");
    }
    const std::string row = text.substr(header.size());
    if (row.empty() || row.back() != '\n') {
      throw InputError(file, "line 2", "expected one data row ending in a newline");
    }
    csv += row;
  }
  return csv;
}

void writeSweepCsv(const std::string& dir) { writeFileAtomically(dir + "/sweep.csv", sweepCsv(dir)); }

}  // namespace warpcheck
