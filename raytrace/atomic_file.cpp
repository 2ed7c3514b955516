#include <warpcheck/raytrace/atomic_file.h>

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <warpcheck/raytrace/input_error.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

fs::path directoryOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

std::string makeTempPath(const std::string& finalPath) {
  static std::atomic<unsigned long long> counter{0};
  const fs::path p(finalPath);
  const std::string name = fmt::format(".{}.tmp-{}-{}{}", p.stem().string(), long(::getpid()),
                                       counter.fetch_add(1), p.extension().string());
  return (p.parent_path() / name).string();
}

}  // namespace

void checkOutputPath(const std::string& path, const std::string& where) {
  if (path.empty()) throw InputError(path, where, "output path is empty");
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw InputError(path, where, "output path is a directory, expected a file name");
  }
  const fs::path dir = directoryOf(path);
  if (!fs::is_directory(dir, ec)) {
    throw InputError(path, where,
                     fmt::format("output directory \"{}\" does not exist", dir.string()));
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw InputError(path, where,
                     fmt::format("output directory \"{}\" is not writable", dir.string()));
  }
}

AtomicOutput::AtomicOutput(std::string finalPath)
    : finalPath_(std::move(finalPath)), tempPath_(makeTempPath(finalPath_)) {
  checkOutputPath(finalPath_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ignored;  // best effort: never throw from a destructor
    fs::remove(tempPath_, ignored);
  }
}

void AtomicOutput::commit() {
  if (committed_) return;
  if (std::rename(tempPath_.c_str(), finalPath_.c_str()) != 0) {
    throw RuntimeFailure(
        fmt::format("cannot rename {} to {}: {}", tempPath_, finalPath_, std::strerror(errno)));
  }
  committed_ = true;
}

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  AtomicOutput out(path);
  {
    std::ofstream file(out.tempPath(), std::ios::binary | std::ios::trunc);
    if (!file) {
      throw RuntimeFailure(
          fmt::format("cannot create {}: {}", out.tempPath(), std::strerror(errno)));
    }
    file.write(bytes.data(), std::streamsize(bytes.size()));
    file.close();
    if (!file) {
      throw RuntimeFailure(
          fmt::format("cannot write {}: {}", out.tempPath(), std::strerror(errno)));
    }
  }
  out.commit();
}

}  // namespace warpcheck
