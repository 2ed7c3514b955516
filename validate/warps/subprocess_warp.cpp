#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/termination.h>
#include <warpcheck/validate/warps/image_warp.h>
#include <warpcheck/validate/warps/subprocess_warp.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <nlohmann/json.hpp>

extern char** environ;

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFlag = "--command";

std::string lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

/// The last lines a program printed on stderr, with bounded memory: at most kStderrTailLines
/// lines of at most kStderrLineBytes bytes each.
class StderrTail {
 public:
  void add(const char* data, size_t n) {
    for (size_t i = 0; i < n; ++i) {
      if (data[i] == '\n') {
        finishLine();
        continue;
      }
      // Three bytes past the cap are kept until the line ends, so that the cut can step back
      // to the start of a character that crosses it.
      if (current_.size() < kStderrLineBytes + 3) {
        current_ += data[i];
      } else {
        cut_ = true;
      }
    }
  }
  std::vector<std::string> take() {
    if (!current_.empty()) finishLine();
    return {lines_.begin(), lines_.end()};
  }

 private:
  void finishLine() {
    // The cut is on a character boundary, and the program's bytes become valid UTF-8 without
    // control characters: they go into results.json and onto a terminal.
    if (current_.size() > kStderrLineBytes) {
      current_.resize(utf8Prefix(current_, kStderrLineBytes));
      cut_ = true;
    }
    lines_.push_back(cut_ ? foreignText(current_) + "…" : foreignText(current_));
    if (lines_.size() > size_t(kStderrTailLines)) lines_.pop_front();
    current_.clear();
    cut_ = false;
  }
  std::deque<std::string> lines_;
  std::string current_;
  bool cut_ = false;
};

/// Reads what is available on `fd` into `tail`; false at end of file (or an error).
bool drainOnce(int fd, StderrTail& tail) {
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) {
      tail.add(buffer, size_t(n));
      return true;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EAGAIN) return true;
    return false;
  }
}

/// True once `pid` has ended, without reaping it (WNOWAIT): while it is a zombie its pid, and
/// so its process group id, cannot be reused, so killing the group afterwards cannot hit an
/// unrelated process.
bool hasEnded(pid_t pid) {
  siginfo_t info{};
  for (;;) {
    if (::waitid(P_PID, id_t(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0) {
      return info.si_pid == pid;
    }
    if (errno != EINTR) return true;  // ECHILD: nothing left to wait for
  }
}

// The process groups of the programs running now, for the termination handler: one slot per
// program (--jobs is at most 1024), 0 when free. Lock-free atomics, so the handler may read them.
constexpr int kMaxLivePrograms = 1024;
static_assert(std::atomic<pid_t>::is_always_lock_free);
std::atomic<pid_t> gLiveGroups[kMaxLivePrograms];

// Async-signal-safe only (kill): the termination hook (raytrace/io/termination.h).
void killLiveGroups() {
  for (std::atomic<pid_t>& slot : gLiveGroups) {
    const pid_t group = slot.load(std::memory_order_relaxed);
    if (group > 0) ::kill(-group, SIGKILL);
  }
}

/// Set by killProgramsOnTermination: warpcheck is a subreaper (PR_SET_CHILD_SUBREAPER), so a
/// daemon a program started in a new session re-parents to warpcheck instead of init.
std::atomic<bool> gSubreaper{false};

/// Kills and reaps the processes that re-parented to warpcheck (issue 25 item 12): called when
/// no program runs any more (the end of the run, or a termination signal), so every child left
/// is one a program abandoned.
void killAdoptedChildren() {
  if (!gSubreaper.load()) return;
  const pid_t self = ::getpid();
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::ifstream stat(e.path() / "stat");
    std::string text;
    std::getline(stat, text);
    const size_t close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream fields(text.substr(close + 2));
    std::string state;
    long ppid = 0;
    fields >> state >> ppid;
    if (ppid != long(self)) continue;
    const pid_t child = pid_t(std::stol(name));
    ::kill(child, SIGKILL);
    while (::waitpid(child, nullptr, 0) < 0 && errno == EINTR) {
    }
  }
}

int reap(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

/// posix_spawn's attributes and file actions, released on every path.
struct SpawnSetup {
  posix_spawnattr_t attr;
  posix_spawn_file_actions_t actions;
  SpawnSetup(int stderrWrite) {
    posix_spawnattr_init(&attr);
    posix_spawn_file_actions_init(&actions);
    setOwnGroupDefaultSignals(attr);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, stderrWrite, 2);
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
  }
};

/// The path a program name resolves to on PATH (or itself if it holds a '/'); empty if none.
std::string findProgram(const std::string& name) {
  if (name.find('/') != std::string::npos) return name;
  const char* pathEnv = std::getenv("PATH");
  const std::string path = pathEnv ? pathEnv : "/usr/bin:/bin";
  size_t start = 0;
  for (;;) {
    const size_t end = path.find(':', start);
    std::string dir = path.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/" + name;
    struct stat st{};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
    if (end == std::string::npos) return "";
    start = end + 1;
  }
}

/// Up-front check of the program (exit 2 before any pair rather than N failed pairs).
void checkProgram(const std::string& name) {
  if (name.find('{') != std::string::npos) return;  // a placeholder: known only per pair
  const std::string found = findProgram(name);
  if (found.empty()) {
    throw InputError("", kFlag, fmt::format("program '{}' not found on PATH", name));
  }
  struct stat st{};
  if (::stat(found.c_str(), &st) != 0) {
    throw InputError("", kFlag, fmt::format("program '{}' does not exist", name));
  }
  if (!S_ISREG(st.st_mode) || ::access(found.c_str(), X_OK) != 0) {
    throw InputError("", kFlag, fmt::format("program '{}' is not an executable file", name));
  }
}

/// A counting semaphore limiting the programs running at once to --jobs.
class JobSlots {
 public:
  explicit JobSlots(int n) : free_(n) {}
  void acquire() {
    std::unique_lock<std::mutex> lock(mutex_);
    freed_.wait(lock, [&] { return free_ > 0; });
    --free_;
  }
  void release() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      ++free_;
    }
    freed_.notify_one();
  }

 private:
  std::mutex mutex_;
  std::condition_variable freed_;
  int free_;
};

