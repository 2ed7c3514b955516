#pragma once
/// What a run leaves behind when SIGINT (Ctrl-C), SIGTERM or SIGHUP ends it (issue 25 item 9):
/// nothing. Temporary and staging directories register here while they exist; the executable
/// installs the handler once, and on one of those signals the registered paths are removed and
/// the process then ends by that same signal (its exit status says "interrupted", as before).
///
/// The signal handler itself only runs an optional async-signal-safe hook (kill(2) of the
/// programs' process groups, validate/warps/subprocess_warp.h) and wakes a cleanup thread, which
/// removes the paths (remove_all is not async-signal-safe) and re-raises the signal with its
/// default action. A library host that keeps its own handlers (Python) never installs it; the
/// registrations then cost nothing.
#include <string>

namespace warpcheck {

/// Installs the handlers for SIGINT, SIGTERM and SIGHUP and starts the cleanup thread.
/// Idempotent.
void installTerminationCleanup();

/// True once a termination signal arrived (new programs must not be started then).
bool terminationRequested();

/// An async-signal-safe function the handler calls first (at most one; nullptr to clear).
void setTerminationSignalHook(void (*hook)());
/// A function the cleanup thread calls after removing the paths, before the process ends (at
/// most one; need not be async-signal-safe).
void setTerminationThreadHook(void (*hook)());

/// Registers `path` (a file or directory tree) for removal on termination while alive.
class RemoveOnTermination {
 public:
  explicit RemoveOnTermination(std::string path);
  ~RemoveOnTermination();
  RemoveOnTermination(const RemoveOnTermination&) = delete;
  RemoveOnTermination& operator=(const RemoveOnTermination&) = delete;

 private:
  std::string path_;
};

}  // namespace warpcheck
