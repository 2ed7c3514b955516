#pragma once
/// Output directories that change as a whole (docs/design.md §8): a run writes every file into a
/// staging directory beside the final one (same parent, so the same file system) and moves it
/// into place last, so the final directory holds exactly one complete run — the previous one
/// until the move, the new one after it — and no file of an older run survives.
///
/// The move exchanges the two directories atomically (renameat2 RENAME_EXCHANGE) and then
/// removes the old run; where the file system cannot exchange, the old directory is renamed
/// away and the staging directory renamed in (then the final name is briefly absent). The
/// side names are short and fixed per final name (`.wc-stage-<hash>`, `.wc-old-<hash>`, within
/// NAME_MAX for any final name), so the next run into the same directory finds what a killed
/// run left: it restores an old run that was renamed away but never replaced, and removes
/// stale staging and old directories.
///
/// One run at a time per final directory: the constructor takes an exclusive flock(2) on a
/// lock file beside it (`.wc-lock-<hash>`, holding the owner's pid), before it recovers or
/// removes anything, and the destructor removes the file and releases the lock. A second run
/// into the same directory fails at once (RuntimeFailure, exit 3: "is in use by another
/// warpcheck (pid N)") or, with LockWait::kWait, waits for the first (issue 25 item 14). The
/// kernel releases the lock of a killed run, so a stale lock file never blocks anyone. On
/// SIGINT, SIGTERM or SIGHUP the staging directory and the lock file are removed
/// (raytrace/io/termination.h).
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <warpcheck/raytrace/io/termination.h>

namespace warpcheck {

/// What a run does when another holds the lock of its final directory.
enum class LockWait { kFail, kWait };

class StagedDirectory {
 public:
  /// Recovers what a killed run into `finalDir` left, then creates an empty staging directory
  /// (and any missing parents of `finalDir`). `where` names the option that gave the path.
  /// `ownedNames` are the entries a run writes into the directory; an existing `finalDir`
  /// holding anything else is refused (InputError), so a mistyped --out never replaces a
  /// directory of other files. Hidden temporaries of this project (`.wc-*`) are always allowed.
  StagedDirectory(std::string finalDir, std::string where, std::vector<std::string> ownedNames,
                  LockWait wait = LockWait::kFail);
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  /// Removes the staging directory unless commit() succeeded, then releases the lock.
  ~StagedDirectory();

  /// Where to write the run's files.
  const std::string& path() const { return staging_; }
  const std::string& finalPath() const { return final_; }
  /// Moves the staging directory onto the final name and removes the previous run.
  /// RuntimeFailure if a rename fails.
  void commit();

 private:
  void recoverAndCheck(const std::string& finalDir, const std::string& where,
                       const std::vector<std::string>& ownedNames);
  void releaseLock();

  std::string final_, staging_, old_, lock_;
  int lockFd_ = -1;
  bool committed_ = false;
  /// The staging directory and the lock file go on SIGINT/SIGTERM/SIGHUP too (termination.h).
  std::unique_ptr<RemoveOnTermination> removeStaging_, removeLock_;
};

/// The fixed side names of `finalDir`: {staging, old}, in the same parent directory.
std::pair<std::string, std::string> stagedSideNames(const std::string& finalDir);
/// The one rule for an output directory that is a symbolic link (dangling or not): refused,
/// since the directory is replaced as a whole (a link would be replaced by a directory, or its
/// target left stale). The `what` part of the message.
std::string symlinkProblem(const std::filesystem::path& link);
/// The lock file of `finalDir`, in the same parent directory.
std::string stagedLockName(const std::string& finalDir);

}  // namespace warpcheck
