#include <warpcheck/flow/dataset.h>

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/commanded_motion.h>
#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/pair_truth.h>
#include <warpcheck/raytrace/scene/object_motion.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

constexpr const char* kIndexFile = "dataset.json";

bool isKnownModel(const std::string& name) {
  return std::find_if(std::begin(kDatasetModelNames), std::end(kDatasetModelNames),
                      [&](const char* known) { return name == known; }) !=
         std::end(kDatasetModelNames);
}

std::string knownModelList() {
  std::string list;
  for (const char* name : kDatasetModelNames)
    list += (list.empty() ? "" : ", ") + std::string(name);
  return list;
}

bool wants(const std::vector<std::string>& models, const char* name) {
  return std::find(models.begin(), models.end(), name) != models.end();
}

/// JSON rows of a 4x4 matrix: rows[r][c] = m[c][r] (glm is column-major), the layout of the
/// camera files' "world_from_camera".
nlohmann::ordered_json matrixRows(const glm::dmat4& m) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m[0][r], m[1][r], m[2][r], m[3][r]});
  return rows;
}

nlohmann::ordered_json motionJson(const Motion& m) {
  return nlohmann::ordered_json(std::vector<double>(m.p.begin(), m.p.end()));
}

/// A copy of the ground truth for the KITTI PNG: valid (finite flow) only where the pixel is
/// Visible — KITTI's valid flag means "the truth holds here", and an occluded, out-of-frame,
/// behind or sky pixel has no measurable correspondence in the target image. Flows outside
/// KITTI's representable range [−512, 511.984375] px are invalid too rather than clamped.
FlowField kittiValidFlow(const FlowField& gt) {
  constexpr float kKittiMin = -512.0f, kKittiMax = 511.984375f;
  FlowField out = gt;
  out.mask.clear();
  for (size_t n = 0; n < out.pixelCount(); ++n) {
    const bool inRange = out.u[n] >= kKittiMin && out.u[n] <= kKittiMax && out.v[n] >= kKittiMin &&
                         out.v[n] <= kKittiMax;
    if (gt.mask[n] != uint8_t(PixelClass::Visible) || !inRange) out.u[n] = out.v[n] = NAN;
  }
  return out;
}

/// Exports one base frame's pairs. Holds the per-base model state (commanded motion, p0,
/// linearized flow, incremental models) and the reused output buffers.
class DatasetWriter {
 public:
  DatasetWriter(const Scene& scene, const CameraPath& path, const DatasetOptions& options,
                std::string outDir)
      : scene_(scene),
        path_(path),
        options_(options),
        outDir_(std::move(outDir)),
        models_(canonicalDatasetModels(options.models)) {
    for (const std::string& name : models_) {
      if (name != "gt") content_.models.emplace_back(name, FlowField{});
    }
  }

  const std::vector<std::string>& models() const { return models_; }

  /// Starts base frame `base`: the per-base model state (commanded motion, p0, linearized
  /// flow, incremental models) and the base frame itself, kept until its last pair is written.
  void openBase(int base, const Frame& baseFrame) {
    const Intrinsics& in = path_.intrinsics;
    base_ = base;
    baseFrame_ = baseFrame;
    baseCamera_ = path_.cameraAt(base);
    const std::span<const float> depth = baseFrame_.depth;
    command_ = commandedMotion(path_, base);
    p0_ = linearizationPoint(command_, double(options_.refresh));
    lf_.reset();
    diIncremental_.reset();
    lfIncremental_.reset();
    if (wants(models_, "lf") || wants(models_, "lf-incremental")) lf_ = linearize(in, depth, p0_);
    if (wants(models_, "di-incremental"))
      diIncremental_.emplace(in, depth, command_.pFirst, command_.dp, command_.ddp);
    if (wants(models_, "lf-incremental"))
      lfIncremental_.emplace(*lf_, command_.pFirst, command_.dp, command_.ddp);
  }

