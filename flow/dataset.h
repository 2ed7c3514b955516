#pragma once
/// Dataset export (docs/design.md §5 "Dataset directory"): every frame of a camera path ray traced
/// to a frame EXR, and for base–target pairs the exact ground-truth flow (with visibility) and
/// the flow of every model, indexed by `dataset.json`, so users can run their own warps on the
/// frames and compare with the truth. Layout (docs/dataset-notes.md):
///
///   DIR/dataset.json                 index, written LAST: its presence means complete
///   DIR/frames/NNNNNN.exr            frame EXR (raytrace/io/exr_io.h), NNNNNN = frame index
///   DIR/flow/BBBBBB-KKKKKK.exr       flow EXR (flow_io.h): gt `flow.u/.v` + `mask`, and
///                                    `flow.<model>.u/.v` per requested model
///   DIR/flow/BBBBBB-KKKKKK.flo       gt flow, Middlebury (with flo)
///   DIR/flow/BBBBBB-KKKKKK.png       gt flow, KITTI 16-bit (with kitti; valid = Visible only)
///
/// Pairs (open-loop refresh every N frames, as `run`): bases 0, N, 2N, … and for base b the
/// targets b+1 … b+N, clamped to the last frame — b+N is the next base, so the frame at which
/// a refresh happens can be judged too.
#include <cstdint>
#include <functional>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/motion.h>

