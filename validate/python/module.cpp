// The `_warpcheck` extension module behind `import warpcheck` (docs/python.md).
#include <pybind11/pybind11.h>
#include <tbb/global_control.h>
#include <warpcheck/raytrace/io/input_error.h>

#include <memory>

#include "bindings.h"

namespace py = pybind11;

namespace warpcheck::python {

ThreadLimit::ThreadLimit(int threads) {
  if (threads < 0) throw InputError("", "threads", "must be >= 0 (0 = all cores)");
  if (threads > 0) control_.emplace(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

namespace {

/// The module-wide limit of set_threads(), alive until changed or the interpreter exits.
std::unique_ptr<tbb::global_control>& moduleThreadLimit() {
  static std::unique_ptr<tbb::global_control> limit;
  return limit;
}

void setThreads(int threads) {
  if (threads < 0 || threads > 4096) {
    throw InputError("", "threads", "must be in [0, 4096] (0 = all cores)");
  }
  moduleThreadLimit().reset();
  if (threads > 0) {
    moduleThreadLimit() = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, size_t(threads));
  }
}

/// InputError → warpcheck.InputError (a ValueError) whose str() is the CLI's message (the text
/// after `warpcheck: error: `), with the parts as .file, .where and .what.
void registerInputError(py::module_& m) {
  static py::exception<InputError> type(m, "InputError", PyExc_ValueError);
  type.attr("__module__") = "warpcheck";
  type.doc() =
      "Bad user input (file, JSON key, array argument): str() is exactly the message the "
      "warpcheck CLI prints after 'warpcheck: error: '; .file, .where and .what hold its parts.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object error = py::reinterpret_borrow<py::object>(type.ptr())(e.what());
      error.attr("file") = e.file();
      error.attr("where") = e.where();
      error.attr("what") = e.whatPart();
      PyErr_SetObject(type.ptr(), error.ptr());
    }
  });
}

}  // namespace

}  // namespace warpcheck::python

PYBIND11_MODULE(_warpcheck, m) {
  namespace wp = warpcheck::python;
  m.doc() = "warpcheck's C++ libraries (raytrace, flow, validate, report); use `import warpcheck`.";
  wp::registerInputError(m);
  m.attr("__version__") = WARPCHECK_VERSION;
  m.def("set_threads", &wp::setThreads, py::arg("threads"),
        "Limits every later call to this many TBB worker threads (0 = all cores), as the CLI's "
        "--threads; results do not depend on it.");
  m.def("_drop_thread_limit", [] { wp::moduleThreadLimit().reset(); });
  wp::bindRaytrace(m);
  wp::bindFlow(m);
  wp::bindValidate(m);
}
