#include <dlfcn.h>
#include <fmt/format.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/validate/warps/plugin_warp.h>
#include <warpcheck/validate/warps/warp_plugin.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <vector>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFlag = "--plugin";
/// A plugin's error string is read up to this many bytes (a missing NUL cannot run away).
constexpr size_t kMaxPluginText = 4096;

/// The dlopen handle, closed last.
struct Library {
  void* handle = nullptr;
  ~Library() {
    if (handle) ::dlclose(handle);
  }
};

/// Row-major copy of a glm (column-major) matrix, the ABI's layout.
void rowMajor(const glm::dmat4& m, double* out) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out[4 * r + c] = m[c][r];
  }
}

class PluginWarp : public Warp {
 public:
  PluginWarp(std::string library, const std::string& config) : path_(std::move(library)) {
    load();
    warpcheck_plugin_info info{};
    info.struct_size = sizeof info;
    plugin_ = create_(config.c_str(), &info);
    if (plugin_ == nullptr) {
      const char* e = error_(nullptr);
      throw InputError(path_, kFlag,
                       fmt::format("warpcheck_plugin_create failed: {}", textOf(e)));
    }
    if (info.product != WARPCHECK_PRODUCT_FLOW && info.product != WARPCHECK_PRODUCT_IMAGE) {
      destroy_(plugin_);
      plugin_ = nullptr;
      throw InputError(path_, kFlag,
                       fmt::format("warpcheck_plugin_create declared product {}; expected {} "
                                   "(flow) or {} (image)",
                                   info.product, WARPCHECK_PRODUCT_FLOW, WARPCHECK_PRODUCT_IMAGE));
    }
    product_ = info.product;
    threadSafe_ = (info.flags & WARPCHECK_PLUGIN_THREAD_SAFE) != 0;
    if (info.name) pluginName_ = foreignText(std::string_view(info.name).substr(0, 200));
  }

  ~PluginWarp() override {
    if (plugin_) destroy_(plugin_);
  }

  std::string name() const override {
    std::string stem = fs::path(path_).stem().string();
    if (stem.rfind("lib", 0) == 0 && stem.size() > 3) stem = stem.substr(3);
    return "plugin-" + (stem.empty() ? std::string("plugin") : stem);
  }
  std::string description() const override {
    return fmt::format("plugin {}{} ({}, {})", path_,
                       pluginName_.empty() ? "" : " \"" + pluginName_ + "\"",
                       product_ == WARPCHECK_PRODUCT_IMAGE ? "warped images" : "flow",
                       threadSafe_ ? "thread-safe" : "serialised calls");
  }
  WarpProduct product() const override {
    return product_ == WARPCHECK_PRODUCT_IMAGE ? WarpProduct::kImage : WarpProduct::kFlow;
  }

  void prepare(const DatasetIndex& dataset) override {
    times_.clear();
    for (const DatasetFrame& f : dataset.frames) times_.push_back(f.timeS);
  }

  WarpOutput warp(const WarpInput& in) const override {
    warpcheck_pair pair = pairOf(in);
    const bool image = product_ == WARPCHECK_PRODUCT_IMAGE;
    const int channels = image ? 4 : 2;
    std::vector<float> data(size_t(in.intrinsics.pixelCount()) * size_t(channels),
                            image ? 0.0f : NAN);
    warpcheck_output output{};
    output.struct_size = sizeof output;
    output.product = product_;
    output.width = in.intrinsics.width;
    output.height = in.intrinsics.height;
    output.channels = channels;
    output.data = data.data();

    std::optional<std::unique_lock<std::mutex>> lock;
    if (!threadSafe_) lock.emplace(callMutex_);
    const int rc = warp_(plugin_, &pair, &output);
    WarpOutput out;
    if (rc != 0) {
      const char* e = error_(plugin_);  // before the lock is released: the same instance state
      out.status = WarpStatus::kFailed;
      out.message = fmt::format("plugin returned {}: {}", rc, textOf(e));
      return out;
    }
    lock.reset();
    // The plugin may write only into data (warp_plugin.h): the fields warpcheck set are checked
    // before anything is read, so a plugin that changed a size or swapped the buffer fails its
    // pair instead of having its flow read past the buffer or silently ignored (issue 25
    // items 3 and 5).
    if (std::optional<std::string> broken = brokenOutput(output, data.data(), in, channels)) {
      out.status = WarpStatus::kFailed;
      out.message = *broken;
      return out;
    }
    out.status = WarpStatus::kOk;
    const int width = in.intrinsics.width, height = in.intrinsics.height;
    if (image) {
      out.image = WarpedImage{width, height, 4, std::move(data)};
    } else {
      out.flow.allocate(width, height, WithMask::kNo);
      for (size_t n = 0; n < out.flow.pixelCount(); ++n) {
        out.flow.u[n] = data[2 * n];
        out.flow.v[n] = data[2 * n + 1];
      }
    }
    return out;
  }

 private:
  template <typename Fn>
  Fn symbol(const char* name) {
    ::dlerror();
    void* s = ::dlsym(library_.handle, name);
    if (s == nullptr) {
      throw InputError(path_, kFlag,
                       fmt::format("does not export the required function {} (see "
                                   "<warpcheck/validate/warps/warp_plugin.h>)",
                                   name));
    }
    return reinterpret_cast<Fn>(s);
  }