  /// Writes the pair (open base, target) from the target's render, appending its record to
  /// `records`. Targets come in ascending order (the incremental models step once per pair).
  void writeTarget(int target, const Frame& targetFrame, nlohmann::ordered_json& records) {
    const std::span<const float> depth = baseFrame_.depth;
    const Camera targetCamera = path_.cameraAt(target);
    const Motion p = relativeMotion(path_, base_, target);
    pairTruth(scene_, {&baseCamera_, path_.timeOf(base_), &baseFrame_},
              {&targetCamera, path_.timeOf(target), &targetFrame}, content_);
    const Intrinsics& in = path_.intrinsics;
    for (auto& [name, field] : content_.models) {
      if (name == "di") depthImageWarp(in, depth, p, field);
      if (name == "di-incremental") diIncremental_->next(field);
      if (name == "lf") evaluate(*lf_, p, field);
      if (name == "lf-incremental") lfIncremental_->next(field);
    }
    content_.base = base_;
    content_.target = target;
    content_.p = p.p;
    content_.p0 = p0_.p;
    records.push_back(writePair(base_, target, p, p0_, command_.at(double(target - base_))));
  }

 private:
  nlohmann::ordered_json writePair(int base, int target, const Motion& p, const Motion& p0,
                                   const Motion& pCommanded) {
    const std::string stem = datasetFlowStem(base, target);
    nlohmann::ordered_json record;
    record["base"] = base;
    record["target"] = target;
    record["p"] = motionJson(p);
    record["p0"] = motionJson(p0);
    record["p_commanded"] = motionJson(pCommanded);
    record["flow"] = stem + ".exr";
    writeFlowExr(outDir_ + "/" + stem + ".exr", content_);
    if (options_.flo) {
      record["flo"] = stem + ".flo";
      writeFlo(outDir_ + "/" + stem + ".flo", content_.gt);
    }
    if (options_.kitti) {
      record["kitti"] = stem + ".png";
      writeKittiPng(outDir_ + "/" + stem + ".png", kittiValidFlow(content_.gt));
    }
    return record;
  }

  const Scene& scene_;
  const CameraPath& path_;
  const DatasetOptions& options_;
  std::string outDir_;
  std::vector<std::string> models_;
  FlowExrContent content_;  ///< reused for every pair: no reallocation per pair
  // The open base: its index, render, camera, commanded motion and model state.
  int base_ = -1;
  Frame baseFrame_;
  Camera baseCamera_;
  CommandedMotion command_;
  Motion p0_;
  std::optional<LinearizedFlow> lf_;
  std::optional<IncrementalDepthImageWarp> diIncremental_;
  std::optional<IncrementalLinearizedFlow> lfIncremental_;
};

nlohmann::ordered_json intrinsicsJson(const Intrinsics& in) {
  nlohmann::ordered_json j;
  j["width"] = in.width;
  j["height"] = in.height;
  j["fx"] = in.fx;
  j["fy"] = in.fy;
  j["cx"] = in.cx;
  j["cy"] = in.cy;
  return j;
}

}  // namespace

// ---- options and names ----------------------------------------------------------------------

void checkDatasetOptions(const DatasetOptions& options) {
  if (options.refresh < 1 || options.refresh > kMaxPathFrames) {
    throw InputError("", "--refresh",
                     fmt::format("{} is outside [1, {}] (frames between base frames)",
                                 options.refresh, kMaxPathFrames));
  }
  if (options.models.empty()) {
    throw InputError("", "--models", fmt::format("is empty; expected any of {}", knownModelList()));
  }
  for (const std::string& name : options.models) {
    if (!isKnownModel(name)) {
      throw InputError(
          "", "--models",
          fmt::format("unknown model '{}'; expected any of {}", name, knownModelList()));
    }
  }
}

std::vector<std::string> canonicalDatasetModels(const std::vector<std::string>& models) {
  std::vector<std::string> out{"gt"};
  for (const char* name : kDatasetModelNames) {
    if (std::string(name) != "gt" && wants(models, name)) out.emplace_back(name);
  }
  return out;
}

std::vector<DatasetPairSpec> datasetPairs(int frames, int refresh) {
  std::vector<DatasetPairSpec> pairs;
  for (int base = 0; base < frames; base += refresh) {
    for (int target = base + 1; target <= std::min(base + refresh, frames - 1); ++target) {
      pairs.push_back({base, target});
    }
  }
  return pairs;
}

std::string datasetFrameFile(int frame) { return fmt::format("frames/{:06d}.exr", frame); }

std::string datasetFlowStem(int base, int target) {
  return fmt::format("flow/{:06d}-{:06d}", base, target);
}