std::string tailText(const std::vector<std::string>& tail) {
  if (tail.empty()) return "; stderr was empty";
  return fmt::format("; last stderr lines:\n{}", fmt::join(tail, "\n"));
}

/// The per-pair status and message of a program run that did not succeed (nullopt if it did).
std::optional<WarpOutput> runFailure(const ProgramRun& run, double timeoutS) {
  WarpOutput out;
  out.status = WarpStatus::kFailed;
  switch (run.end) {
    case ProgramRun::End::kExited:
      if (run.code == 0) return std::nullopt;
      out.message = fmt::format("program exited with status {}", run.code);
      break;
    case ProgramRun::End::kSignalled:
      out.message =
          fmt::format("program was killed by signal {} ({})", run.code, sigabbrev_np(run.code)
                                                                             ? sigabbrev_np(run.code)
                                                                             : "?");
      break;
    case ProgramRun::End::kTimedOut:
      out.status = WarpStatus::kTimeout;
      out.message = fmt::format(
          "program ran longer than --timeout-s {} and was killed with its process group",
          timeoutS);
      break;
    case ProgramRun::End::kNotStarted:
      out.message = fmt::format("program could not be started: {}", std::strerror(run.code));
      break;
  }
  out.message += tailText(run.stderrTail);
  return out;
}

std::string replaceAll(std::string text, const std::string& from, const std::string& to) {
  if (from.empty()) return text;
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

/// `{target_json}`'s bytes, checked: a full or failing disk is the run's failure (exit 3 naming
/// the file), not the program's.
void writeTargetJson(const std::string& file, const std::string& text) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw RuntimeFailure(fmt::format("cannot create {}: {}", file, std::strerror(errno)));
  }
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : ENOSPC;
      ::close(fd);
      throw RuntimeFailure(fmt::format("cannot write {}: {}", file, std::strerror(e)));
    }
    done += size_t(n);
  }
  if (::close(fd) != 0) {
    throw RuntimeFailure(fmt::format("cannot write {}: {}", file, std::strerror(errno)));
  }
}

