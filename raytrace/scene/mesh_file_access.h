#pragma once
// Internal to the mesh loader (not installed): assimp's file access and log, kept apart from
// the geometry and materials of mesh_loader.cpp.
#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/LogStream.hpp>
#include <sys/stat.h>

#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/scene/mesh_loader.h>

namespace warpcheck::mesh_detail {

// ---------------------------------------------------------------------------------------------
// Assimp file access: every file assimp opens gets the input-file checks and is read whole
// (capped) into memory; assimp never touches the file system itself.

class MemoryStream final : public Assimp::IOStream {
 public:
  explicit MemoryStream(std::shared_ptr<const std::string> data) : data_(std::move(data)) {}
  size_t Read(void* buffer, size_t size, size_t count) override {
    if (size == 0 || count == 0 || pos_ >= data_->size()) return 0;
    const size_t n = std::min(count, (data_->size() - pos_) / size);
    std::memcpy(buffer, data_->data() + pos_, n * size);
    pos_ += n * size;
    return n;
  }
  size_t Write(const void*, size_t, size_t) override { return 0; }
  aiReturn Seek(size_t offset, aiOrigin origin) override {
    size_t target = 0;
    switch (origin) {
      case aiOrigin_SET:
        target = offset;
        break;
      case aiOrigin_CUR:
        if (offset > data_->size() - pos_) return aiReturn_FAILURE;
        target = pos_ + offset;
        break;
      case aiOrigin_END:
        if (offset > data_->size()) return aiReturn_FAILURE;
        target = data_->size() - offset;
        break;
      default:
        return aiReturn_FAILURE;
    }
    if (target > data_->size()) return aiReturn_FAILURE;
    pos_ = target;
    return aiReturn_SUCCESS;
  }
  size_t Tell() const override { return pos_; }
  size_t FileSize() const override { return data_->size(); }
  void Flush() override {}

 private:
  std::shared_ptr<const std::string> data_;
  size_t pos_ = 0;
};

class CheckedIOSystem final : public Assimp::IOSystem {
 public:
  bool Exists(const char* file) const override {
    struct stat st {};
    return file != nullptr && ::stat(file, &st) == 0;
  }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (file == nullptr) return nullptr;
    if (mode != nullptr && std::strpbrk(mode, "wa+") != nullptr) return nullptr;  // read only
    const std::string path(file);
    auto it = cache_.find(path);
    if (it == cache_.end()) {
      // Exceptions must not cross assimp: a refused file is recorded and reported after
      // ReadFile returns. A missing file is only noted: assimp decides whether it matters.
      if (const auto bad = inputFileProblem(path, kMaxMeshFileBytes);
          bad && *bad == "does not exist") {
        missing_.push_back(path);
        return nullptr;
      }
      try {
        auto data = std::make_shared<const std::string>(readInputFile(path, kMaxMeshFileBytes));
        it = cache_.emplace(path, std::move(data)).first;
      } catch (const InputError& e) {
        refused_.push_back(e.what());
        return nullptr;
      }
    }
    return new MemoryStream(it->second);
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }

  /// Files that exist but were refused (FIFO, device, directory, above the cap, unreadable).
  const std::vector<std::string>& refused() const { return refused_; }
  /// Files assimp asked for that do not exist.
  const std::vector<std::string>& missing() const { return missing_; }
  /// Files read, in path order.
  std::vector<std::string> opened() const {
    std::vector<std::string> paths;
    for (const auto& [path, data] : cache_) paths.push_back(path);
    return paths;
  }

 private:
  std::map<std::string, std::shared_ptr<const std::string>> cache_;
  std::vector<std::string> refused_, missing_;
};

/// assimp's log (its process-wide DefaultLogger) while one import runs: warnings and errors
/// are kept for the messages, nothing is printed.
class CapturedLog final : public Assimp::LogStream {
 public:
  explicit CapturedLog(std::vector<std::string>& lines) : lines_(lines) {}
  void write(const char* message) override {
    if (message == nullptr || lines_.size() >= 64) return;
    std::string line(message);
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    lines_.push_back(std::move(line));
  }

 private:
  std::vector<std::string>& lines_;
};

/// One import at a time: the logger is global.
inline std::mutex& assimpMutex() {
  static std::mutex m;
  return m;
}

/// A log line without assimp's "Warn,  T0: " prefix.
inline std::string logText(const std::string& line) {
  const size_t colon = line.find(": ");
  return colon == std::string::npos || colon > 12 ? line : line.substr(colon + 2);
}

}  // namespace warpcheck::mesh_detail