void checkDatasetDirectory(const std::string& outDir) {
  if (outDir.empty()) throw InputError(outDir, "--out", "output directory is empty");
  std::error_code ec;
  fs::path existing = fs::absolute(outDir, ec);
  while (!existing.empty() && !fs::exists(existing, ec) && existing != existing.parent_path()) {
    existing = existing.parent_path();
  }
  if (!fs::is_directory(existing, ec)) {
    throw InputError(outDir, "--out",
                     fmt::format("\"{}\" exists and is not a directory", existing.string()));
  }
  if (::access(existing.c_str(), W_OK | X_OK) != 0) {
    throw InputError(outDir, "--out",
                     fmt::format("directory \"{}\" is not writable", existing.string()));
  }
}

void prepareDatasetDirectory(const std::string& outDir) {
  for (const std::string& dir : {outDir, outDir + "/frames", outDir + "/flow"}) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) {
      throw InputError(dir, "--out",
                       fmt::format("cannot create the output directory ({})",
                                   ec ? ec.message() : "a file of that name exists"));
    }
    checkOutputPath(dir + "/.write-check", "--out");
  }
  // dataset.json is the completeness marker: one from an earlier run must not survive into a
  // run that may be interrupted.
  std::error_code ec;
  fs::remove(outDir + "/" + kIndexFile, ec);
  if (ec) {
    throw InputError(outDir + "/" + kIndexFile, "--out",
                     fmt::format("cannot remove the earlier index ({})", ec.message()));
  }
}

// ---- the scene's copy -----------------------------------------------------------------------

std::vector<SceneFileReference> sceneFileReferences(const SceneDesc& desc) {
  std::vector<SceneFileReference> refs;
  if (desc.hasTerrain && desc.terrain.type == TerrainDesc::Type::Heightmap) {
    refs.push_back({"/terrain/file", desc.terrain.heightmap.resolvedPath});
  }
  return refs;
}

namespace {

void copyFileInto(const std::string& from, const fs::path& to) {
  const std::string bytes = readInputFile(from, kMaxImageFileBytes);
  writeFileAtomically(to.string(), bytes);
}

/// The deepest directory holding every one of `files` (absolute, normalised).
fs::path commonDirectory(const std::vector<std::string>& files) {
  fs::path common = fs::absolute(fs::path(files.front())).lexically_normal().parent_path();
  for (const std::string& f : files) {
    const fs::path dir = fs::absolute(fs::path(f)).lexically_normal().parent_path();
    while (!common.empty() && dir.lexically_relative(common).string().rfind("..", 0) == 0)
      common = common.parent_path();
  }
  return common;
}

/// Object k's mesh and the files it read into `dir`/objects/K/, their layout kept; returns the
/// mesh's new path relative to `dir`.
std::string copyObjectFiles(const SceneObject& object, size_t k, const fs::path& dir) {
  const std::vector<std::string>& files = object.mesh.sourceFiles;
  const std::string mesh = object.desc->resolvedPath;
  const fs::path root = commonDirectory(files.empty() ? std::vector<std::string>{mesh} : files);
  const fs::path into = fs::path("objects") / std::to_string(k);
  for (const std::string& f : files.empty() ? std::vector<std::string>{mesh} : files) {
    const fs::path rel = fs::absolute(fs::path(f)).lexically_normal().lexically_relative(root);
    std::error_code ec;
    fs::create_directories((dir / into / rel).parent_path(), ec);
    if (ec) throw RuntimeFailure(fmt::format("cannot create a directory in {}: {}", dir.string(), ec.message()));
    copyFileInto(f, dir / into / rel);
  }
  return (into / fs::absolute(fs::path(mesh)).lexically_normal().lexically_relative(root)).string();
}

}  // namespace

std::string copySceneIntoDataset(const Scene& scene, const std::string& datasetDir) {
  const SceneDesc& desc = scene.desc();
  if (desc.file.empty()) return "";
  const fs::path dir = fs::path(datasetDir) / kDatasetSceneDir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw RuntimeFailure(fmt::format("cannot create {}: {}", dir.string(), ec.message()));
  }
  // Ordered, so the copy keeps the original's key order; the values are re-printed exactly.
  nlohmann::ordered_json json =
      nlohmann::ordered_json::parse(readInputFile(desc.file, kMaxJsonFileBytes));
  const std::string sceneName = fs::path(desc.file).filename().string();
  std::vector<std::string> taken = {sceneName};
  const std::vector<SceneFileReference> refs = sceneFileReferences(desc);
  for (size_t k = 0; k < refs.size(); ++k) {
    std::string name = fs::path(refs[k].path).filename().string();
    if (std::find(taken.begin(), taken.end(), name) != taken.end()) {
      name = fmt::format("{}-{}", k, name);
    }
    taken.push_back(name);
    copyFileInto(refs[k].path, dir / name);
    json[nlohmann::ordered_json::json_pointer(refs[k].jsonPointer)] = name;
  }
  for (size_t k = 0; k < scene.objects().size(); ++k) {
    const SceneObject& object = scene.objects()[k];
    json[nlohmann::ordered_json::json_pointer(object.desc->jsonPath + "/file")] =
        copyObjectFiles(object, k, dir);
  }
  writeFileAtomically((dir / sceneName).string(), json.dump(2) + "\n");
  return std::string(kDatasetSceneDir) + "/" + sceneName;
}

