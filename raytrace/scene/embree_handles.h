#pragma once
/// RAII owners for Embree's device and scene handles (docs/design.md §9: "Embree device and scene in
/// RAII wrappers with the error callback registered at creation"). Embree reports errors through
/// a C callback; throwing across Embree's C API is not allowed, so the callback records the
/// first error and the owners turn it into a RuntimeFailure at the next check (exit code 3).
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

namespace warpcheck {

/// Owns one RTCDevice. The error callback and a memory monitor (which counts the bytes Embree
/// allocates, BVHs included) are registered right after rtcNewDevice.
class EmbreeDevice {
 public:
  /// Creates the device with an optional Embree configuration string; RuntimeFailure if Embree
  /// cannot create it.
  explicit EmbreeDevice(const char* config = nullptr);
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;
  ~EmbreeDevice();

  RTCDevice get() const { return device_; }
  /// Throws RuntimeFailure naming `during` if Embree reported an error since the last check.
  void throwIfError(const std::string& during) const;
  /// Bytes currently allocated by Embree on this device (geometry copies, BVHs, ...).
  int64_t embreeBytes() const { return state_->bytes.load(); }
  /// Highest value embreeBytes() has reached.
  int64_t peakEmbreeBytes() const { return state_->peak.load(); }

  /// Shared between the device and Embree's callbacks; stable address for the user pointer.
  struct State {
    std::mutex mutex;
    std::string firstError;
    std::atomic<bool> failed{false};
    std::atomic<int64_t> bytes{0}, peak{0};
  };

 private:
  RTCDevice device_ = nullptr;
  std::unique_ptr<State> state_;
};

/// Owns one RTCScene (top-level or an instanced prototype) created on an EmbreeDevice.
class EmbreeScene {
 public:
  EmbreeScene() = default;
  explicit EmbreeScene(const EmbreeDevice& device);
  EmbreeScene(EmbreeScene&& other) noexcept : scene_(other.scene_) { other.scene_ = nullptr; }
  EmbreeScene& operator=(EmbreeScene&& other) noexcept;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;
  ~EmbreeScene();

  RTCScene get() const { return scene_; }

 private:
  RTCScene scene_ = nullptr;
};

/// Owns one RTCGeometry until it is attached (a scene keeps its own reference after
/// rtcAttachGeometry, so releasing ours then is the documented ownership pattern).
class EmbreeGeometry {
 public:
  EmbreeGeometry(const EmbreeDevice& device, RTCGeometryType type);
  EmbreeGeometry(const EmbreeGeometry&) = delete;
  EmbreeGeometry& operator=(const EmbreeGeometry&) = delete;
  ~EmbreeGeometry();

  RTCGeometry get() const { return geometry_; }
  /// Commits the geometry, attaches it to `scene` and returns its geometry id.
  unsigned commitAndAttach(RTCScene scene);

 private:
  RTCGeometry geometry_ = nullptr;
};

}  // namespace warpcheck
