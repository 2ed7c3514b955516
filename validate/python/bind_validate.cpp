// Bindings of the validate layer and its report writers: metrics, `validate` with a Python warp,
// experiments and the paper run.
#include <fmt/format.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/validate/experiment/experiment.h>
#include <warpcheck/validate/experiment/experiment_runner.h>
#include <warpcheck/validate/metrics/metrics.h>
#include <warpcheck/validate/report/report.h>
#include <warpcheck/validate/report/results_writer.h>
#include <warpcheck/validate/report/validation_writer.h>
#include <warpcheck/validate/warps/validation.h>
#include <warpcheck/validate/warps/warp.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "bindings.h"
#include "numpy_buffers.h"

namespace warpcheck::python {

namespace {

/// `<set>_<stat>` for every statistic of both sets, plus `<set>_density`, `<set>_count` and
/// `<set>_missing`: the numbers of the CSV columns, as doubles.
py::dict metricsDict(const FrameMetrics& metrics) {
  py::dict out;
  const FlowStats* sets[] = {&metrics.all, &metrics.noc};
  for (int s = 0; s < 2; ++s) {
    const std::string set(kSetNames[s]);
    for (const auto& [stat, value] : statColumns(*sets[s])) out[py::str(set + "_" + stat)] = value;
    out[py::str(set + "_density")] = estimateDensity(*sets[s]);
    out[py::str(set + "_count")] = sets[s]->count;
    out[py::str(set + "_missing")] = sets[s]->missing;
  }
  return out;
}

py::dict compare(const py::handle& gtFlow, const py::handle& mask, const py::handle& estimate,
                 const py::handle& depthArg, int threads) {
  FlowField truth = flowFromArray(gtFlow, "gt_flow");
  const auto mask8 = maskImage(mask, "mask", truth.height, truth.width);
  truth.mask.assign(mask8.data(), mask8.data() + mask8.size());
  const FlowField guess = flowFromArray(estimate, "estimate", truth.height, truth.width);
  const FloatImage depth = floatImage(depthArg, "depth", 0, truth.height, truth.width);
  FrameMetrics metrics;
  {
    py::gil_scoped_release release;
    ThreadLimit limit(threads);
    metrics = compareFlows(truth, guess, depth.values());
  }
  return metricsDict(metrics);
}

/// The user's Python warp behind the `Warp` interface (validate/warps/warp.h). warp() is called from
/// TBB workers: it takes the GIL, so Python calls run one at a time, in no fixed order; each
/// pair's result depends only on what fn returns for it.
class PythonWarp : public Warp {
 public:
  PythonWarp(py::object callback, std::string name, std::string description)
      : callback_(std::move(callback)), name_(std::move(name)), description_(std::move(description)) {}
  ~PythonWarp() override {
    py::gil_scoped_acquire gil;
    callback_ = py::object();
  }
  std::string name() const override { return name_; }
  std::string description() const override { return description_; }

  WarpOutput warp(const WarpInput& input) const override {
    py::gil_scoped_acquire gil;
    WarpOutput out;
    py::object result;
    try {
      result = callback_(input.pairIndex, copyImage(input.baseRgb, input.intrinsics, 3),
                         copyImage(input.baseDepth, input.intrinsics, 0));
    } catch (py::error_already_set& e) {
      // Ctrl-C and sys.exit() end the whole run, as they would any Python loop.
      if (e.matches(PyExc_KeyboardInterrupt) || e.matches(PyExc_SystemExit)) throw;
      // Any other Python exception fails this pair only; its text is the pair's message.
      out.status = WarpStatus::kFailed;
      out.message = exceptionText(e);
      return out;
    }
    if (result.is_none()) {
      out.status = WarpStatus::kMissing;
      out.message = "fn returned None";
      return out;
    }
    // A flow of the wrong shape or dtype makes the run invalid, like a candidate file of the
    // wrong size (InputError, validation.h).
    out.flow = flowFromArray(result, "flow returned by fn", input.intrinsics.height,
                             input.intrinsics.width);
    out.status = WarpStatus::kOk;
    return out;
  }

