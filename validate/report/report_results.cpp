#include <fmt/format.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/report/report_results.h>

#include <cmath>
#include <limits>

namespace warpcheck::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Frames per sequence the report accepts; far above any real run, it keeps a corrupt file
/// from making the plots allocate without bound (docs/design.md §8).
constexpr size_t kMaxFrames = 10'000'000;

/// Whether a key must be present (missing: InputError) or may be absent (NaN or empty).
enum class Key { kRequired, kOptional };

/// Reads one JSON object level with paths for messages; unknown keys are ignored on purpose
/// (the report reads a subset of a growing contract).
class Reader {
 public:
  Reader(const nlohmann::json& value, const std::string& file, std::string path)
      : value_(value), file_(file), path_(std::move(path)) {
    if (!value_.is_object()) fail("", fmt::format("expected an object, got {}", shortDump(value_)));
  }

  bool has(const char* key) const { return value_.contains(key) && !value_.at(key).is_null(); }
  std::string pathOf(std::string_view key) const { return fmt::format("{}/{}", path_, key); }

  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    throw InputError(file_, key.empty() ? path_ : pathOf(key), what);
  }

  const nlohmann::json& required(const char* key) const {
    if (!value_.contains(key)) fail(key, "missing key");
    return value_.at(key);
  }

  /// A number; null is NaN (the writer's encoding of NaN and ±inf).
  double number(const char* key, Key presence = Key::kRequired) const {
    if (!value_.contains(key)) {
      if (presence == Key::kRequired) fail(key, "missing key");
      return kNaN;
    }
    return asNumber(value_.at(key), pathOf(key));
  }

  double asNumber(const nlohmann::json& v, const std::string& path) const {
    if (v.is_null()) return kNaN;
    if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
    if (!v.is_number()) {
      throw InputError(file_, path, fmt::format("expected a number or null, got {}", shortDump(v)));
    }
    return v.get<double>();
  }

  int integer(const char* key, int lo, int hi) const {
    const double v = number(key);
    if (!(v >= lo && v <= hi) || v != std::floor(v)) {
      fail(key, fmt::format("expected an integer in [{}, {}], got {}", lo, hi,
                            shortDump(value_.at(key))));
    }
    return int(v);
  }

  std::string string(const char* key, Key presence = Key::kRequired) const {
    if (!value_.contains(key) || value_.at(key).is_null()) {
      if (presence == Key::kRequired) fail(key, "missing key");
      return {};
    }
    const auto& v = value_.at(key);
    if (!v.is_string()) fail(key, fmt::format("expected a string, got {}", shortDump(v)));
    return v.get<std::string>();
  }

  Reader object(const char* key) const { return Reader(required(key), file_, pathOf(key)); }

  /// Every numeric member of an object (e.g. max_mean_px) by name.
  std::map<std::string, double> numberMap(const char* key) const {
    std::map<std::string, double> out;
    if (!has(key)) return out;
    const Reader r = object(key);
    for (const auto& [k, v] : r.value_.items()) out[k] = asNumber(v, r.pathOf(k));
    return out;
  }

  const nlohmann::json& value() const { return value_; }
  const std::string& file() const { return file_; }

 private:
  const nlohmann::json& value_;
  const std::string& file_;
  std::string path_;
};

std::map<std::string, std::vector<double>> readPerFrame(const Reader& seq, size_t frames) {
  const Reader pf = seq.object("per_frame");
  std::map<std::string, std::vector<double>> out;
  for (const auto& [key, arr] : pf.value().items()) {
    if (key == "p" || key == "p0") continue;  // 6-vectors; the report does not plot them
    if (!arr.is_array()) pf.fail(key, fmt::format("expected an array, got {}", shortDump(arr)));
    if (arr.size() != frames) {
      pf.fail(key, fmt::format("has {} entries, but the sequence has {} frames (\"frames\")",
                               arr.size(), frames));
    }
    std::vector<double>& column = out[key];
    column.reserve(arr.size());
    for (size_t i = 0; i < arr.size(); ++i) {
      column.push_back(pf.asNumber(arr[i], fmt::format("{}/{}", pf.pathOf(key), i)));
    }
  }
  for (const char* needed : {"frame", "refreshed", "total_all_mean_px"}) {
    if (!out.contains(needed)) pf.fail(needed, "missing per-frame array");
  }
  return out;
}

