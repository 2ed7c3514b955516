#include <warpcheck/raytrace/io/staged_directory.h>

#include <fcntl.h>
#include <fmt/format.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <thread>
#include <tuple>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

/// FNV-1a, 64 bit: a stable short name per final directory name (not a security measure; two
/// names colliding only means two outputs share side names).
uint64_t fnv1a(std::string_view s) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

fs::path normalised(const std::string& dir) {
  std::error_code ec;
  fs::path p = fs::absolute(fs::path(dir), ec).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

void removeTree(const fs::path& p) {
  std::error_code ec;
  if (fs::symlink_status(p, ec).type() == fs::file_type::not_found) return;
  fs::remove_all(p, ec);
  if (ec) throw RuntimeFailure(fmt::format("cannot remove {}: {}", p.string(), ec.message()));
}

bool exists(const fs::path& p) {
  std::error_code ec;
  return fs::symlink_status(p, ec).type() != fs::file_type::not_found;
}

void renameOrThrow(const fs::path& from, const fs::path& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    throw RuntimeFailure(fmt::format("cannot rename {} to {}: {}", from.string(), to.string(),
                                     std::strerror(errno)));
  }
}

/// The pid written in a lock file, or "?".
std::string lockOwner(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid = n > 0 ? std::string(text, size_t(n)) : "";
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid.empty() ? "?" : pid;
}

/// Takes the exclusive lock of `lock` (creating the file) and returns its descriptor. A lock
/// file is removed by its owner when done, so the file locked must still be the one at the
/// path (same inode) or the lock belongs to nobody: then try again on the new file.
int takeLock(const std::string& lock, const std::string& finalDir, const std::string& where,
             LockWait wait) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw InputError(finalDir, where,
                       fmt::format("cannot create the lock file {} beside it ({})", lock,
                                   std::strerror(errno)));
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      if (e != EWOULDBLOCK && e != EINTR) {
        ::close(fd);
        throw RuntimeFailure(
            fmt::format("{}: cannot lock {}: {}", finalDir, lock, std::strerror(e)));
      }
      const std::string owner = lockOwner(fd);
      ::close(fd);
      // A report merge waits for another shard's (bounded: a merge takes seconds).
      if (wait == LockWait::kWait &&
          std::chrono::steady_clock::now() - start < std::chrono::minutes(10)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      throw RuntimeFailure(fmt::format(
          "{}: {} is in use by another warpcheck (pid {}); wait for it to finish or choose "
          "another {}",
          finalDir, where, owner, where));
    }
    struct stat held{}, named{};
    if (::fstat(fd, &held) != 0 || ::stat(lock.c_str(), &named) != 0 ||
        held.st_ino != named.st_ino || held.st_dev != named.st_dev) {
      ::close(fd);  // removed by its previous owner between our open and our lock
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
      // The pid is only for the message of a second run: the lock holds without it.
    }
    return fd;
  }
}

}  // namespace

std::string symlinkProblem(const std::filesystem::path& link) {
  std::error_code ec;
  const fs::path target = fs::read_symlink(link, ec);
  return fmt::format("is a symbolic link (to \"{}\"{}); an output directory is replaced as a "
                     "whole, so give the directory itself",
                     target.string(), fs::exists(link, ec) ? "" : ", which does not exist");
}

std::string stagedLockName(const std::string& finalDir) {
  const fs::path p = normalised(finalDir);
  return (p.parent_path() / fmt::format(".wc-lock-{:016x}", fnv1a(p.filename().string())))
      .string();
}

std::pair<std::string, std::string> stagedSideNames(const std::string& finalDir) {
  const fs::path p = normalised(finalDir);
  const std::string tag = fmt::format("{:016x}", fnv1a(p.filename().string()));
  return {(p.parent_path() / (".wc-stage-" + tag)).string(),
          (p.parent_path() / (".wc-old-" + tag)).string()};
}

StagedDirectory::StagedDirectory(std::string finalDir, std::string where,
                                 std::vector<std::string> ownedNames, LockWait wait) {
  const fs::path p = normalised(finalDir);
  if (finalDir.empty() || !p.has_filename() || p == p.root_path()) {
    throw InputError(finalDir, where, "expected a directory name with a parent directory");
  }
  final_ = p.string();
  std::tie(staging_, old_) = stagedSideNames(final_);

  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec || !fs::is_directory(p.parent_path())) {
    throw InputError(finalDir, where,
                     fmt::format("cannot create the parent directory \"{}\" ({})",
                                 p.parent_path().string(),
                                 ec ? ec.message() : "a file of that name exists"));
  }
  // Nothing beside OUT is touched before the lock is ours: a second run must not remove the
  // first one's staging directory.
  lock_ = stagedLockName(final_);
  lockFd_ = takeLock(lock_, finalDir, where, wait);
  removeLock_ = std::make_unique<RemoveOnTermination>(lock_);
  removeStaging_ = std::make_unique<RemoveOnTermination>(staging_);
  try {
    recoverAndCheck(finalDir, where, ownedNames);
  } catch (...) {
    releaseLock();
    throw;
  }
}

void StagedDirectory::releaseLock() {
  removeStaging_.reset();
  removeLock_.reset();
  if (lockFd_ < 0) return;
  ::unlink(lock_.c_str());  // before the close: the next owner locks a fresh file
  ::close(lockFd_);
  lockFd_ = -1;
}

void StagedDirectory::recoverAndCheck(const std::string& finalDir, const std::string& where,
                                      const std::vector<std::string>& ownedNames) {
  const fs::path p(final_);
  std::error_code ec;
  // A killed run: its old directory renamed away but the new one never renamed in means the
  // old one is the last complete run; with both present, the move had happened.
  if (exists(old_)) {
    if (!exists(final_)) {
      renameOrThrow(old_, final_);
    } else {
      removeTree(old_);
    }
  }
  removeTree(staging_);

  const fs::file_status st = fs::symlink_status(p, ec);
  if (st.type() != fs::file_type::not_found) {
    if (fs::is_symlink(st)) throw InputError(finalDir, where, symlinkProblem(p));
    if (!fs::is_directory(st)) {
      throw InputError(finalDir, where, "exists and is not a directory");
    }
    for (const fs::directory_entry& e : fs::directory_iterator(p, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(".wc-", 0) == 0) continue;
      if (std::find(ownedNames.begin(), ownedNames.end(), name) == ownedNames.end()) {
        throw InputError(finalDir, where,
                         fmt::format("holds \"{}\", which this command does not write; refusing "
                                     "to replace the directory (choose an empty or new one)",
                                     name));
      }
    }
    if (ec) throw InputError(finalDir, where, "cannot list the directory: " + ec.message());
  }
  if (!fs::create_directory(staging_, ec) || ec) {
    throw InputError(finalDir, where,
                     fmt::format("cannot create a directory beside it ({})",
                                 ec ? ec.message() : "it exists"));
  }
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ignored;  // best effort: never throw from a destructor
    fs::remove_all(staging_, ignored);
  }
  releaseLock();
}

void StagedDirectory::commit() {
  if (committed_) return;
  if (!exists(final_)) {
    renameOrThrow(staging_, final_);
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) ==
             0) {
    // The previous run now sits at the staging name.
    committed_ = true;
    removeTree(staging_);
    return;
  } else {
    renameOrThrow(final_, old_);
    renameOrThrow(staging_, final_);
    removeTree(old_);
  }
  committed_ = true;
}

}  // namespace warpcheck