  /// What is wrong with the warpcheck_output a plugin returned, naming the plugin, the pair
  /// and the rule, or nothing.
  std::optional<std::string> brokenOutput(const warpcheck_output& output, const float* buffer,
                                          const WarpInput& in, int channels) const {
    const std::string who =
        fmt::format("plugin {} on pair {:06d}-{:06d}", path_, in.base, in.target);
    if (output.data != buffer) {
      return fmt::format("{} replaced warpcheck_output.data with its own buffer; a plugin must "
                         "write into the buffer warpcheck allocated (warp_plugin.h)",
                         who);
    }
    if (output.width != in.intrinsics.width || output.height != in.intrinsics.height) {
      return fmt::format("{} set warpcheck_output to {}x{} but the dataset's frames are {}x{}; "
                         "the output's sizes are warpcheck's and must not be changed",
                         who, output.width, output.height, in.intrinsics.width,
                         in.intrinsics.height);
    }
    if (output.channels != channels || output.product != product_ ||
        output.struct_size != sizeof output) {
      return fmt::format("{} changed warpcheck_output's channels, product or struct_size "
                         "(channels {}, expected {}); they are warpcheck's and must not be "
                         "changed",
                         who, output.channels, channels);
    }
    return std::nullopt;
  }

  /// A plugin's string, bounded and made safe for results.json and the terminal.
  static std::string textOf(const char* text) {
    if (text == nullptr) return "(no message)";
    return foreignText(std::string_view(text, ::strnlen(text, kMaxPluginText)));
  }

  void load() {
    // A FIFO would block dlopen forever, a device never ends: the rule of every input file.
    checkInputFile(path_, kNoFileSizeCap, kFlag);
    // A bare name would make dlopen search the library path: a plugin is always a file.
    const std::string file = path_.find('/') == std::string::npos ? "./" + path_ : path_;
    library_.handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (library_.handle == nullptr) {
      const char* e = ::dlerror();
      throw InputError(path_, kFlag, fmt::format("cannot load: {}", e ? e : "dlopen failed"));
    }
    const auto version =
        symbol<warpcheck_plugin_abi_version_fn>(WARPCHECK_PLUGIN_ABI_VERSION_SYMBOL);
    const uint32_t v = version();
    if (v != WARPCHECK_PLUGIN_ABI_VERSION) {
      throw InputError(path_, kFlag,
                       fmt::format("plugin ABI version {} but this warpcheck expects version {} "
                                   "(rebuild the plugin against this warpcheck's "
                                   "<warpcheck/validate/warps/warp_plugin.h>)",
                                   v, WARPCHECK_PLUGIN_ABI_VERSION));
    }
    create_ = symbol<warpcheck_plugin_create_fn>(WARPCHECK_PLUGIN_CREATE_SYMBOL);
    warp_ = symbol<warpcheck_plugin_warp_fn>(WARPCHECK_PLUGIN_WARP_SYMBOL);
    error_ = symbol<warpcheck_plugin_error_fn>(WARPCHECK_PLUGIN_ERROR_SYMBOL);
    destroy_ = symbol<warpcheck_plugin_destroy_fn>(WARPCHECK_PLUGIN_DESTROY_SYMBOL);
  }

  warpcheck_pair pairOf(const WarpInput& in) const {
    warpcheck_pair pair{};
    pair.struct_size = sizeof pair;
    pair.pair_index = in.pairIndex;
    pair.base = in.base;
    pair.target = in.target;
    pair.width = in.intrinsics.width;
    pair.height = in.intrinsics.height;
    pair.fx = in.intrinsics.fx;
    pair.fy = in.intrinsics.fy;
    pair.cx = in.intrinsics.cx;
    pair.cy = in.intrinsics.cy;
    rowMajor(in.worldFromBase, pair.world_from_base);
    rowMajor(in.worldFromTarget, pair.world_from_target);
    for (int i = 0; i < 6; ++i) pair.p[i] = in.p[i];
    pair.base_time_s = size_t(in.base) < times_.size() ? times_[size_t(in.base)] : NAN;
    pair.target_time_s = size_t(in.target) < times_.size() ? times_[size_t(in.target)] : NAN;
    pair.base_rgb = in.baseRgb.empty() ? nullptr : in.baseRgb.data();
    pair.base_depth = in.baseDepth.data();
    return pair;
  }

  std::string path_, pluginName_;
  Library library_;  ///< declared before plugin_: destroyed after destroy_(plugin_) ran
  warpcheck_plugin_create_fn create_ = nullptr;
  warpcheck_plugin_warp_fn warp_ = nullptr;
  warpcheck_plugin_error_fn error_ = nullptr;
  warpcheck_plugin_destroy_fn destroy_ = nullptr;
  warpcheck_plugin* plugin_ = nullptr;
  uint32_t product_ = WARPCHECK_PRODUCT_FLOW;
  bool threadSafe_ = false;
  std::vector<double> times_;
  mutable std::mutex callMutex_;
};

}  // namespace

std::unique_ptr<Warp> makePluginWarp(const std::string& library, const std::string& config) {
  return std::make_unique<PluginWarp>(library, config);
}

}  // namespace warpcheck