 private:
  /// The exception's text as UTF-8 whatever it holds: a lone surrogate (os.fsdecode of a
  /// Latin-1 file name) is written as \udce9 instead of failing the conversion, so the pair
  /// fails, not the whole run (issue 25 item 4).
  static std::string exceptionText(py::error_already_set& e) {
    std::string text = "(the exception has no text)";
    PyObject* str = PyObject_Str(e.value().ptr());
    if (str != nullptr) {
      PyObject* bytes = PyUnicode_AsEncodedString(str, "utf-8", "backslashreplace");
      if (bytes != nullptr) {
        text.assign(PyBytes_AS_STRING(bytes), size_t(PyBytes_GET_SIZE(bytes)));
        Py_DECREF(bytes);
      }
      Py_DECREF(str);
    }
    PyErr_Clear();  // a failure of str() itself leaves its own error set
    return foreignText(text);
  }

  /// A copy the callback may keep: the spans view the engine's frame, which dies after the pair.
  static py::object copyImage(std::span<const float> values, const Intrinsics& in, int channels) {
    if (values.empty()) return py::none();
    std::vector<py::ssize_t> shape = {in.height, in.width};
    if (channels > 0) shape.push_back(channels);
    return adoptVector(std::vector<float>(values.begin(), values.end()), shape);
  }

