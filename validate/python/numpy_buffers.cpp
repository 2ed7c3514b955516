#include "numpy_buffers.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

#include <cmath>
#include <cstring>

namespace warpcheck::python {

namespace {

std::string shapeText(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    text += (d ? ", " : "") + std::to_string(a.shape(d));
  }
  return text + (a.ndim() == 1 ? ",)" : ")");
}

std::string expectedShape(int channels, int rows, int cols) {
  const std::string h = rows > 0 ? std::to_string(rows) : "H";
  const std::string w = cols > 0 ? std::to_string(cols) : "W";
  return channels > 0 ? fmt::format("({}, {}, {})", h, w, channels) : fmt::format("({}, {})", h, w);
}

[[noreturn]] void rejectArray(const char* name, const std::string& expected, const py::array& a,
                              const std::string& why) {
  throw InputError("", name,
                   fmt::format("expected {}, got a {} array of shape {}: {}", expected,
                               std::string(py::str(a.dtype())), shapeText(a), why));
}

py::array asArray(const py::handle& value, const char* name, const std::string& expected) {
  if (!py::isinstance<py::array>(value)) {
    throw InputError("", name,
                     fmt::format("expected {}, got {}", expected,
                                 std::string(py::str(py::type::of(value).attr("__name__")))));
  }
  return py::reinterpret_borrow<py::array>(value);
}

}  // namespace

namespace {

/// The checks of floatImage() but the contiguity one; returns the array.
py::array checkedFloatArray(const py::handle& value, const char* name, int channels,
                            int expectRows, int expectCols, const std::string& expected) {
  const py::array a = asArray(value, name, expected);
  const int ndim = channels > 0 ? 3 : 2;
  if (a.ndim() != ndim) rejectArray(name, expected, a, fmt::format("it must have {} axes", ndim));
  if (channels > 0 && a.shape(2) != channels) {
    rejectArray(name, expected, a, fmt::format("the last axis must have {} entries", channels));
  }
  if ((expectRows > 0 && a.shape(0) != expectRows) || (expectCols > 0 && a.shape(1) != expectCols)) {
    rejectArray(name, expected, a, "its size does not match the camera's height x width");
  }
  if (a.shape(0) < 1 || a.shape(1) < 1 || !imageSizeWithinCaps(a.shape(1), a.shape(0))) {
    rejectArray(name, expected, a,
                fmt::format("each side must be in [1, {}] with at most {} pixels", kMaxImageSide,
                            kMaxImagePixels));
  }
  if (a.dtype().kind() != 'f') {
    rejectArray(name, expected, a, "the dtype must be floating point (float32 is used in place)");
  }
  return a;
}

}  // namespace

FloatImage floatImage(const py::handle& value, const char* name, int channels, int expectRows,
                      int expectCols) {
  const std::string expected = fmt::format("a C-contiguous float32 array of shape {}",
                                           expectedShape(channels, expectRows, expectCols));
  const py::array a = checkedFloatArray(value, name, channels, expectRows, expectCols, expected);
  if (!(a.flags() & py::array::c_style)) {
    // Gathering strided memory silently would hide a full copy of a large image; say so instead.
    rejectArray(name, expected, a, "it is not C-contiguous (pass np.ascontiguousarray(...))");
  }
  FloatImage image;
  // float32 C-contiguous: a new reference to the same buffer; other floating dtypes: one copy.
  image.array = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!image.array) throw py::error_already_set();
  image.rows = int(a.shape(0));
  image.cols = int(a.shape(1));
  image.channels = channels;
  return image;
}

py::array_t<uint8_t, py::array::c_style> maskImage(const py::handle& value, const char* name,
                                                   int rows, int cols) {
  const std::string expected =
      fmt::format("a uint8 mask array of shape {} (values 0..4)", expectedShape(0, rows, cols));
  const py::array a = asArray(value, name, expected);
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols) {
    rejectArray(name, expected, a, "its shape does not match the flow's");
  }
  if (a.dtype().kind() != 'u' && a.dtype().kind() != 'i') {
    rejectArray(name, expected, a, "the dtype must be an integer type");
  }
  if (!(a.flags() & py::array::c_style)) {
    rejectArray(name, expected, a, "it is not C-contiguous (pass np.ascontiguousarray(...))");
  }
  // The values are checked as they are, before the conversion to uint8 would wrap 256 to 0
  // (visible) and -1 to 255 (issue 25 item 18).
  const auto wide = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!wide) throw py::error_already_set();
  const int64_t* v = wide.data();
  const size_t n = size_t(rows) * size_t(cols);
  for (size_t k = 0; k < n; ++k) {
    if (v[k] < 0 || v[k] > 4) {
      // uint64 values above INT64_MAX become negative here: still rejected.
      throw InputError("", name,
                       fmt::format("value {} at row {}, column {} is not a mask value 0..4 (0 "
                                   "visible, 1 occluded, 2 out of frame, 3 behind the camera, 4 "
                                   "sky)",
                                   a.dtype().kind() == 'u' ? fmt::format("{}", uint64_t(v[k]))
                                                           : fmt::format("{}", v[k]),
                                   k / size_t(cols), k % size_t(cols)));
    }
  }
  auto out = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!out) throw py::error_already_set();
  return out;
}

