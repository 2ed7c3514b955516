// Bindings of the flow layer: motion, ground truth, the depth-image warp, the linearized flow and
// their incremental forms, splatting, flow files, camera paths and dataset indexes.
#include <fmt/format.h>
#include <pybind11/stl.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/flow/splat.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <memory>

#include "bindings.h"
#include "numpy_buffers.h"

namespace warpcheck::python {

namespace {

py::array_t<double> motionArray(const Motion& p) {
  py::array_t<double> out(6);
  for (int i = 0; i < 6; ++i) out.mutable_at(i) = p[i];
  return out;
}

FloatImage cameraDepth(const py::handle& depth, const Camera& camera, const char* name = "depth") {
  return floatImage(depth, name, 0, camera.intrinsics.height, camera.intrinsics.width);
}

void requireSameIntrinsics(const Camera& base, const Camera& target) {
  const Intrinsics& a = base.intrinsics;
  const Intrinsics& b = target.intrinsics;
  if (a.width != b.width || a.height != b.height || a.fx != b.fx || a.fy != b.fy ||
      a.cx != b.cx || a.cy != b.cy) {
    throw InputError("", "target_camera",
                     "its intrinsics differ from base_camera's: ground truth needs one camera "
                     "model for both views");
  }
}

py::tuple groundTruth(const py::handle& depthArg, const Camera& base, const Camera& target,
                      const Scene* scene, int threads) {
  const FloatImage depth = cameraDepth(depthArg, base);
  requireSameIntrinsics(base, target);
  FlowField field;
  {
    py::gil_scoped_release release;
    ThreadLimit limit(threads);
    if (scene) {
      groundTruthWithVisibility(*scene, base, target, depth.values(), field);
    } else {
      groundTruthFlow(base.intrinsics, depth.values(),
                      targetFromBase(base.worldFromCamera, target.worldFromCamera), field);
    }
  }
  py::object mask = maskArray(std::move(field));
  return py::make_tuple(flowArray(std::move(field)), mask);
}

py::array depthImageWarpArray(const py::handle& depthArg, const Camera& camera, const py::handle& p,
                              int threads) {
  const FloatImage depth = cameraDepth(depthArg, camera);
  const Motion motion = motionFromPython(p, "p");
  FlowField field;
  {
    py::gil_scoped_release release;
    ThreadLimit limit(threads);
    depthImageWarp(camera.intrinsics, depth.values(), motion, field);
  }
  return flowArray(std::move(field));
}

/// A plane of a LinearizedFlow as an H x W view that keeps the Python object alive.
py::array planeView(const std::vector<float>& plane, const LinearizedFlow& lf, py::handle owner) {
  const py::ssize_t w = lf.intrinsics.width, h = lf.intrinsics.height;
  return py::array_t<float>({h, w}, {w * py::ssize_t(sizeof(float)), py::ssize_t(sizeof(float))},
                            plane.data(), owner);
}

struct PyIncrementalDi {
  IncrementalDepthImageWarp warp;
};
struct PyIncrementalLf {
  IncrementalLinearizedFlow flow;
};

SplatResult splatArrays(const py::handle& rgbArg, const py::handle& flowArg,
                        const py::handle& depthArg, const py::handle& targetDepthArg,
                        bool footprint, int threads) {
  FlowField flow = flowFromArray(flowArg, "flow");
  const FloatImage depth = floatImage(depthArg, "depth", 0, flow.height, flow.width);
  std::optional<FloatImage> rgb, targetDepth;
  if (!rgbArg.is_none()) rgb = floatImage(rgbArg, "rgb", 3, flow.height, flow.width);
  if (!targetDepthArg.is_none()) {
    targetDepth = floatImage(targetDepthArg, "target_depth", 0, flow.height, flow.width);
  }
  py::gil_scoped_release release;
  ThreadLimit limit(threads);
  SplatOptions options;
  options.footprint2x2 = footprint;
  if (targetDepth) options.targetDepth = targetDepth->values();
  return splat(flow.width, flow.height, rgb ? rgb->values() : std::span<const float>(), flow,
               depth.values(), options);
}

void bindPathAndDataset(py::module_& m) {
  py::class_<CameraPath>(m, "CameraPath",
                         "A camera path: intrinsics, fps and one world_from_camera pose per "
                         "frame (docs/flow-notes.md). Load with load_path().")
      .def_readonly("fps", &CameraPath::fps)
      .def_readonly("frames", &CameraPath::frames)
      .def_readonly("name", &CameraPath::name)
      .def_readonly("description", &CameraPath::description)
      .def_readonly("intrinsics", &CameraPath::intrinsics)
      .def_property_readonly(
          "cameras",
          [](const CameraPath& path) {
            std::vector<Camera> cameras;
            for (int k = 0; k < path.frames; ++k) cameras.push_back(path.cameraAt(k));
            return cameras;
          },
          "One Camera per frame (a new list).")
      .def_property_readonly("times",
                             [](const CameraPath& path) {
                               std::vector<double> t;
                               for (int k = 0; k < path.frames; ++k) t.push_back(path.timeOf(k));
                               return t;
                             })
      .def("__len__", [](const CameraPath& path) { return path.frames; })
      .def(
          "motion",
          [](const CameraPath& path, int base, int target) {
            if (base < 0 || base >= path.frames || target < 0 || target >= path.frames) {
              throw py::index_error(fmt::format("frames {} and {} must be in [0, {})", base,
                                                target, path.frames));
            }
            return motionArray(relativeMotion(path, base, target));
          },
          py::arg("base"), py::arg("target"),
          "Point motion p (docs/design.md §3 order) from frame base to frame target.");

  m.def(
      "load_path",
      [](const std::string& file, const Scene* scene) {
        TerrainHeightFn height;
        if (scene) height = terrainHeightOf(*scene);
        return loadCameraPath(file, height);
      },
      py::arg("path"), py::arg("scene") = nullptr,
      "Loads a camera path JSON file (strictly validated). A path that gives 'altitude_agl_m' "
      "needs the scene for the terrain height.");

  py::class_<DatasetFrame>(m, "_DatasetFrame")
      .def_readonly("index", &DatasetFrame::index)
      .def_readonly("time_s", &DatasetFrame::timeS)
      .def_readonly("image", &DatasetFrame::image)
      .def_property_readonly("world_from_camera",
                             [](const DatasetFrame& f) { return matrixArray(f.worldFromCamera); });
  py::class_<DatasetPair>(m, "_DatasetPair")
      .def_readonly("base", &DatasetPair::base)
      .def_readonly("target", &DatasetPair::target)
      .def_property_readonly("p", [](const DatasetPair& p) { return motionArray(p.p); })
      .def_property_readonly("p0", [](const DatasetPair& p) { return motionArray(p.p0); })
      .def_property_readonly("p_commanded",
                             [](const DatasetPair& p) { return motionArray(p.pCommanded); })
      .def_readonly("flow", &DatasetPair::flow)
      .def_readonly("flo", &DatasetPair::flo)
      .def_readonly("kitti", &DatasetPair::kitti);
  py::class_<DatasetIndex>(m, "_DatasetIndex")
      .def_readonly("dir", &DatasetIndex::dir)
      .def_readonly("version", &DatasetIndex::version)
      .def_readonly("intrinsics", &DatasetIndex::intrinsics)
      .def_readonly("scene_name", &DatasetIndex::sceneName)
      .def_readonly("path_name", &DatasetIndex::pathName)
      .def_readonly("fps", &DatasetIndex::fps)
      .def_readonly("refresh", &DatasetIndex::refresh)
      .def_readonly("models", &DatasetIndex::models)
      .def_readonly("frames", &DatasetIndex::frames)
      .def_readonly("pairs", &DatasetIndex::pairs)
      .def("path_of", &DatasetIndex::pathOf, py::arg("relative"));
  m.def("_read_dataset_index", &readDatasetIndex, py::arg("dir"));
}

void bindFlowFiles(py::module_& m) {
  m.def(
      "read_flow",
      [](const std::string& path, const std::string& exrModel) {
        FlowField field;
        {
          py::gil_scoped_release release;
          field = readFlowFile(path, exrModel);
        }
        py::object mask = maskArray(std::move(field));
        return py::make_tuple(flowArray(std::move(field)), mask);
      },
      py::arg("path"), py::arg("exr_model") = "",
      "Reads a flow file chosen by extension: .exr (warpcheck flow EXR: flow.u/.v and mask, or "
      "with exr_model the channels flow.<exr_model>.u/.v), .flo, .png (KITTI 16-bit), .npy, "
      ".pfm. Returns (flow HxWx2 float32 (u, v), mask HxW uint8 or None); unknown flow is NaN.");
  m.def(
      "write_flow",
      [](const std::string& path, const py::handle& flow, const py::handle& mask) {
        FlowField field = flowFromArray(flow, "flow");
        if (!mask.is_none()) {
          const auto m8 = maskImage(mask, "mask", field.height, field.width);
          field.mask.assign(m8.data(), m8.data() + m8.size());
        }
        py::gil_scoped_release release;
        writeFlowFile(path, field);
      },
      py::arg("path"), py::arg("flow"), py::arg("mask") = py::none(),
      "Writes flow (HxWx2, u then v, pixels) in the format of the path's extension (.exr .flo "
      ".png .npy .pfm), atomically (temporary name, then rename). The mask (HxW, values 0..4) "
      "is stored by .exr only.");
}

void bindModels(py::module_& m) {
  m.def(
      "motion",
      [](const Camera& base, const Camera& target) {
        return motionArray(
            motionFromTransform(targetFromBase(base.worldFromCamera, target.worldFromCamera)));
      },
      py::arg("base_camera"), py::arg("target_camera"),
      "The point motion p = (Tx, Ty, Tz, Ωx, Ωy, Ωz) from the base to the target camera "
      "(docs/design.md §3: P_k = R P_b + t, T = t, Ω = log R; forward flight gives Tz < 0), "
      "as 6 float64.");
  m.def(
      "target_from_base",
      [](const Camera& base, const Camera& target) {
        return matrixArray(targetFromBase(base.worldFromCamera, target.worldFromCamera));
      },
      py::arg("base_camera"), py::arg("target_camera"),
      "inverse(target pose) · base pose as a 4x4 float64 array: maps base-camera points to "
      "target-camera points.");
  m.def("ground_truth", &groundTruth, py::arg("depth"), py::arg("base_camera"),
        py::arg("target_camera"), py::arg("scene") = nullptr, py::kw_only(),
        py::arg("threads") = 0,
        (std::string(
             "Exact ground-truth flow of the base depth (HxW float32, camera z in metres, +inf = "
             "sky) from base_camera to target_camera (same intrinsics). Returns (flow, mask): "
             "flow HxWx2 float32 (u, v) = target − source in pixels at the source pixel (NaN "
             "where the point is behind the target camera); mask HxW uint8: 0 visible, 1 "
             "occluded, 2 out of frame, 3 behind, 4 sky (docs/design.md §5). With a scene, "
             "occlusion is ray traced; without, no pixel is marked occluded. The flow is a "
             "zero-copy view over the library's u and v planes (not C-contiguous). ") +
         kThreadsDoc)
            .c_str());
  m.def("depth_image_warp", &depthImageWarpArray, py::arg("depth"), py::arg("camera"),
        py::arg("p"), py::kw_only(), py::arg("threads") = 0,
        "The depth-image warp (paper eqs. 1–4, small-rotation operator) of depth under motion p "
        "(6 numbers, docs/design.md §3 order): flow HxWx2 float32, NaN where C <= 0.");
  m.def(
      "depth_image_warp_point",
      [](double x, double y, double z, double f, const py::handle& p) {
        const glm::dvec2 t = depthImageWarpPoint(x, y, z, f, motionFromPython(p, "p"));
        return py::make_tuple(t.x, t.y);
      },
      py::arg("x"), py::arg("y"), py::arg("depth"), py::arg("f"), py::arg("p"),
      "Target image-plane point (x', y') of image point (x, y) = (u − cx, v − cy) at depth Z "
      "under p (paper eqs. 3–4), in double.");
  m.def(
      "scale_factors",
      [](double x, double y, double z, double f, const py::handle& p0) {
        return scaleFactors(x, y, z, f, motionFromPython(p0, "p0"));
      },
      py::arg("x"), py::arg("y"), py::arg("depth"), py::arg("f"), py::arg("p0"),
      "The 2x6 Jacobian of (x', y') with respect to p at p0 as 12 floats, row-major "
      "(docs/design.md §3 corrected table), in double.");

  py::class_<LinearizedFlow, std::shared_ptr<LinearizedFlow>>(
      m, "LinearizedFlow",
      "The linearized flow (paper §3.2, docs/design.md §3) around p0: twelve per-pixel "
      "parameters. evaluate(p) gives OP + J p as flow. Make it with linearize().")
      .def_property_readonly("p0", [](const LinearizedFlow& lf) { return motionArray(lf.p0); })
      .def_readonly("intrinsics", &LinearizedFlow::intrinsics)
      .def_property_readonly("nbytes", &LinearizedFlow::bytes)
      .def(
          "evaluate",
          [](const LinearizedFlow& lf, const py::handle& p, int threads) {
            const Motion motion = motionFromPython(p, "p");
            FlowField field;
            {
              py::gil_scoped_release release;
              ThreadLimit limit(threads);
              evaluate(lf, motion, field);
            }
            return flowArray(std::move(field));
          },
          py::arg("p"), py::kw_only(), py::arg("threads") = 0,
          "Flow HxWx2 float32 of motion p: OP + J p (10 mul + 10 add per pixel).")
      .def_property_readonly(
          "parameters",
          [](py::object self) {
            const auto& lf = self.cast<const LinearizedFlow&>();
            py::dict planes;
            const std::pair<const char*, const std::vector<float>*> named[] = {
                {"opx", &lf.opx},   {"opy", &lf.opy},   {"dx_tx", &lf.dxTx}, {"dx_tz", &lf.dxTz},
                {"dx_wx", &lf.dxWx}, {"dx_wy", &lf.dxWy}, {"dx_wz", &lf.dxWz}, {"dy_ty", &lf.dyTy},
                {"dy_tz", &lf.dyTz}, {"dy_wx", &lf.dyWx}, {"dy_wy", &lf.dyWy}, {"dy_wz", &lf.dyWz}};
            for (const auto& [name, plane] : named) planes[name] = planeView(*plane, lf, self);
            return planes;
          },
          "The twelve HxW float32 planes (read-only views): opx/opy (OP − (x, y), flow form) and "
          "the ten Jacobian entries dx_<p>, dy_<p>.");
  m.def(
      "linearize",
      [](const py::handle& depthArg, const Camera& camera, const py::handle& p0, int threads) {
        const FloatImage depth = cameraDepth(depthArg, camera);
        const Motion motion = motionFromPython(p0, "p0");
        py::gil_scoped_release release;
        ThreadLimit limit(threads);
        return std::make_shared<LinearizedFlow>(linearize(camera.intrinsics, depth.values(), motion));
      },
      py::arg("depth"), py::arg("camera"), py::arg("p0"), py::kw_only(), py::arg("threads") = 0,
      "The linearized flow of depth around p0 (LinearizedFlow; .evaluate(p)).");

  py::class_<PyIncrementalDi>(
      m, "IncrementalDepthImageWarp",
      "The depth-image warp over p_k = p_first + k dp + k(k−1)/2 ddp, evaluated incrementally "
      "(docs/design.md §3): each next() returns frame k's flow and advances.")
      .def(py::init([](const py::handle& depthArg, const Camera& camera, const py::handle& pFirst,
                       const py::handle& dp, const py::handle& ddp) {
             const FloatImage depth = cameraDepth(depthArg, camera);
             const Motion a = motionFromPython(pFirst, "p_first"), b = motionFromPython(dp, "dp");
             const Motion c = ddp.is_none() ? Motion() : motionFromPython(ddp, "ddp");
             py::gil_scoped_release release;
             return PyIncrementalDi{IncrementalDepthImageWarp(camera.intrinsics, depth.values(), a, b, c)};
           }),
           py::arg("depth"), py::arg("camera"), py::arg("p_first"), py::arg("dp"),
           py::arg("ddp") = py::none())
      .def_property_readonly("frame", [](const PyIncrementalDi& w) { return w.warp.frame(); })
      .def("next", [](PyIncrementalDi& w) {
        FlowField field;
        {
          py::gil_scoped_release release;
          w.warp.next(field);
        }
        return flowArray(std::move(field));
      });
  py::class_<PyIncrementalLf>(
      m, "IncrementalLinearizedFlow",
      "The linearized flow over p_k = p_first + k dp + k(k−1)/2 ddp, evaluated incrementally "
      "(adds only): each next() returns frame k's flow and advances.")
      .def(py::init([](const LinearizedFlow& lf, const py::handle& pFirst, const py::handle& dp,
                       const py::handle& ddp) {
             const Motion a = motionFromPython(pFirst, "p_first"), b = motionFromPython(dp, "dp");
             const Motion c = ddp.is_none() ? Motion() : motionFromPython(ddp, "ddp");
             py::gil_scoped_release release;
             return PyIncrementalLf{IncrementalLinearizedFlow(lf, a, b, c)};
           }),
           py::arg("lf"), py::arg("p_first"), py::arg("dp"), py::arg("ddp") = py::none())
      .def_property_readonly("frame", [](const PyIncrementalLf& w) { return w.flow.frame(); })
      .def("next", [](PyIncrementalLf& w) {
        FlowField field;
        {
          py::gil_scoped_release release;
          w.flow.next(field);
        }
        return flowArray(std::move(field));
      });

  m.def(
      "splat",
      [](const py::handle& rgb, const py::handle& flow, const py::handle& depth,
         const py::handle& targetDepth, bool footprint, int threads) {
        SplatResult r = splatArrays(rgb, flow, depth, targetDepth, footprint, threads);
        const py::ssize_t h = r.height, w = r.width;
        py::dict out;
        if (!r.rgb.empty()) out["rgb"] = adoptVector(std::move(r.rgb), {h, w, 3});
        out["covered"] = adoptVector(std::move(r.covered), {h, w});
        out["source"] = adoptVector(std::move(r.source), {h, w});
        return out;
      },
      py::arg("rgb"), py::arg("flow"), py::arg("depth"), py::kw_only(),
      py::arg("target_depth") = py::none(), py::arg("footprint2x2") = false,
      py::arg("threads") = 0,
      "Forward-warps (splats) rgb (HxWx3 float32, or None) by flow (HxWx2) with a z-test on "
      "depth (or target_depth, per source pixel): each source lands on the target pixel "
      "containing its moved centre; the nearest wins, ties to the lowest source index "
      "(deterministic). Returns a dict: 'rgb' HxWx3 (0 in holes), 'covered' HxW uint8, "
      "'source' HxW uint32 (winning source index, 0xFFFFFFFF in holes).");
}

}  // namespace

void bindFlow(py::module_& m) {
  bindModels(m);
  bindFlowFiles(m);
  bindPathAndDataset(m);
}

}  // namespace warpcheck::python