/// The flow extensions, as readFlowFile reads them.
constexpr const char* kFlowExtensions[] = {".exr", ".flo", ".png", ".npy", ".pfm"};

/// options.outExt checked against options.outKind (defaulted when empty).
std::string checkedOutExt(const SubprocessWarpOptions& options) {
  const bool image = options.outKind == WarpProduct::kImage;
  if (options.outExt.empty()) return image ? ".exr" : ".flo";
  const std::string ext = lowercase(options.outExt);
  const std::vector<std::string> images = readableImageExtensions();
  const bool isImage = std::find(images.begin(), images.end(), ext) != images.end();
  if (image && !isImage) {
    throw InputError("", "--out-ext",
                     fmt::format("'{}' is not an image format OpenImageIO reads (with --out-kind "
                                 "image {{out}} is a warped image, e.g. .exr .tif .png .jpg .ppm){}",
                                 options.outExt,
                                 isFlowExtension(ext) ? "; for a flow drop --out-kind image" : ""));
  }
  if (!image && !isFlowExtension(ext)) {
    throw InputError("", "--out-ext",
                     fmt::format("'{}' is not a flow format ({}); with --out-kind flow (the "
                                 "default) {{out}} is a flow field{}",
                                 options.outExt, fmt::join(kFlowExtensions, " "),
                                 isImage ? "; for a warped image add --out-kind image" : ""));
  }
  return options.outExt;
}

class SubprocessWarp : public Warp {
 public:
  explicit SubprocessWarp(SubprocessWarpOptions options)
      : options_(std::move(options)), words_(splitCommandLine(options_.command)),
        slots_(options_.jobs) {
    if (!(options_.timeoutS > 0) || !std::isfinite(options_.timeoutS)) {
      throw InputError("", "--timeout-s",
                       fmt::format("{} is not a positive number of seconds", options_.timeoutS));
    }
    if (options_.jobs < 1) {
      throw InputError("", "--jobs", fmt::format("{} is not ≥ 1", options_.jobs));
    }
    image_ = options_.outKind == WarpProduct::kImage;
    options_.outExt = checkedOutExt(options_);
    // Placeholders checked once on dummy values: an unknown name fails before any pair.
    std::map<std::string, std::string> dummy;
    for (const char* p : kCommandPlaceholders) dummy[p] = "x";
    for (const std::string& w : words_) expandPlaceholders(w, dummy);
    checkProgram(words_.front());
  }

  ~SubprocessWarp() override {
    killAdoptedChildren();  // daemons the programs left behind
    if (!tempDir_.empty()) {
      std::error_code ec;
      fs::remove_all(tempDir_, ec);
    }
  }

  std::string name() const override {
    std::string program = fs::path(words_.front()).filename().string();
    if (program.empty() || program[0] == '.') program = "program";
    return "command-" + program;
  }
  std::string description() const override {
    return fmt::format("command {} (one run per pair, {{out}} as {})", options_.command,
                       options_.outExt);
  }
  WarpProduct product() const override { return image_ ? WarpProduct::kImage : WarpProduct::kFlow; }

