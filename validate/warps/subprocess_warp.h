#pragma once
/// `warpcheck validate --command 'prog {base_exr} {target_json} {out}'` (docs/validate-your-warp.md
/// "A program in any language"): a warp written in any language, run once per pair as a child
/// process, as an adapter over `Warp` (validate/warps/warp.h).
/// Its command words: command_words.h.
#include <warpcheck/validate/warps/command_words.h>
#include <warpcheck/validate/warps/warp.h>

#include <spawn.h>
#include <sys/types.h>

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace warpcheck {

/// The `{target_json}` document of pair `pairIndex` (contract, docs/design.md §5): exactly the
/// keys base, target, intrinsics {width, height, fx, fy, cx, cy}, world_from_base and
/// world_from_target (4 rows of 4), p (6) and time_s (the target frame's time), numbers printed
/// so that they read back bit for bit.
std::string targetJsonText(const DatasetIndex& dataset, int pairIndex);

/// How one run of a program ended.
struct ProgramRun {
  enum class End { kExited, kSignalled, kTimedOut, kNotStarted } end = End::kNotStarted;
  int code = 0;  ///< exit status (kExited), signal number (kSignalled), errno (kNotStarted)
  std::vector<std::string> stderrTail;  ///< its last stderr lines (at most kStderrTailLines)
};
inline constexpr int kStderrTailLines = 10;
/// Longer stderr lines are cut to this many bytes (and "…" appended): the tail's memory is
/// bounded whatever the program prints.
inline constexpr size_t kStderrLineBytes = 400;

/// Runs `argv` (argv[0] looked up on PATH unless it holds a '/') in its own process group with
/// stdin and stdout on /dev/null and stderr captured, for at most `timeoutS` seconds; on timeout
/// the whole group is killed with SIGKILL. When it ends, whatever it left running in its group
/// is killed too, and the child is always reaped.
ProgramRun runProgram(const std::vector<std::string>& argv, double timeoutS);

/// For the command line: on SIGINT, SIGTERM or SIGHUP, kill the process groups of the programs
/// runProgram is running, remove the temporary directories and staging directories
/// (raytrace/io/termination.h), then end as that signal would have (default action, signal
/// raised again). No program is started once such a signal arrived. The programs run in their
/// own process groups so that
/// a timeout can kill what they started — which also keeps a terminal's Ctrl-C, sent to
/// warpcheck's group, from reaching them. Idempotent. The library never installs it itself: a
/// host embedding warpcheck (Python) keeps its own handlers.
void killProgramsOnTermination();

/// Holds a running process group (a program's, an isolated plugin's) in the set the termination
/// hook of killProgramsOnTermination kills, until release(). release() must come after the
/// group was killed and before its leader is reaped, so that the hook never signals a group id
/// the system may have given to someone else.
/// Sets `attr` so the child starts in a process group of its own (pgid = its pid: a timeout
/// kills everything it started) with default signal dispositions and an empty signal mask,
/// whatever warpcheck's threads have. For --command programs and isolated plugin hosts.
void setOwnGroupDefaultSignals(posix_spawnattr_t& attr);

class LiveGroup {
 public:
  explicit LiveGroup(pid_t group);
  void release();
  ~LiveGroup() { release(); }
  LiveGroup(const LiveGroup&) = delete;
  LiveGroup& operator=(const LiveGroup&) = delete;

 private:
  std::atomic<pid_t>* slot_ = nullptr;
};

struct SubprocessWarpOptions {
  std::string command;  ///< the --command string
  /// What the program returns (--out-kind): a flow field or a warped image. Explicit, never
  /// guessed from the extension (.png and .exr are both).
  WarpProduct outKind = WarpProduct::kFlow;
  /// The extension of {out} (--out-ext), choosing only the file format: for flows one that
  /// readFlowFile reads, for images one that readWarpedImage reads (the same files as
  /// `--images`). Empty: .flo for flows, .exr for images.
  std::string outExt;
  double timeoutS = 60;  ///< per pair
  int jobs = 1;          ///< programs running at once, ≥ 1
};

/// True if `ext` (with its dot, case-insensitive) is a flow format readFlowFile reads.
bool isFlowExtension(const std::string& ext);

/// The `--command` warp. Checks up front (InputError, exit 2): the command splits, its
/// placeholders are known, the program exists and is executable, `outExt` is an extension of
/// `outKind` (naming --out-kind when it is one of the other kind), timeoutS > 0 and jobs ≥ 1. prepare() creates a private temporary directory
/// (removed by the destructor, also when the run fails); each pair gets its own subdirectory
/// there, removed when the pair is done. A program that exits non-zero, is killed by a signal,
/// writes nothing or something unreadable or of the wrong size (compared from the file's header,
/// before decoding) makes that pair `failed`, one
/// past the time limit `timeout`, with the exit status and the stderr tail in the message.
std::unique_ptr<Warp> makeSubprocessWarp(const SubprocessWarpOptions& options);

}  // namespace warpcheck