// ---- export ---------------------------------------------------------------------------------

namespace {

/// dataset.json's frame record; with objects, each object's pose at the frame's time.
nlohmann::ordered_json frameRecord(const Scene& scene, int k, const FrameMetadata& meta) {
  nlohmann::ordered_json record;
  record["index"] = k;
  record["time_s"] = meta.timeS;
  record["world_from_camera"] = matrixRows(meta.camera.worldFromCamera);
  record["image"] = datasetFrameFile(k);
  if (scene.objects().empty()) return record;
  nlohmann::ordered_json poses = nlohmann::ordered_json::array();
  for (const SceneObject& o : scene.objects()) {
    const ObjectPose pose = objectPoseAt(o.desc->transform, o.desc->motion, meta.timeS);
    poses.push_back({{"name", o.desc->name}, {"world_from_object", matrixRows(pose.worldFromObject())}});
  }
  record["objects"] = std::move(poses);
  return record;
}

/// dataset.json's "objects": name, file, channel value and whether it moves, in scene order.
nlohmann::ordered_json objectsJson(const Scene& scene) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (size_t k = 0; k < scene.objects().size(); ++k) {
    const ObjectDesc& d = *scene.objects()[k].desc;
    list.push_back({{"name", d.name},
                    {"file", d.file},
                    {"object", k + 1},
                    {"moves", d.motion.moves()}});
  }
  return list;
}

}  // namespace

