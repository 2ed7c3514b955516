// Bindings of the raytrace layer: intrinsics, cameras, scenes, rendering, frame EXRs.
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <pybind11/stl.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/io/strict_json.h>

#include <cmath>
#include <optional>

#include "bindings.h"
#include "numpy_buffers.h"

namespace warpcheck::python {

namespace {

/// Camera(width, height, hfov_deg=…, focal_px=…, world_from_camera=…): the keyword arguments are
/// the camera file's keys, checked by the same parser (parseCamera), so a Camera built here
/// obeys exactly the rules and messages of a camera JSON file (docs/formats.md).
Camera makeCamera(int width, int height, std::optional<double> hfovDeg,
                  std::optional<double> focalPx, const py::object& worldFromCamera,
                  const py::object& principalPoint) {
  nlohmann::json object = {{"width", width}, {"height", height}};
  if (hfovDeg) object["hfov_deg"] = *hfovDeg;
  if (focalPx) object["focal_px"] = *focalPx;
  if (!principalPoint.is_none()) {
    const auto pp = principalPoint.cast<std::vector<double>>();
    object["principal_point_px"] = pp;
  }
  const glm::dmat4 pose =
      worldFromCamera.is_none() ? glm::dmat4(1.0) : rigidMatrix(worldFromCamera, "world_from_camera");
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({pose[0][r], pose[1][r], pose[2][r], pose[3][r]});
  object["world_from_camera"] = rows;
  JsonObject o(object, "");
  return parseCamera(o);
}

py::dict frameArrays(Frame&& frame) {
  const py::ssize_t h = frame.height, w = frame.width;
  py::dict out;
  if (!frame.rgb.empty()) out["rgb"] = adoptVector(std::move(frame.rgb), {h, w, 3});
  out["depth"] = adoptVector(std::move(frame.depth), {h, w});
  if (!frame.normal.empty()) out["normal"] = adoptVector(std::move(frame.normal), {h, w, 3});
  if (!frame.geomId.empty()) out["id"] = adoptVector(std::move(frame.geomId), {h, w});
  if (!frame.object.empty()) out["object"] = adoptVector(std::move(frame.object), {h, w});
  return out;
}

}  // namespace

void bindRaytrace(py::module_& m) {
  py::class_<Intrinsics>(m, "Intrinsics",
                         "Pinhole intrinsics in pixels: width, height, focal lengths fx = fy, "
                         "principal point (cx, cy), default (W/2, H/2). Pixel (i, j) has its "
                         "centre at u = i + 0.5, v = j + 0.5 (docs/design.md §2).")
      .def_readonly("width", &Intrinsics::width)
      .def_readonly("height", &Intrinsics::height)
      .def_readonly("fx", &Intrinsics::fx)
      .def_readonly("fy", &Intrinsics::fy)
      .def_readonly("cx", &Intrinsics::cx)
      .def_readonly("cy", &Intrinsics::cy)
      .def_property_readonly("hfov_deg",
                             [](const Intrinsics& in) {
                               return 2 * std::atan(0.5 * in.width / in.fx) * 180.0 / M_PI;
                             },
                             "Horizontal field of view in degrees.")
      .def("__eq__", [](const Intrinsics& a, const Intrinsics& b) {
        return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
               a.cx == b.cx && a.cy == b.cy;
      })
      .def("__repr__", [](const Intrinsics& in) {
        return fmt::format("Intrinsics(width={}, height={}, fx={}, fy={}, cx={}, cy={})",
                           in.width, in.height, in.fx, in.fy, in.cx, in.cy);
      });

  py::class_<Camera>(m, "Camera",
                     "A pinhole camera with OpenCV axes (x right, y down, z forward) and a "
                     "world_from_camera pose (4x4, rows first, metres; world x east, y north, z "
                     "up). Built from keyword arguments with the rules of a camera JSON file: "
                     "exactly one of hfov_deg (in (0, 179]) or focal_px; world_from_camera a "
                     "rigid 4x4 matrix (default identity); principal_point (cx, cy) default "
                     "(W/2, H/2). Bad values raise InputError.")
      .def(py::init(&makeCamera), py::arg("width"), py::arg("height"), py::kw_only(),
           py::arg("hfov_deg") = py::none(), py::arg("focal_px") = py::none(),
           py::arg("world_from_camera") = py::none(), py::arg("principal_point") = py::none())
      .def_readonly("intrinsics", &Camera::intrinsics, "The Intrinsics.")
      .def_property_readonly(
          "world_from_camera", [](const Camera& c) { return matrixArray(c.worldFromCamera); },
          "The pose as a new 4x4 float64 array (rows first): maps camera to world points.")
      .def_property_readonly(
          "position",
          [](const Camera& c) {
            const glm::dvec3 p = c.position();
            return py::make_tuple(p.x, p.y, p.z);
          },
          "Camera centre in world metres (x, y, z).")
      .def_property_readonly("width", [](const Camera& c) { return c.intrinsics.width; })
      .def_property_readonly("height", [](const Camera& c) { return c.intrinsics.height; })
      .def("__repr__", [](const Camera& c) {
        const glm::dvec3 p = c.position();
        return fmt::format("Camera({}x{}, focal_px={}, position=({}, {}, {}))", c.intrinsics.width,
                           c.intrinsics.height, c.intrinsics.fx, p.x, p.y, p.z);
      });

  m.def("load_camera", &loadCamera, py::arg("path"),
        "Loads a camera JSON file (docs/formats.md), strictly validated: InputError on bad "
        "input, with the CLI's message.");

  py::class_<Scene>(m, "Scene",
                    "A terrain scene ready to trace (heightfield, forest, Embree scene). Load "
                    "with load_scene().")
      .def_property_readonly("name", &Scene::name)
      .def_property_readonly("seed", &Scene::seed)
      .def_property_readonly("tree_count", [](const Scene& s) { return s.trees().size(); })
      .def_property_readonly("terrain_triangle_count", &Scene::terrainTriangleCount)
      .def_property_readonly("has_terrain", &Scene::hasTerrain)
      .def_property_readonly("object_count", [](const Scene& s) { return s.objects().size(); })
      .def("terrain_height", &Scene::terrainHeight, py::arg("x"), py::arg("y"),
           "Terrain height z = h(x, y) in metres of the traced surface (NaN without a terrain).")
      .def("__repr__", [](const Scene& s) {
        return fmt::format("Scene(name='{}', seed={})", s.name(), s.seed());
      });

  m.def(
      "load_scene",
      [](const std::string& path) {
        py::gil_scoped_release release;
        return Scene::load(path);
      },
      py::arg("path"),
      "Loads, validates and builds a scene JSON file (e.g. scenes/hills.json). InputError on bad "
      "input.");

  m.def(
      "render",
      [](const Scene& scene, const Camera& camera, bool depthOnly, bool shadows, int threads) {
        Frame frame;
        {
          py::gil_scoped_release release;
          ThreadLimit limit(threads);
          RenderOptions options;
          options.depthOnly = depthOnly;
          options.shadows = shadows;
          frame = render(scene, camera, options);
        }
        return frameArrays(std::move(frame));
      },
      py::arg("scene"), py::arg("camera"), py::arg("depth_only") = false, py::kw_only(),
      py::arg("shadows") = true, py::arg("threads") = 0,
      (std::string("Ray traces one frame. Returns a dict of numpy arrays (rows first, row 0 at the "
                   "top): 'rgb' HxWx3 float32 linear RGB, 'depth' HxW float32 camera-space z in "
                   "metres (+inf = sky), 'normal' HxWx3 float32 world-space unit normals, 'id' HxW "
                   "uint32 Embree geometry id (0xFFFFFFFF = sky). depth_only=True gives 'depth' and "
                   "'id' only. The arrays own the renderer's buffers (no copy). ") +
       kThreadsDoc)
          .c_str());

  m.def(
      "read_frame",
      [](const std::string& path) {
        FrameMetadata meta;
        Frame frame;
        {
          py::gil_scoped_release release;
          frame = readFrameExr(path, &meta);
        }
        py::dict out = frameArrays(std::move(frame));
        out["camera"] = meta.camera;
        out["scene_name"] = meta.sceneName;
        out["frame_index"] = meta.frameIndex;
        out["time_s"] = meta.timeS;
        return out;
      },
      py::arg("path"),
      "Reads a frame EXR (docs/design.md §5) into the arrays of render() plus 'camera', "
      "'scene_name', 'frame_index' and 'time_s'.");
}

}  // namespace warpcheck::python