namespace warpcheck {

class Scene;
struct SceneDesc;
struct CameraPath;

/// Format name and version of dataset.json.
inline constexpr const char* kDatasetFormat = "warpcheck-dataset";
inline constexpr int kDatasetVersion = 1;
/// Default open-loop refresh interval in frames (the paper's single-DOF runs refresh every
/// 10–30 frames; 10 keeps pairs short enough that every model stays near its useful range).
inline constexpr int kDefaultDatasetRefresh = 10;

/// The model names of a dataset, in the order their channels are written. "gt" is the exact
/// reference (always written, even when not requested); the others are flow.<name>.u/.v.
inline constexpr const char* kDatasetModelNames[] = {"gt", "di", "di-incremental", "lf",
                                                     "lf-incremental"};

struct DatasetOptions {
  int refresh = kDefaultDatasetRefresh;  ///< open-loop refresh interval N ≥ 1 (frames)
  /// Models to write; any of kDatasetModelNames, in any order, duplicates allowed. gt is
  /// written in every case.
  std::vector<std::string> models{"gt", "di", "di-incremental", "lf", "lf-incremental"};
  bool flo = false;    ///< also write flow/BBBBBB-KKKKKK.flo (gt)
  bool kitti = false;  ///< also write flow/BBBBBB-KKKKKK.png (gt, KITTI 16-bit)
  /// Called after each frame or pair written with (items done, items total), items = frames
  /// + pairs. For progress lines; may be empty.
  std::function<void(int, int)> onProgress;
};

/// Checks options before any work (docs/design.md §8): refresh in [1, kMaxPathFrames], every
/// model name known, at least one. InputError naming the flag ("--refresh", "--models") and
/// the value otherwise.
void checkDatasetOptions(const DatasetOptions& options);

/// The requested models in canonical order (kDatasetModelNames), deduplicated, gt first and
/// always present.
std::vector<std::string> canonicalDatasetModels(const std::vector<std::string>& models);

/// One base–target pair of a dataset.
struct DatasetPairSpec {
  int base = 0, target = 0;
};
/// The pairs of an open-loop run with interval `refresh` over `frames` frames (see above).
std::vector<DatasetPairSpec> datasetPairs(int frames, int refresh);

/// Relative file names inside a dataset: "frames/000012.exr", "flow/000010-000012" (no
/// extension). Indices are zero-padded to 6 digits (kMaxPathFrames < 10^6).
std::string datasetFrameFile(int frame);
std::string datasetFlowStem(int base, int target);

/// Checks, without creating anything, that `outDir` can hold a dataset: it is a writable
/// directory, or it does not exist yet and its nearest existing ancestor is a writable
/// directory. InputError naming "--out" otherwise. For commands that load the scene first.
void checkDatasetDirectory(const std::string& outDir);

/// Prepares `outDir` for an export: creates it and its frames/ and flow/ subdirectories and
/// checks they are writable (InputError naming "--out" otherwise), then removes a stale
/// dataset.json so that an interrupted run leaves none.
void prepareDatasetDirectory(const std::string& outDir);

/// A file a scene references: the JSON pointer of the key naming it and the path it was read
/// from (relative paths resolved against the scene file's directory).
struct SceneFileReference {
  std::string jsonPointer;  ///< e.g. "/terrain/file", "/objects/2/file"
  std::string path;
};

/// The files `desc` references by a key, in file order: the heightmap. (Objects' meshes and the
/// files they pull in are copied with their layout: copySceneIntoDataset.)
std::vector<SceneFileReference> sceneFileReferences(const SceneDesc& desc);

/// The dataset's own copy of its scene (kDatasetSceneDir): `desc.file` copied to
/// `datasetDir`/scene/<its file name> with every reference of sceneFileReferences copied beside
/// it and its key rewritten to the copy's name (a second file of the same name gets a "K-"
/// prefix, K its position in the list), and object k's mesh with every file it read
/// (Mesh::sourceFiles: .mtl, .bin, textures) into scene/objects/K/, keeping their paths
/// relative to the deepest directory holding them all (so the mesh's own relative references
/// still resolve); the copy holds no path outside it. Returns the
/// scene file relative to `datasetDir` ("scene/hills.json"); "" when `desc.file` is empty (an
/// in-memory scene: nothing to copy). InputError naming a file that cannot be read;
/// RuntimeFailure when a copy cannot be written.
std::string copySceneIntoDataset(const Scene& scene, const std::string& datasetDir);
inline constexpr const char* kDatasetSceneDir = "scene";

/// Renders every frame of `path` in `scene` and writes the dataset into `outDir` (layout
/// above). Validates the options and prepares the directory first. Every file is written into
/// a staging directory beside `outDir` that replaces it as a whole at the end
/// (raytrace/io/staged_directory.h): `outDir` holds the previous complete dataset until then, and
/// no file of it survives; an existing `outDir` holding other entries than dataset.json,
/// frames/, flow/ and scene/ is an InputError. The scene is copied into the dataset
/// (copySceneIntoDataset) and dataset.json records the copy, relative (`sceneFile` only for an
/// in-memory scene); `pathFile` is recorded as given (validation needs no path file: the
/// poses are in dataset.json). Deterministic: the same inputs give the same bytes for
/// any thread count (dataset.json holds no time stamps).
void exportDataset(const Scene& scene, const CameraPath& path, const DatasetOptions& options,
                   const std::string& outDir, const std::string& sceneFile,
                   const std::string& pathFile);

// ---- reading a dataset ----------------------------------------------------------------------

struct DatasetFrame {
  int index = 0;
  double timeS = 0;
  glm::dmat4 worldFromCamera{1.0};
  std::string image;  ///< relative to the dataset directory, e.g. "frames/000000.exr"
};

struct DatasetPair {
  int base = 0, target = 0;
  Motion p;                ///< motionFromTransform(targetFromBase(pose_base, pose_target))
  Motion p0;               ///< linearization point of lf / lf-incremental
  Motion pCommanded;       ///< motion the incremental models evaluated (commanded_motion.h)
  std::string flow;        ///< relative, "flow/BBBBBB-KKKKKK.exr"
  std::string flo, kitti;  ///< relative, empty when not written
};

struct DatasetIndex {
  std::string dir;  ///< the directory it was read from
  int version = 0;
  std::string warpcheckVersion, conventions;
  Intrinsics intrinsics;
  std::string sceneName, sceneFile;
  uint64_t sceneSeed = 0;
  std::string pathName, pathFile;
  double fps = 0;
  int refresh = 0;
  std::vector<std::string> models;  ///< canonical order, gt first
  std::vector<int> bases;
  std::vector<DatasetFrame> frames;
  std::vector<DatasetPair> pairs;

  /// `relative` (a file name from the index) inside the dataset directory.
  std::string pathOf(const std::string& relative) const { return dir + "/" + relative; }
};

/// Reads and strictly validates DIR/dataset.json: format and version, every key known and of
/// the right type, intrinsics positive, frames indexed 0..n−1 in order with rigid poses, pairs
/// referring to existing frames, models known, file names relative and inside the dataset.
/// InputError naming the file and JSON path otherwise. Does not open the referenced files.
DatasetIndex readDatasetIndex(const std::string& dir);

/// The same from an already parsed dataset.json; `file` is used in messages, `dir` is the
/// dataset directory recorded in the index.
DatasetIndex parseDatasetIndex(const nlohmann::json& json, const std::string& file,
                               const std::string& dir);

}  // namespace warpcheck
