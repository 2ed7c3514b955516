#include <warpcheck/raytrace/scene/embree_handles.h>

#include <fmt/format.h>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unrecognised error code";
}

// Called by Embree on any API error. Must not throw (it runs inside Embree's C API), so it
// records the first message for EmbreeDevice::throwIfError.
void onEmbreeError(void* user, RTCError code, const char* message) {
  auto* state = static_cast<EmbreeDevice::State*>(user);
  std::lock_guard lock(state->mutex);
  if (!state->failed.load()) {
    state->firstError = fmt::format("Embree {}: {}", errorName(code), message ? message : "");
    state->failed.store(true);
  }
}

// Counts Embree's allocations so the benchmark can report bytes per terrain triangle including
// the BVH (Embree has no other way to query its memory use). Returning true allows the
// allocation.
bool onEmbreeMemory(void* user, ssize_t bytes, bool /*post*/) {
  auto* state = static_cast<EmbreeDevice::State*>(user);
  const int64_t now = state->bytes.fetch_add(bytes) + bytes;
  int64_t peak = state->peak.load();
  while (now > peak && !state->peak.compare_exchange_weak(peak, now)) {
  }
  return true;
}

}  // namespace

EmbreeDevice::EmbreeDevice(const char* config) : state_(std::make_unique<State>()) {
  device_ = rtcNewDevice(config);
  if (!device_) {
    throw RuntimeFailure(
        fmt::format("cannot create the Embree device: {}", errorName(rtcGetDeviceError(nullptr))));
  }
  rtcSetDeviceErrorFunction(device_, onEmbreeError, state_.get());
  rtcSetDeviceMemoryMonitorFunction(device_, onEmbreeMemory, state_.get());
}

EmbreeDevice::~EmbreeDevice() {
  if (device_) rtcReleaseDevice(device_);
}

void EmbreeDevice::throwIfError(const std::string& during) const {
  if (!state_->failed.load()) return;
  std::lock_guard lock(state_->mutex);
  throw RuntimeFailure(fmt::format("{} failed: {}", during, state_->firstError));
}

EmbreeScene::EmbreeScene(const EmbreeDevice& device) : scene_(rtcNewScene(device.get())) {
  device.throwIfError("rtcNewScene");
  if (!scene_) throw RuntimeFailure("rtcNewScene returned no scene");
}

EmbreeScene& EmbreeScene::operator=(EmbreeScene&& other) noexcept {
  if (this != &other) {
    if (scene_) rtcReleaseScene(scene_);
    scene_ = other.scene_;
    other.scene_ = nullptr;
  }
  return *this;
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
}

EmbreeGeometry::EmbreeGeometry(const EmbreeDevice& device, RTCGeometryType type)
    : geometry_(rtcNewGeometry(device.get(), type)) {
  device.throwIfError("rtcNewGeometry");
  if (!geometry_) throw RuntimeFailure("rtcNewGeometry returned no geometry");
}

EmbreeGeometry::~EmbreeGeometry() {
  if (geometry_) rtcReleaseGeometry(geometry_);
}

unsigned EmbreeGeometry::commitAndAttach(RTCScene scene) {
  rtcCommitGeometry(geometry_);
  return rtcAttachGeometry(scene, geometry_);
}

}  // namespace warpcheck