void exportDataset(const Scene& scene, const CameraPath& path, const DatasetOptions& options,
                   const std::string& finalOutDir, const std::string& sceneFile,
                   const std::string& pathFile) {
  checkDatasetOptions(options);
  const Intrinsics& in = path.intrinsics;
  const int frameCount = int(path.worldFromCamera.size());
  if (frameCount < 1) throw InputError(pathFile, "/frames", "the path has no frames");
  // Every file goes to a staging directory beside --out, moved into place last
  // (docs/design.md §8): --out holds one complete dataset, never a mix of two runs.
  StagedDirectory staged(finalOutDir, "--out", {kIndexFile, "frames", "flow", kDatasetSceneDir});
  const std::string& outDir = staged.path();
  DatasetWriter writer(scene, path, options, outDir);
  if (writer.models().size() > 1) checkFlowModelInputs(in, size_t(in.pixelCount()));
  prepareDatasetDirectory(outDir);
  // The dataset's own copy of the scene, so that the directory validates wherever it is moved;
  // first, so that an unreadable referenced file fails before any frame is traced.
  const std::string sceneCopy = copySceneIntoDataset(scene, outDir);

  const std::vector<DatasetPairSpec> pairs = datasetPairs(frameCount, options.refresh);
  const int total = frameCount + int(pairs.size());
  int done = 0;
  auto advance = [&] {
    ++done;
    if (options.onProgress) options.onProgress(done, total);
  };

  nlohmann::ordered_json frameRecords = nlohmann::ordered_json::array();
  nlohmann::ordered_json pairRecords = nlohmann::ordered_json::array();
  std::vector<int> bases;
  Frame previous;
  for (int k = 0; k < frameCount; ++k) {
    const Camera camera = path.cameraAt(k);
    scene.setTime(path.timeOf(k));  // one clock for camera and objects: t = k / fps
    Frame frame = render(scene, camera);
    if (k == 0) {
      noMotionVectors(frame);
    } else {
      const Camera previousCamera = path.cameraAt(k - 1);
      motionVectors(scene, {&camera, path.timeOf(k), &frame},
                    {&previousCamera, path.timeOf(k - 1), &previous}, frame);
    }
    FrameMetadata meta;
    meta.camera = camera;
    meta.sceneName = scene.name();
    meta.sceneSeed = scene.seed();
    meta.frameIndex = k;
    meta.timeS = path.timeOf(k);
    writeFrameExr(outDir + "/" + datasetFrameFile(k), frame, meta);
    frameRecords.push_back(frameRecord(scene, k, meta));
    advance();

    // Pairs are written when their target is rendered: the backward flow needs its depth.
    if (!bases.empty() && k <= bases.back() + options.refresh) {
      writer.writeTarget(k, frame, pairRecords);
      advance();
    }
    if (k % options.refresh == 0) {
      bases.push_back(k);
      writer.openBase(k, frame);
    }
    previous = std::move(frame);
  }

  nlohmann::ordered_json index;
  index["format"] = kDatasetFormat;
  index["version"] = kDatasetVersion;
  index["warpcheck_version"] = WARPCHECK_VERSION;
  index["conventions"] = conventionsText();
  index["scene"] = {{"name", scene.name()},
                    {"file", sceneCopy.empty() ? sceneFile : sceneCopy},
                    {"seed", scene.seed()}};
  if (!scene.objects().empty()) index["objects"] = objectsJson(scene);
  index["path"] = {
      {"name", path.name}, {"file", pathFile}, {"fps", path.fps}, {"frames", frameCount}};
  index["intrinsics"] = intrinsicsJson(in);
  index["refresh"] = options.refresh;
  index["models"] = writer.models();
  index["flo"] = options.flo;
  index["kitti"] = options.kitti;
  index["bases"] = bases;
  index["frames"] = std::move(frameRecords);
  index["pairs"] = std::move(pairRecords);
  // Last, so its presence means every file it names is complete (docs/design.md §8).
  // A scene or path file name that is not UTF-8 is written with U+FFFD rather than failing.
  writeFileAtomically(outDir + "/" + kIndexFile,
                      index.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  staged.commit();
}

// ---- reading --------------------------------------------------------------------------------

namespace {

/// A file name from the index: relative and inside the dataset (no "..", not absolute), so a
/// crafted index cannot make a reader open files elsewhere.
std::string relativeFile(JsonObject& o, const char* key) {
  const std::string name = o.string(key);
  const fs::path p(name);
  bool escapes = name.empty() || p.is_absolute() || p.has_root_name();
  for (const fs::path& part : p) escapes = escapes || part == "..";
  if (escapes) {
    o.fail(key, fmt::format("'{}' must be a relative path inside the dataset directory", name));
  }
  return name;
}

Motion motionArray(JsonObject& o, const char* key) {
  const std::vector<double> v = o.numbers(key, 6);
  Motion m;
  std::copy(v.begin(), v.end(), m.p.begin());
  return m;
}

Intrinsics parseIntrinsicsRecord(JsonObject o) {
  Intrinsics in;
  in.width = int(o.integer("width", 1, kMaxImageSide));
  in.height = int(o.integer("height", 1, kMaxImageSide));
  if (in.pixelCount() > kMaxImagePixels) {
    o.fail("height",
           fmt::format("width x height = {} exceeds {} pixels", in.pixelCount(), kMaxImagePixels));
  }
  in.fx = o.number("fx", Range::positive());
  in.fy = o.number("fy", Range::positive());
  in.cx = o.number("cx");
  in.cy = o.number("cy");
  o.finish();
  return in;
}

const nlohmann::json& arrayAt(JsonObject& o, const char* key) {
  const nlohmann::json& value = o.raw(key);
  if (!value.is_array()) o.fail(key, "expected an array");
  return value;
}

DatasetFrame parseFrameRecord(const nlohmann::json& value, const std::string& file,
                              const std::string& where, int expectedIndex) {
  JsonObject o(value, file, where);
  DatasetFrame f;
  f.index = int(o.integer("index", 0, kMaxPathFrames - 1));
  if (f.index != expectedIndex) {
    o.fail("index", fmt::format("{} out of order: frame records must be indexed 0, 1, 2, … "
                                "(expected {})",
                                f.index, expectedIndex));
  }
  f.timeS = o.number("time_s", Range::nonNegative());
  f.worldFromCamera = parseRigidRows(o, "world_from_camera");
  f.image = relativeFile(o, "image");
  o.finish();
  return f;
}

DatasetPair parsePairRecord(const nlohmann::json& value, const std::string& file,
                            const std::string& where, int frameCount, bool flo, bool kitti) {
  JsonObject o(value, file, where);
  DatasetPair pair;
  pair.base = int(o.integer("base", 0, frameCount - 1));
  pair.target = int(o.integer("target", 0, frameCount - 1));
  if (pair.target <= pair.base) {
    o.fail("target", fmt::format("{} must be after the base frame {}", pair.target, pair.base));
  }
  pair.p = motionArray(o, "p");
  pair.p0 = motionArray(o, "p0");
  pair.pCommanded = motionArray(o, "p_commanded");
  pair.flow = relativeFile(o, "flow");
  if (flo) pair.flo = relativeFile(o, "flo");
  if (kitti) pair.kitti = relativeFile(o, "kitti");
  o.finish();
  return pair;
}

std::vector<std::string> parseModels(JsonObject& o) {
  const nlohmann::json& list = arrayAt(o, "models");
  std::vector<std::string> models;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = fmt::format("{}/{}", o.pathOf("models"), i);
    if (!list[i].is_string() || !isKnownModel(list[i].get<std::string>())) {
      throw InputError(
          o.file(), where,
          fmt::format("{} is not a model name ({})", shortDump(list[i]), knownModelList()));
    }
    models.push_back(list[i].get<std::string>());
  }
  if (models.empty() || models != canonicalDatasetModels(models)) {
    o.fail("models", fmt::format("must list gt first and the others at most once in the order {}",
                                 knownModelList()));
  }
  return models;
}

std::vector<int> parseBases(JsonObject& o, int frameCount) {
  const nlohmann::json& list = arrayAt(o, "bases");
  std::vector<int> bases;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = fmt::format("{}/{}", o.pathOf("bases"), i);
    const double v = checkedNumber(list[i], o.file(), where, Range::closed(0, frameCount - 1));
    if (v != std::floor(v) || (!bases.empty() && int(v) <= bases.back())) {
      throw InputError(
          o.file(), where,
          fmt::format("{} must be an integer frame index, ascending", shortDump(list[i])));
    }
    bases.push_back(int(v));
  }
  return bases;
}

}  // namespace