  void prepare(const DatasetIndex& dataset) override {
    dataset_ = dataset;
    std::error_code ec;
    datasetDir_ = fs::absolute(dataset.dir, ec).lexically_normal().string();
    const fs::path base = fs::temp_directory_path(ec);
    std::string pattern = (ec ? fs::path("/tmp") : base).string() + "/warpcheck-command-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw RuntimeFailure(
          fmt::format("cannot create a temporary directory {}: {}", pattern, std::strerror(errno)));
    }
    tempDir_ = pattern;
    removeTempDir_ = std::make_unique<RemoveOnTermination>(tempDir_);
  }

  WarpOutput warp(const WarpInput& in) const override {
    const std::string pair = fmt::format("{:06d}-{:06d}", in.base, in.target);
    const fs::path pairDir = fs::path(tempDir_) / pair;
    // Not create_directories: after a termination signal removed the temporary directory, a
    // pair still starting must not make it again.
    if (terminationRequested()) throw RuntimeFailure("interrupted");
    std::error_code made;
    fs::create_directory(pairDir, made);
    if (made) {
      throw RuntimeFailure(fmt::format("cannot create the temporary directory {}: {}",
                                       pairDir.string(), made.message()));
    }
    const std::string targetJson = (pairDir / "target.json").string();
    const std::string out = (pairDir / ("out" + options_.outExt)).string();
    writeTargetJson(targetJson, targetJsonText(dataset_, in.pairIndex));

    const std::map<std::string, std::string> values = {
        {"base_exr", fs::path(datasetDir_) / dataset_.frames[size_t(in.base)].image},
        {"target_json", targetJson},
        {"out", out},
        {"base", std::to_string(in.base)},
        {"target", std::to_string(in.target)},
        {"pair", pair},
        {"dataset", datasetDir_}};
    std::vector<std::string> argv;
    for (const std::string& w : words_) argv.push_back(expandPlaceholders(w, values));

    slots_.acquire();
    ProgramRun run;
    try {
      run = runProgram(argv, options_.timeoutS);
    } catch (...) {
      slots_.release();
      throw;
    }
    slots_.release();
    WarpOutput result = judgeRun(run, out, in.intrinsics);
    // The temporary paths differ per run: messages name them by their placeholders ({out},
    // {target_json}; the directories holding them as {tmp}) so that results.json is the same
    // bytes for the same program.
    result.message = replaceAll(result.message, out, "{out}");
    result.message = replaceAll(result.message, targetJson, "{target_json}");
    result.message = replaceAll(result.message, tempDir_, "{tmp}");
    std::error_code ec;
    fs::remove_all(pairDir, ec);
    return result;
  }

 private:
  WarpOutput judgeRun(const ProgramRun& run, const std::string& out,
                      const Intrinsics& intrinsics) const {
    if (std::optional<WarpOutput> failure = runFailure(run, options_.timeoutS)) return *failure;
    WarpOutput result;
    result.status = WarpStatus::kFailed;
    std::error_code ec;
    if (!fs::exists(out, ec) || fs::file_size(out, ec) == 0) {
      result.message = "program exited with status 0 but wrote nothing to {out}" +
                       tailText(run.stderrTail);
      return result;
    }
    int width = 0, height = 0;
    try {
      if (image_) {
        // The one reader of `--images` (image_warp.h), the size compared from the header.
        result.image = readWarpedImage(out, intrinsics.width, intrinsics.height);
        width = result.image.width;
        height = result.image.height;
      } else {
        result.flow = readFlowFile(out);
        width = result.flow.width;
        height = result.flow.height;
      }
    } catch (const ImageSizeMismatch& e) {
      result.message = fmt::format("program wrote {}x{} but the dataset's frames are {}x{}",
                                   e.width, e.height, intrinsics.width, intrinsics.height);
      return result;
    } catch (const InputError& e) {
      result.message = fmt::format("program's output is unreadable: {}", e.what());
      return result;
    }
    if (width != intrinsics.width || height != intrinsics.height) {
      result.message = fmt::format("program wrote {}x{} but the dataset's frames are {}x{}", width,
                                   height, intrinsics.width, intrinsics.height);
      result.flow = {};
      result.image = {};
      return result;
    }
    result.status = WarpStatus::kOk;
    return result;
  }

  SubprocessWarpOptions options_;
  std::vector<std::string> words_;
  bool image_ = false;
  DatasetIndex dataset_;
  std::string datasetDir_, tempDir_;
  std::unique_ptr<RemoveOnTermination> removeTempDir_;  ///< Ctrl-C removes it too
  mutable JobSlots slots_;
};

}  // namespace

void setOwnGroupDefaultSignals(posix_spawnattr_t& attr) {
  sigset_t all, none;
  sigfillset(&all);
  sigemptyset(&none);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
}

LiveGroup::LiveGroup(pid_t group) {
  for (std::atomic<pid_t>& slot : gLiveGroups) {
    pid_t expected = 0;
    if (slot.compare_exchange_strong(expected, group)) {
      slot_ = &slot;
      return;
    }
  }
}

