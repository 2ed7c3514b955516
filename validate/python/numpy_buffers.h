#pragma once
/// numpy <-> C++ buffers for the `_warpcheck` module (docs/python.md "Arrays"): outputs adopt the
/// C++ vectors (no copy, a capsule frees them with the array), inputs are used in place when they
/// are C-contiguous float32, converted once from another floating dtype, and rejected otherwise
/// with a message naming the argument, the expected shape/dtype and what was given.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/render/camera.h>

namespace warpcheck::python {

namespace py = pybind11;

/// A numpy array owning `values` (moved to the heap, freed by a capsule when the array dies),
/// with the given shape and C-order strides.
template <class T>
py::array_t<T> adoptVector(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), owner);
}

/// A float32 image argument viewed as a span: `rows` × `cols` (× `channels` if > 0) values.
/// Holds the converted copy when one was needed.
struct FloatImage {
  py::array_t<float, py::array::c_style> array;
  int rows = 0, cols = 0, channels = 0;
  std::span<const float> values() const {
    return {array.data(), size_t(array.size())};
  }
};

/// `value` as a float32 image with ndim 2 (`channels` == 0) or 3 (last axis == `channels`).
/// `expectRows`/`expectCols` > 0 also fix the image size (e.g. the camera's H × W).
/// Floating dtypes other than float32 are converted once; non-floating dtypes, wrong shapes and
/// non-C-contiguous arrays raise InputError naming `name`.
FloatImage floatImage(const py::handle& value, const char* name, int channels, int expectRows = 0,
                      int expectCols = 0);

/// `value` as an H × W uint8 array (mask): any integer dtype with values in 0..255 is converted.
py::array_t<uint8_t, py::array::c_style> maskImage(const py::handle& value, const char* name,
                                                   int rows, int cols);

/// A FlowField from an H × W × 2 (u, v) floating array of any strides (a copy into the u and v
/// planes; no mask).
FlowField flowFromArray(const py::handle& flow, const char* name, int expectRows = 0,
                        int expectCols = 0);

/// The flow planes of `field` as one H × W × 2 array without copying: a view whose last axis
/// steps from the u plane to the v plane (strides (4W, 4, &v[0] − &u[0]) bytes); both planes are
/// owned by the array. Not C-contiguous: np.ascontiguousarray gives an interleaved copy.
py::array flowArray(FlowField&& field);

/// The mask of `field` as an H × W uint8 array (moved), or None when it has none.
py::object maskArray(FlowField&& field);

/// Six finite motion parameters (docs/design.md §3 order) from any sequence of 6 numbers.
Motion motionFromPython(const py::handle& value, const char* name);

/// `m` as a 4 × 4 float64 array (rows first, as world_from_camera is written in JSON).
py::array_t<double> matrixArray(const glm::dmat4& m);

/// A 4 × 4 rigid matrix argument checked exactly as a camera file's "world_from_camera"
/// (finite, last row 0 0 0 1, rotation block orthonormal): InputError naming `name` otherwise.
glm::dmat4 rigidMatrix(const py::handle& value, const char* name);

}  // namespace warpcheck::python