  py::object callback_;
  std::string name_, description_;
};

py::list pairRows(const ValidationResult& result) {
  const std::vector<std::string> header = validationCsvHeader();
  const std::vector<std::string> stats = gateStatNames();
  py::list rows;
  for (const PairValidation& pair : result.pairs) {
    py::dict row;
    row["base"] = pair.base;
    row["target"] = pair.target;
    row["offset"] = pair.target - pair.base;
    row["status"] = warpStatusName(pair.status);
    for (int i = 0; i < 6; ++i) row[py::str(header[size_t(4 + i)])] = pair.p[i];
    for (const std::string& stat : stats) {
      row[py::str("candidate_" + stat)] = pair.status == WarpStatus::kOk
                                              ? pairStat(pair, stat)
                                              : std::numeric_limits<double>::quiet_NaN();
    }
    row["message"] = validUtf8(pair.message);  // py::str decodes strictly
    rows.append(row);
  }
  return rows;
}

py::list validatePython(const DatasetIndex& dataset, py::object callback, const std::string& name,
                        const std::string& description, const std::string& out, bool report,
                        int threads) {
  checkDatasetHasPairs(dataset);
  // As the CLI: OUT is checked and staged before fn is called once, so an OUT holding foreign
  // files is refused before any work (issue 25 item 17).
  std::unique_ptr<StagedDirectory> staged;
  if (!out.empty()) {
    checkValidationOut(out);
    staged = std::make_unique<StagedDirectory>(out, "out", validationEntries());
  }
  PythonWarp warp(std::move(callback), name, description);
  ValidationResult result;
  {
    py::gil_scoped_release release;
    ThreadLimit limit(threads);
    result = validateDataset(dataset, warp);
    if (staged) {
      writeValidationFiles(staged->path(), result, {}, checkGates(result, {}),
                           report ? ValidationReport::kYes : ValidationReport::kNo);
      staged->commit();
    }
  }
  return pairRows(result);
}

py::dict runAndWrite(ExperimentConfig config, const std::string& out, const std::string& command,
                     Table3File table3, int frames, bool report, int threads) {
  if (frames > 0) config.frameLimit = frames;
  py::gil_scoped_release release;
  ThreadLimit limit(threads);
  // As `warpcheck run`: a staging directory beside `out`, moved into place last.
  StagedDirectory staged(out, "out", resultsEntries());
  const ExperimentOutcome outcome = runExperiment(config, command);
  writeResults(staged.path(), config, outcome.sequences, outcome.metadata, table3);
  if (report) writeReport(staged.path(), out);
  staged.commit();
  py::gil_scoped_acquire gil;
  py::dict files;
  files["results_json"] = out + "/results.json";
  files["frames_csv"] = out + "/frames.csv";
  if (table3 == Table3File::kWrite) files["table3_csv"] = out + "/table3.csv";
  if (report) files["report"] = out + "/report/index.html";
  files["wall_seconds"] = outcome.metadata.wallSeconds;
  return files;
}

/// Best-of-`repeats` seconds of the bare C++ call behind ground_truth() without a scene (a fresh
/// FlowField each time, as the module makes), timed in C++: the baseline of the module's call
/// overhead (tests/bench/bench_python.py).
double timeGroundTruth(const py::handle& depthArg, const Camera& base, const Camera& target,
                       int repeats) {
  const FloatImage depth = floatImage(depthArg, "depth", 0, base.intrinsics.height,
                                      base.intrinsics.width);
  py::gil_scoped_release release;
  const glm::dmat4 g = targetFromBase(base.worldFromCamera, target.worldFromCamera);
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    FlowField field;
    groundTruthFlow(base.intrinsics, depth.values(), g, field);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

}  // namespace

void bindValidate(py::module_& m) {
  m.def("compare", &compare, py::arg("gt_flow"), py::arg("mask"), py::arg("estimate"),
        py::arg("depth"), py::kw_only(), py::arg("threads") = 0,
        "Compares an estimated flow (HxWx2, NaN = no estimate) with the truth (HxWx2 and its "
        "HxW mask) at the base frame whose depth is given (non-finite depth leaves both sets). "
        "Returns a dict of floats keyed '<set>_<stat>' (set all, noc; stat mean_px, rms_px, "
        "max_px, p50_px, p95_px, p99_px, over05_frac, over1_frac, over3_frac, fl_frac, aae_deg; "
        "docs/design.md §4-5), '<set>_density', '<set>_count' and '<set>_missing': the numbers "
        "of the CSV columns.");
  m.def("_validate", &validatePython, py::arg("dataset"), py::arg("callback"), py::arg("name"),
        py::arg("description"), py::arg("out"), py::arg("report") = true, py::arg("threads") = 0);
  m.def("_validation_columns", &validationCsvHeader);
  m.def(
      "run_experiment",
      [](const std::string& path, const std::string& out, int frames, bool report, int threads) {
        return runAndWrite(loadExperiment(path), out, "warpcheck run " + path, Table3File::kOmit,
                           frames, report, threads);
      },
      py::arg("path"), py::arg("out"), py::kw_only(), py::arg("frames") = 0,
      py::arg("report") = true, py::arg("threads") = 0,
      "Runs an experiment file like `warpcheck run PATH --out OUT` (frames > 0: --frames; "
      "report=False: --no-report). Writes OUT/results.json, frames.csv and report/; returns a "
      "dict of the written files and 'wall_seconds'.");
  m.def(
      "paper",
      [](const std::string& out, const std::string& experiment, int frames, bool report,
         int threads) {
        const std::string file =
            experiment.empty() ? scenesDirectory() + "/experiments/paper.json" : experiment;
        return runAndWrite(loadExperiment(file), out, "warpcheck paper", Table3File::kWrite,
                           frames, report, threads);
      },
      py::arg("out") = "reports/paper", py::kw_only(), py::arg("experiment") = "",
      py::arg("frames") = 0, py::arg("report") = true, py::arg("threads") = 0,
      "The main job, like `warpcheck paper --out OUT`: the paper's Table 3 with ray-traced "
      "ground truth; also writes OUT/table3.csv.");
  m.def("_time_ground_truth", &timeGroundTruth, py::arg("depth"), py::arg("base_camera"),
        py::arg("target_camera"), py::arg("repeats"));
}

}  // namespace warpcheck::python