DatasetIndex readDatasetIndex(const std::string& dir) {
  const std::string file = dir + "/" + kIndexFile;
  return parseDatasetIndex(loadJsonFile(file), file, dir);
}

DatasetIndex parseDatasetIndex(const nlohmann::json& json, const std::string& file,
                               const std::string& dir) {
  JsonObject o(json, file);
  DatasetIndex index;
  index.dir = dir;
  // Format and version first, so a newer file gets one clear message and not unknown keys.
  const std::string format = o.string("format");
  if (format != kDatasetFormat) {
    o.fail("format", fmt::format("'{}' is not '{}'", format, kDatasetFormat));
  }
  index.version = int(o.integer("version", 0, 1000000));
  if (index.version != kDatasetVersion) {
    o.fail("version", fmt::format("{} is not supported; this warpcheck reads version {}",
                                  index.version, kDatasetVersion));
  }
  index.warpcheckVersion = o.string("warpcheck_version");
  index.conventions = o.string("conventions");

  JsonObject scene = o.object("scene");
  index.sceneName = scene.string("name");
  index.sceneFile = scene.string("file");
  if (!scene.has("seed")) scene.fail("seed", "missing");
  index.sceneSeed = scene.seed("seed", 0);
  scene.finish();

  JsonObject path = o.object("path");
  index.pathName = path.string("name");
  index.pathFile = path.string("file");
  index.fps = path.number("fps", Range::positive());
  const int frameCount = int(path.integer("frames", 1, kMaxPathFrames));
  path.finish();

  index.intrinsics = parseIntrinsicsRecord(o.object("intrinsics"));
  index.refresh = int(o.integer("refresh", 1, kMaxPathFrames));
  index.models = parseModels(o);
  const bool flo = o.boolean("flo", false), kitti = o.boolean("kitti", false);
  if (!o.has("flo") || !o.has("kitti")) o.fail(o.has("flo") ? "kitti" : "flo", "missing");
  index.bases = parseBases(o, frameCount);

  const nlohmann::json& frames = arrayAt(o, "frames");
  if (int(frames.size()) != frameCount) {
    o.fail("frames",
           fmt::format("has {} records but /path/frames is {}", frames.size(), frameCount));
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    index.frames.push_back(parseFrameRecord(frames[i], file, fmt::format("/frames/{}", i), int(i)));
  }
  const nlohmann::json& pairs = arrayAt(o, "pairs");
  for (size_t i = 0; i < pairs.size(); ++i) {
    index.pairs.push_back(
        parsePairRecord(pairs[i], file, fmt::format("/pairs/{}", i), frameCount, flo, kitti));
  }
  o.finish();
  return index;
}

}  // namespace warpcheck