FlowField flowFromArray(const py::handle& flow, const char* name, int expectRows, int expectCols) {
  // Any strides: the flow is copied into the library's u and v planes anyway, so a strided
  // array (e.g. the plane view flowArray() returns, or flow[::-1]) costs nothing extra.
  const std::string expected =
      fmt::format("a float32 array of shape {} (u, v)", expectedShape(2, expectRows, expectCols));
  const py::array a = checkedFloatArray(flow, name, 2, expectRows, expectCols, expected);
  const auto values = py::array_t<float, py::array::forcecast>::ensure(a);
  if (!values) throw py::error_already_set();
  const auto uv = values.unchecked<3>();
  FlowField field;
  field.width = int(a.shape(1));
  field.height = int(a.shape(0));
  field.u.resize(field.pixelCount());
  field.v.resize(field.pixelCount());
  for (py::ssize_t j = 0; j < uv.shape(0); ++j) {
    for (py::ssize_t i = 0; i < uv.shape(1); ++i) {
      const size_t k = size_t(j) * size_t(field.width) + size_t(i);
      field.u[k] = uv(j, i, 0);
      field.v[k] = uv(j, i, 1);
    }
  }
  return field;
}

py::array flowArray(FlowField&& field) {
  struct Planes {
    std::vector<float> u, v;
  };
  auto* planes = new Planes{std::move(field.u), std::move(field.v)};
  py::capsule owner(planes, [](void* p) { delete static_cast<Planes*>(p); });
  const py::ssize_t w = field.width, h = field.height;
  // Byte distance between the two planes: numpy strides are arbitrary byte offsets, so the last
  // axis can step from a u value to the v value of the same pixel in the other allocation.
  const py::ssize_t planeStride = reinterpret_cast<const char*>(planes->v.data()) -
                                  reinterpret_cast<const char*>(planes->u.data());
  const py::ssize_t f = sizeof(float);
  return py::array(py::dtype::of<float>(), {h, w, py::ssize_t(2)}, {w * f, f, planeStride},
                   planes->u.data(), owner);
}

py::object maskArray(FlowField&& field) {
  if (field.mask.empty()) return py::none();
  return adoptVector(std::move(field.mask), {field.height, field.width});
}

Motion motionFromPython(const py::handle& value, const char* name) {
  Motion m;
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 1 || a.size() != 6) {
    throw InputError("", name,
                     "expected 6 numbers (Tx, Ty, Tz, Ωx, Ωy, Ωz; metres and radians, "
                     "docs/design.md §3)");
  }
  for (int i = 0; i < 6; ++i) {
    m[i] = a.at(i);
    if (!std::isfinite(m[i])) {
      throw InputError("", fmt::format("{}[{}]", name, i),
                       fmt::format("{} ({}) must be a finite number", m[i], motionParameterName(i)));
    }
  }
  return m;
}

py::array_t<double> matrixArray(const glm::dmat4& m) {
  py::array_t<double> out({4, 4});
  auto r = out.mutable_unchecked<2>();
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) r(row, col) = m[col][row];  // glm is column-major
  }
  return out;
}

glm::dmat4 rigidMatrix(const py::handle& value, const char* name) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) {
    throw InputError("", std::string("/") + name, "expected 4 rows of 4 numbers");
  }
  // The same checks and messages as a camera file's matrix: parseRigidRows on the rows as JSON.
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(a.at(r, c));
    rows.push_back(row);
  }
  const nlohmann::json object = {{name, rows}};
  JsonObject o(object, "");
  return parseRigidRows(o, name);
}

}  // namespace warpcheck::python
