#include <warpcheck/raytrace/io/atomic_file.h>

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

fs::path directoryOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

/// Extensions longer than this are not kept in the temporary name (no format has one).
constexpr size_t kMaxKeptExtension = 16;
constexpr std::string_view kTempPrefix = ".wc-tmp-";

std::string makeTempPath(const std::string& finalPath) {
  static std::atomic<unsigned long long> counter{0};
  const fs::path p(finalPath);
  std::string ext = p.extension().string();
  if (ext.size() > kMaxKeptExtension) ext.clear();
  const std::string name =
      fmt::format("{}{}-{}{}", kTempPrefix, long(::getpid()), counter.fetch_add(1), ext);
  return (p.parent_path() / name).string();
}

/// The writer's process id if `name` is a temporary of AtomicOutput (this form, or the
/// `.<stem>.tmp-<pid>-<n><ext>` form of earlier versions), else 0.
long temporaryOwner(const std::string& name) {
  static const std::regex current(R"(^\.wc-tmp-([0-9]{1,9})-[0-9]+(\.[^.]*)?$)");
  static const std::regex earlier(R"(^\..*\.tmp-([0-9]{1,9})-[0-9]+(\.[^.]*)?$)");
  std::smatch m;
  if (std::regex_match(name, m, current) || std::regex_match(name, m, earlier)) {
    return std::stol(m[1].str());
  }
  return 0;
}

/// Removes temporaries that a killed run left in `dir` (their writer no longer exists), once
/// per directory and process (docs/design.md §8).
void removeLeftoverTemporaries(const fs::path& dir) {
  static std::mutex mutex;
  static std::set<std::string> done;
  {
    std::lock_guard lock(mutex);
    if (!done.insert(fs::absolute(dir).lexically_normal().string()).second) return;
  }
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const long pid = temporaryOwner(it->path().filename().string());
    if (pid <= 0 || pid == long(::getpid())) continue;
    if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;  // its writer is alive
    std::error_code ignored;
    if (it->is_regular_file(ignored)) fs::remove(it->path(), ignored);
  }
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
  removeLeftoverTemporaries(directoryOf(finalPath_));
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
