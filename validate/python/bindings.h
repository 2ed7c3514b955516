#pragma once
/// The parts of the `_warpcheck` extension module (docs/python.md): one function per layer adds
/// its classes and functions. The bindings convert arguments and results and release the GIL;
/// every computation is a call into the libraries (docs/design.md §1: front-ends hold no maths).
#include <pybind11/pybind11.h>
#include <tbb/global_control.h>

#include <optional>

namespace warpcheck::python {

namespace py = pybind11;

void bindRaytrace(py::module_& m);
void bindFlow(py::module_& m);
void bindValidate(py::module_& m);

/// A `threads=` argument: > 0 limits TBB to that many workers for the call, exactly as the CLI's
/// `--threads` (tbb::global_control max_allowed_parallelism); 0 leaves the current limit.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);

 private:
  std::optional<tbb::global_control> control_;
};

/// The `threads` argument's docstring part, shared by every function that takes it.
inline constexpr const char* kThreadsDoc =
    "threads: worker threads for this call (0 = the module setting, see set_threads); results "
    "do not depend on it.";

}  // namespace warpcheck::python
