#pragma once
/// The warp under judgement by `warpcheck validate` (docs/design.md §5 "Validation",
/// docs/validate-your-warp.md): one virtual call per base–target pair of a dataset. Every
/// front-end of a user's warp (flow files, warpcheck's own models) is an adapter over `Warp`.
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/render/frame.h>

#include <glm/glm.hpp>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace warpcheck {

/// What a warp gets for one pair (conventions of docs/design.md §2): the base frame's colour
/// (linear RGB, 3 floats per pixel, row-major, may be empty) and depth (camera-space z in metres,
/// +inf = sky), the intrinsics, both poses (`world_from_camera`) and the point motion p from the
/// base camera to the target camera.
struct WarpInput {
  int pairIndex = 0;  ///< position of the pair in the dataset index
  int base = 0, target = 0;
  std::span<const float> baseRgb, baseDepth;
  Intrinsics intrinsics;
  glm::dmat4 worldFromBase{1.0}, worldFromTarget{1.0};
  Motion p;
};

/// The input of pair `pairIndex` of `dataset` whose base frame is `base` (the spans view
/// `base`'s pixels, so it must outlive the input).
WarpInput pairWarpInput(const DatasetIndex& dataset, int pairIndex, const Frame& base);

/// Outcome of one pair. `ok` carries a flow field (target − source in pixels at the base pixel,
/// NaN = no estimate); `missing` means the warp has nothing for the pair; `failed` means it tried
/// and could not (unreadable file, a program that failed, a plugin error), with a message;
/// `timeout` means a program ran past its time limit (validate/warps/subprocess_warp.h).
enum class WarpStatus { kOk, kMissing, kFailed, kTimeout };
const char* warpStatusName(WarpStatus status);

/// What a warp produces: a flow field (judged against the true flow) or a warped image (the base
/// frame's colour warped to the target view, judged against the ray-traced target frame).
enum class WarpProduct { kFlow, kImage };

/// A warped image: linear-light RGB, `channels` = 3 or 4 floats per pixel, row-major from the top
/// row. With 4 channels the fourth is alpha and alpha < 0.5 marks a hole (no colour).
struct WarpedImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;
};

struct WarpOutput {
  WarpStatus status = WarpStatus::kMissing;
  FlowField flow;     ///< when the warp's product() is kFlow
  WarpedImage image;  ///< when the warp's product() is kImage
  std::string file;     ///< the file the flow came from, if any
  std::string message;  ///< why the pair is missing or failed
};

class Warp {
 public:
  virtual ~Warp() = default;
  /// Short name, used for the default output directory (`DATASET/validation/<name>`).
  virtual std::string name() const = 0;
  /// One line saying what the warp is (results.json "candidate").
  virtual std::string description() const = 0;
  /// Whether warp() fills `flow` or `image` (the same for every pair).
  virtual WarpProduct product() const { return WarpProduct::kFlow; }
  /// Checks, before any pair is warped, what can be checked up front (e.g. a candidate directory
  /// holding two formats for one pair). Throws InputError.
  virtual void prepare(const DatasetIndex& dataset) { (void)dataset; }
  /// Warps one pair. Called concurrently for different pairs: must not modify shared state.
  /// Throws InputError for input that makes the whole run invalid.
  virtual WarpOutput warp(const WarpInput& input) const = 0;
};

/// The per-pair files of `dir`: stem BBBBBB-KKKKKK → file name, for the non-hidden files whose
/// lower-case extension is in `extensions`, scanned in sorted order. A second file for one stem
/// is an InputError naming both (`option` is the flag that gave `dir`, `what` names the files in
/// the message, e.g. "candidate files").
std::map<std::string, std::string> pairFilesInDirectory(const std::string& dir,
                                                        const std::vector<std::string>& extensions,
                                                        const char* option, const char* what);

/// Flow files `dir/BBBBBB-KKKKKK.<ext>`, any format readFlowFile reads (.exr .flo .png .npy .pfm,
/// case-insensitive); `exrModel` selects the `.exr` channels `flow.<exrModel>.u/.v`. A pair
/// without a file is missing; a file that cannot be read is failed; two files for one pair are an
/// InputError (prepare) naming both.
std::unique_ptr<Warp> makeCandidateDirWarp(const std::string& dir, const std::string& exrModel);

/// warpcheck's own models through the same path: "di", "di-incremental", "lf", "lf-incremental"
/// (flow/depth_image_warp.h, flow/linearized_flow.h), evaluated exactly as `warpcheck dataset`
/// stores them (p0 and the commanded motion from the dataset's poses and refresh interval).
/// InputError naming "--model" for another name.
std::unique_ptr<Warp> makeModelWarp(const std::string& model);

/// The names makeModelWarp accepts, in order.
inline constexpr const char* kWarpModelNames[] = {"di", "di-incremental", "lf", "lf-incremental"};

}  // namespace warpcheck