void LiveGroup::release() {
  if (slot_) slot_->store(0);
  slot_ = nullptr;
}

std::string targetJsonText(const DatasetIndex& dataset, int pairIndex) {
  const DatasetPair& pair = dataset.pairs[size_t(pairIndex)];
  const auto rows = [](const glm::dmat4& m) {
    nlohmann::ordered_json r = nlohmann::ordered_json::array();
    for (int row = 0; row < 4; ++row) r.push_back({m[0][row], m[1][row], m[2][row], m[3][row]});
    return r;
  };
  const Intrinsics& in = dataset.intrinsics;
  nlohmann::ordered_json j;
  j["base"] = pair.base;
  j["target"] = pair.target;
  j["intrinsics"] = {{"width", in.width}, {"height", in.height}, {"fx", in.fx},
                     {"fy", in.fy},       {"cx", in.cx},         {"cy", in.cy}};
  j["world_from_base"] = rows(dataset.frames[size_t(pair.base)].worldFromCamera);
  j["world_from_target"] = rows(dataset.frames[size_t(pair.target)].worldFromCamera);
  j["p"] = std::vector<double>(pair.p.p.begin(), pair.p.p.end());
  j["time_s"] = dataset.frames[size_t(pair.target)].timeS;
  return j.dump(2) + "\n";
}

ProgramRun runProgram(const std::vector<std::string>& argv, double timeoutS) {
  ProgramRun run;
  if (terminationRequested()) {  // the run is ending: start nothing the handler would miss
    run.code = EINTR;
    return run;
  }
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    run.code = errno;
    return run;
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  int spawned = 0;
  {
    SpawnSetup setup(fds[1]);
    spawned = ::posix_spawnp(&pid, args[0], &setup.actions, &setup.attr, args.data(), environ);
  }
  ::close(fds[1]);
  if (spawned != 0) {
    ::close(fds[0]);
    run.code = spawned;
    return run;
  }
  LiveGroup live(pid);
  ::fcntl(fds[0], F_SETFL, ::fcntl(fds[0], F_GETFL) | O_NONBLOCK);

  using Clock = std::chrono::steady_clock;
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeoutS));
  StderrTail tail;
  bool open = true, timedOut = false;
  for (;;) {
    if (hasEnded(pid)) break;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      timedOut = true;
      break;
    }
    // Short slices: the child's exit is noticed within a few ms even when a process it left
    // behind keeps the pipe open.
    pollfd p{fds[0], POLLIN, 0};
    const int wait = int(std::min<long long>(left.count(), open ? 20 : 2));
    if (::poll(open ? &p : nullptr, open ? 1 : 0, wait) > 0) open = drainOnce(fds[0], tail);
  }
  // Kill the whole group: on timeout the program with all its children, otherwise whatever it
  // left running. The leader is not reaped yet, so the group id is still ours.
  ::kill(-pid, SIGKILL);
  live.release();
  const int status = reap(pid);
  while (open && drainOnce(fds[0], tail)) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0) break;
  }
  ::close(fds[0]);
  run.stderrTail = tail.take();
  if (timedOut) {
    run.end = ProgramRun::End::kTimedOut;
  } else if (WIFEXITED(status)) {
    run.end = ProgramRun::End::kExited;
    run.code = WEXITSTATUS(status);
  } else {
    run.end = ProgramRun::End::kSignalled;
    run.code = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  }
  return run;
}

bool isFlowExtension(const std::string& ext) {
  const std::string e = lowercase(ext);
  return std::find(std::begin(kFlowExtensions), std::end(kFlowExtensions), e) !=
         std::end(kFlowExtensions);
}

std::unique_ptr<Warp> makeSubprocessWarp(const SubprocessWarpOptions& options) {
  return std::make_unique<SubprocessWarp>(options);
}

void killProgramsOnTermination() {
  setTerminationSignalHook(killLiveGroups);
  setTerminationThreadHook(killAdoptedChildren);
  installTerminationCleanup();
  if (::prctl(PR_SET_CHILD_SUBREAPER, 1) == 0) gSubreaper = true;
}

}  // namespace warpcheck