SequenceData readSequence(const Reader& s) {
  SequenceData d;
  d.name = s.string("name");
  if (d.name.empty()) s.fail("name", "must not be empty");
  d.path = s.string("path", Key::kOptional);
  if (s.has("refresh")) {
    const Reader r = s.object("refresh");
    d.policy = r.string("policy", Key::kOptional);
    d.predictor = r.string("predictor", Key::kOptional);
    d.interval = r.number("interval", Key::kOptional);
    d.thresholdPx = r.number("threshold_px", Key::kOptional);
    d.sampleStridePx = r.number("sample_stride_px", Key::kOptional);
  }
  d.width = s.integer("width", 0, 1 << 20);
  d.height = s.integer("height", 0, 1 << 20);
  d.fps = s.number("fps", Key::kOptional);
  d.frames = s.integer("frames", 0, int(kMaxFrames));
  if (s.has("bases")) {
    const auto& bases = s.required("bases");
    if (!bases.is_array()) s.fail("bases", "expected an array of frame indices");
    for (size_t i = 0; i < bases.size(); ++i) {
      const double b = s.asNumber(bases[i], fmt::format("{}/{}", s.pathOf("bases"), i));
      if (!std::isfinite(b)) s.fail("bases", fmt::format("entry {} is not a frame index", i));
      d.bases.push_back(int(b));
    }
  }
  d.refreshAvg = s.number("refresh_avg", Key::kOptional);
  d.maxMeanPx = s.numberMap("max_mean_px");
  if (s.has("gains")) {
    const Reader g = s.object("gains");
    d.gainOpsModel = g.number("ops_model", Key::kOptional);
    d.gainMeasured = g.number("measured", Key::kOptional);
    d.gainMeasuredVsIncrementalDi = g.number("measured_vs_incremental_di", Key::kOptional);
  }
  d.timingsS = s.numberMap("timings_s");
  d.predictorMaxAbsErrorPx = s.numberMap("predictor_max_abs_error_px");
  if (s.has("longest_interval_under_threshold")) {
    const Reader l = s.object("longest_interval_under_threshold");
    LongestInterval li;
    li.frames = l.integer("frames", 0, int(kMaxFrames));
    li.cappedBySequenceLength = l.number("capped_by_sequence_length", Key::kOptional) == 1.0;
    d.longest = li;
  }
  if (s.has("paper")) {
    const Reader p = s.object("paper");
    d.paper = PaperValues{p.number("refresh", Key::kOptional), p.number("max_mse_px", Key::kOptional),
                          p.number("gain", Key::kOptional)};
  }
  d.perFrame = readPerFrame(s, size_t(d.frames));
  return d;
}

}  // namespace

const std::vector<double>& SequenceData::column(const std::string& key) const {
  static const std::vector<double> kEmpty;
  const auto it = perFrame.find(key);
  return it == perFrame.end() ? kEmpty : it->second;
}

double SequenceData::maxMean(const std::string& comparison) const {
  const auto it = maxMeanPx.find(comparison);
  return it == maxMeanPx.end() ? kNaN : it->second;
}

bool ResultsData::anyPaperValues() const {
  for (const SequenceData& s : sequences)
    if (s.paper) return true;
  return false;
}

ResultsData readResults(const std::string& path) { return parseResults(loadJsonFile(path), path); }

ResultsData parseResults(const nlohmann::json& j, const std::string& path) {
  const Reader root(j, path, "");
  if (root.string("format") != "warpcheck-results") {
    root.fail("format",
              fmt::format("expected \"warpcheck-results\", got {}", shortDump(j.at("format"))));
  }
  // A newer writer may have changed what the fields mean: refuse rather than misreport.
  const double version = root.number("version");
  if (version != kResultsVersion) {
    root.fail("version", fmt::format("{} is not supported; this warpcheck reads version {}",
                                     shortDump(j.at("version")), kResultsVersion));
  }
  ResultsData r;
  r.file = path;
  if (root.has("metadata")) {
    const Reader m = root.object("metadata");
    r.warpcheckVersion = m.string("warpcheck_version", Key::kOptional);
    r.gitCommit = m.string("git_commit", Key::kOptional);
    r.machine = m.string("machine", Key::kOptional);
    r.date = m.string("date", Key::kOptional);
    r.command = m.string("command", Key::kOptional);
    r.conventions = m.string("conventions", Key::kOptional);
    r.wallSeconds = m.number("wall_seconds", Key::kOptional);
  }
  if (j.contains("config")) r.config = j.at("config");
  r.timingMethod = root.string("timing_method", Key::kOptional);
  const auto& seqs = root.required("sequences");
  if (!seqs.is_array()) root.fail("sequences", "expected an array");
  for (size_t i = 0; i < seqs.size(); ++i) {
    r.sequences.push_back(readSequence(Reader(seqs[i], path, fmt::format("/sequences/{}", i))));
  }
  return r;
}

}  // namespace warpcheck::report
