#include <fmt/format.h>
#include <fmt/ranges.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/commanded_motion.h>
#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/warps/warp.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <optional>
#include <vector>

namespace warpcheck {

namespace fs = std::filesystem;

const char* warpStatusName(WarpStatus status) {
  switch (status) {
    case WarpStatus::kOk:
      return "ok";
    case WarpStatus::kMissing:
      return "missing";
    case WarpStatus::kFailed:
      return "failed";
    case WarpStatus::kTimeout:
      return "timeout";
  }
  return "failed";
}

namespace {

/// The extensions readFlowFile reads (docs/design.md §5 "Interop flow formats").
constexpr const char* kFlowExtensions[] = {".exr", ".flo", ".png", ".npy", ".pfm"};

std::string lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

}  // namespace

std::map<std::string, std::string> pairFilesInDirectory(const std::string& dir,
                                                        const std::vector<std::string>& extensions,
                                                        const char* option, const char* what) {
  std::error_code ec;
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.') continue;  // hidden, e.g. AtomicOutput temporaries
    const std::string ext = lowercase(e.path().extension().string());
    if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end())
      names.push_back(name);
  }
  if (ec) throw InputError(dir, option, fmt::format("cannot list ({})", ec.message()));
  std::sort(names.begin(), names.end());  // directory order is not deterministic
  std::map<std::string, std::string> files;
  for (const std::string& name : names) {
    const std::string stem = fs::path(name).stem().string();
    auto [it, inserted] = files.emplace(stem, name);
    if (!inserted) {
      throw InputError(dir + "/" + name, option,
                       fmt::format("two {} for pair {}: {} and {}; keep one", what, stem,
                                   it->second, name));
    }
  }
  return files;
}

namespace {

class CandidateDirWarp : public Warp {
 public:
  CandidateDirWarp(std::string dir, std::string exrModel)
      : dir_(std::move(dir)), exrModel_(std::move(exrModel)) {
    while (dir_.size() > 1 && dir_.back() == '/') dir_.pop_back();
    std::error_code ec;
    if (!fs::is_directory(dir_, ec)) {
      throw InputError(dir_, "--candidate", "is not a directory");
    }
  }

  std::string name() const override {
    const std::string n = fs::path(dir_).filename().string();
    return n.empty() || n == "." || n == ".." ? "candidate" : n;
  }

  std::string description() const override {
    return exrModel_.empty()
               ? fmt::format("flow files from {}", dir_)
               : fmt::format("flow files from {} (.exr channels flow.{}.u/.v)", dir_, exrModel_);
  }

  /// One scan of the directory: for every stem BBBBBB-KKKKKK the one file with a flow extension
  /// (case-insensitive); a second one is an InputError naming both.
  void prepare(const DatasetIndex& dataset) override {
    (void)dataset;
    files_ = pairFilesInDirectory(dir_, {std::begin(kFlowExtensions), std::end(kFlowExtensions)},
                                  "--candidate", "candidate files");
  }

  WarpOutput warp(const WarpInput& input) const override {
    WarpOutput out;
    const std::string stem = fmt::format("{:06d}-{:06d}", input.base, input.target);
    const auto it = files_.find(stem);
    if (it == files_.end()) {
      out.status = WarpStatus::kMissing;
      out.message = fmt::format("no {}/{}.<exr|flo|png|npy|pfm>", dir_, stem);
      return out;
    }
    out.file = dir_ + "/" + it->second;
    try {
      out.flow = readFlowFile(out.file, exrModel_);
    } catch (const InputError& e) {
      out.status = WarpStatus::kFailed;
      out.message = e.what();
      return out;
    }
    out.status = WarpStatus::kOk;
    return out;
  }

 private:
  std::string dir_, exrModel_;
  std::map<std::string, std::string> files_;  ///< stem → file name
};

class ModelWarp : public Warp {
 public:
  explicit ModelWarp(std::string model) : model_(std::move(model)) {}

  std::string name() const override { return "model-" + model_; }
  std::string description() const override {
    return fmt::format("warpcheck model {} (docs/design.md §3)", model_);
  }

  /// The commanded motion and p0 need the path's poses and refresh: the dataset's, exactly as
  /// `warpcheck dataset` used them (flow/dataset.cpp).
  void prepare(const DatasetIndex& dataset) override {
    path_.fps = dataset.fps;
    path_.frames = int(dataset.frames.size());
    path_.intrinsics = dataset.intrinsics;
    path_.worldFromCamera.clear();
    for (const DatasetFrame& f : dataset.frames) path_.worldFromCamera.push_back(f.worldFromCamera);
    refresh_ = dataset.refresh;
    checkFlowModelInputs(dataset.intrinsics, size_t(dataset.intrinsics.pixelCount()));
  }

  WarpOutput warp(const WarpInput& in) const override {
    WarpOutput out;
    out.status = WarpStatus::kOk;
    if (model_ == "di") {
      depthImageWarp(in.intrinsics, in.baseDepth, in.p, out.flow);
      return out;
    }
    const CommandedMotion command = commandedMotion(path_, in.base);
    const int steps = in.target - in.base;  // the incremental forms start at frame base + 1
    if (model_ == "di-incremental") {
      IncrementalDepthImageWarp di(in.intrinsics, in.baseDepth, command.pFirst, command.dp,
                                   command.ddp);
      for (int k = 0; k < steps; ++k) di.next(out.flow);
      return out;
    }
    const LinearizedFlow lf =
        linearize(in.intrinsics, in.baseDepth, linearizationPoint(command, double(refresh_)));
    if (model_ == "lf") {
      evaluate(lf, in.p, out.flow);
      return out;
    }
    IncrementalLinearizedFlow lfi(lf, command.pFirst, command.dp, command.ddp);
    for (int k = 0; k < steps; ++k) lfi.next(out.flow);
    return out;
  }

 private:
  std::string model_;
  CameraPath path_;
  int refresh_ = 1;
};

}  // namespace

std::unique_ptr<Warp> makeCandidateDirWarp(const std::string& dir, const std::string& exrModel) {
  return std::make_unique<CandidateDirWarp>(dir, exrModel);
}

WarpInput pairWarpInput(const DatasetIndex& dataset, int pairIndex, const Frame& base) {
  const DatasetPair& pair = dataset.pairs[size_t(pairIndex)];
  WarpInput input;
  input.pairIndex = pairIndex;
  input.base = pair.base;
  input.target = pair.target;
  input.baseRgb = base.rgb;
  input.baseDepth = base.depth;
  input.intrinsics = dataset.intrinsics;
  input.worldFromBase = dataset.frames[size_t(pair.base)].worldFromCamera;
  input.worldFromTarget = dataset.frames[size_t(pair.target)].worldFromCamera;
  input.p = pair.p;
  return input;
}

std::unique_ptr<Warp> makeModelWarp(const std::string& model) {
  if (std::find_if(std::begin(kWarpModelNames), std::end(kWarpModelNames),
                   [&](const char* n) { return model == n; }) == std::end(kWarpModelNames)) {
    throw InputError("", "--model",
                     fmt::format("unknown model '{}'; expected one of {}", model,
                                 fmt::join(kWarpModelNames, ", ")));
  }
  return std::make_unique<ModelWarp>(model);
}

}  // namespace warpcheck
