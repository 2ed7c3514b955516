#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/warps/isolated_plugin_warp.h>
#include <warpcheck/validate/warps/plugin_warp.h>
#include <warpcheck/validate/warps/subprocess_warp.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <span>
#include <type_traits>
#include <vector>

extern char** environ;

namespace warpcheck {

namespace {

using Clock = std::chrono::steady_clock;
constexpr Clock::time_point kNoDeadline = Clock::time_point::max();
constexpr const char* kFlag = "--plugin";
constexpr double kMinLoadSeconds = 60;
/// The largest message: an image of kMaxImagePixels RGBA floats is 1 GiB; anything longer is a
/// corrupt stream.
constexpr uint64_t kMaxMessageBytes = uint64_t(3) << 30;

/// A message being written: plain values, strings and float arrays, in host byte order (both
/// ends are the same executable).
class Writer {
 public:
  template <typename T>
  Writer& put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  Writer& text(const std::string& s) {
    put<uint64_t>(s.size());
    bytes_ += s;
    return *this;
  }
  Writer& floats(std::span<const float> f) {
    put<uint64_t>(f.size());
    bytes_.append(reinterpret_cast<const char*>(f.data()), f.size_bytes());
    return *this;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  template <typename T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, take(sizeof v), sizeof v);
    return v;
  }
  std::string text() {
    const auto n = get<uint64_t>();
    return std::string(take(n), n);
  }
  std::vector<float> floats() {
    const auto n = get<uint64_t>();
    if (n > bytes_.size() / sizeof(float)) fail();
    std::vector<float> f(n);
    std::memcpy(f.data(), take(n * sizeof(float)), n * sizeof(float));
    return f;
  }

 private:
  const char* take(uint64_t n) {
    if (n > bytes_.size() - at_) fail();
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  [[noreturn]] static void fail() {
    throw RuntimeFailure("isolated plugin: a truncated or corrupt message between processes");
  }
  const std::string& bytes_;
  size_t at_ = 0;
};

enum class Io { kOk, kClosed, kTimedOut };

/// Waits for `events` on `fd` until `deadline`.
Io waitFor(int fd, short events, Clock::time_point deadline) {
  for (;;) {
    int timeout = -1;
    if (deadline != kNoDeadline) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return Io::kTimedOut;
      timeout = int(std::min<long long>(left, 1000));
    }
    pollfd p{fd, events, 0};
    const int n = ::poll(&p, 1, timeout);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Io::kClosed;
    if (n > 0) return Io::kOk;
  }
}

Io sendAll(int fd, const char* data, size_t n, Clock::time_point deadline) {
  while (n > 0) {
    if (const Io w = waitFor(fd, POLLOUT, deadline); w != Io::kOk) return w;
    const ssize_t k = ::send(fd, data, n, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (k < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (k <= 0) return Io::kClosed;
    data += k;
    n -= size_t(k);
  }
  return Io::kOk;
}

Io recvAll(int fd, char* data, size_t n, Clock::time_point deadline) {
  while (n > 0) {
    if (const Io w = waitFor(fd, POLLIN, deadline); w != Io::kOk) return w;
    const ssize_t k = ::recv(fd, data, n, MSG_DONTWAIT);
    if (k < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (k <= 0) return Io::kClosed;
    data += k;
    n -= size_t(k);
  }
  return Io::kOk;
}

Io sendMessage(int fd, const std::string& payload, Clock::time_point deadline) {
  const uint64_t n = payload.size();
  const Io head = sendAll(fd, reinterpret_cast<const char*>(&n), sizeof n, deadline);
  return head == Io::kOk ? sendAll(fd, payload.data(), payload.size(), deadline) : head;
}

Io recvMessage(int fd, std::string& payload, Clock::time_point deadline) {
  uint64_t n = 0;
  if (const Io head = recvAll(fd, reinterpret_cast<char*>(&n), sizeof n, deadline);
      head != Io::kOk) {
    return head;
  }
  if (n > kMaxMessageBytes) return Io::kClosed;
  payload.resize(n);
  return recvAll(fd, payload.data(), n, deadline);
}

/// The pixels of a pair travel through memory both processes map (a memfd, the child's fd 3),
/// not the socket: per pixel 3 floats of colour, 1 of depth, then up to 4 of output.
constexpr int kSharedFd = 3;
constexpr size_t kFloatsPerPixel = 3 + 1 + 4;

/// A MAP_SHARED mapping of a memfd, grown on demand.
class SharedPixels {
 public:
  ~SharedPixels() { unmap(); }
  /// Maps at least `bytes` of `fd`, enlarging the file first when `grow` (the parent's side).
  bool reserve(int fd, size_t bytes, bool grow) {
    if (bytes <= size_) return true;
    unmap();
    if (grow && ::ftruncate(fd, off_t(bytes)) != 0) return false;
    void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (p == MAP_FAILED) return false;
    data_ = static_cast<float*>(p);
    size_ = bytes;
    return true;
  }
  float* data() const { return data_; }

 private:
  void unmap() {
    if (data_) ::munmap(data_, size_);
    data_ = nullptr;
    size_ = 0;
  }
  float* data_ = nullptr;
  size_t size_ = 0;
};

std::string endText(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const char* abbrev = sigabbrev_np(WTERMSIG(status));
    return fmt::format("was killed by signal {} ({})", WTERMSIG(status), abbrev ? abbrev : "?");
  }
  return "ended";
}

/// One child process serving the plugin.
struct Host {
  pid_t pid = -1;
  int fd = -1, shm = -1;
  SharedPixels pixels;
  std::unique_ptr<LiveGroup> live;
  bool prepared = false;

  ~Host() {
    if (pid >= 0) kill();
    if (shm >= 0) ::close(shm);
  }
  /// Kills the child's process group and reaps it: its wait status.
  int kill() {
    ::kill(-pid, SIGKILL);
    live.reset();  // after the kill, before the reap (subprocess_warp.h)
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    ::close(fd);
    pid = -1;
    return status;
  }
  /// Ends the child: EOF on its socket makes it destroy the plugin and exit; one that does not
  /// within two seconds is killed.
  void finish() {
    if (pid < 0) return;
    ::shutdown(fd, SHUT_WR);
    const auto deadline = Clock::now() + std::chrono::seconds(2);
    siginfo_t info{};
    while (Clock::now() < deadline) {
      info.si_pid = 0;
      if (::waitid(P_PID, id_t(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid)
        break;
      ::usleep(2000);
    }
    kill();
  }
};

std::unique_ptr<Host> spawnHost(const std::string& exe) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    throw RuntimeFailure(fmt::format("isolated plugin: socketpair: {}", std::strerror(errno)));
  }
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&actions);
  posix_spawnattr_init(&attr);
  const int shm = ::memfd_create("warpcheck-plugin-pixels", MFD_CLOEXEC);
  if (shm < 0) {
    ::close(sv[0]);
    ::close(sv[1]);
    throw RuntimeFailure(fmt::format("isolated plugin: memfd_create: {}", std::strerror(errno)));
  }
  posix_spawn_file_actions_adddup2(&actions, sv[1], 0);  // dup2 clears close-on-exec
  posix_spawn_file_actions_adddup2(&actions, shm, kSharedFd);
  // Its own process group (a hang is killed with everything the plugin started), as for
  // --command programs.
  setOwnGroupDefaultSignals(attr);
  std::string arg0 = exe, arg1 = kPluginHostCommand;
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  auto host = std::make_unique<Host>();
  const int rc = ::posix_spawn(&host->pid, exe.c_str(), &actions, &attr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(sv[1]);
  host->shm = shm;
  if (rc != 0) {
    ::close(sv[0]);
    throw RuntimeFailure(fmt::format("isolated plugin: cannot start {} {}: {}", exe,
                                     kPluginHostCommand, std::strerror(rc)));
  }
  host->fd = sv[0];
  host->live = std::make_unique<LiveGroup>(host->pid);
  return host;
}

class IsolatedPluginWarp : public Warp {
 public:
  explicit IsolatedPluginWarp(IsolatedPluginOptions options) : options_(std::move(options)) {
    if (!(options_.timeoutS > 0) || !std::isfinite(options_.timeoutS)) {
      throw InputError("", "--timeout-s",
                       fmt::format("{} is not a positive number of seconds", options_.timeoutS));
    }
    if (options_.hostExecutable.empty()) {
      std::error_code ec;
      options_.hostExecutable = std::filesystem::read_symlink("/proc/self/exe", ec).string();
      if (ec) throw RuntimeFailure("isolated plugin: cannot find this executable: " + ec.message());
    }
    idle_.push_back(startHost(true));
  }

  ~IsolatedPluginWarp() override {
    for (std::unique_ptr<Host>& h : idle_) h->finish();
  }

  std::string name() const override { return name_; }
  std::string description() const override {
    return description_ + ", each call in an isolated process";
  }
  WarpProduct product() const override { return product_; }

  void prepare(const DatasetIndex& dataset) override {
    Writer w;
    w.put('P').put<uint64_t>(dataset.frames.size());
    for (const DatasetFrame& f : dataset.frames) w.put(f.timeS);
    prepareMessage_ = w.bytes();
  }

  WarpOutput warp(const WarpInput& in) const override {
    std::unique_ptr<Host> host = acquire();
    WarpOutput out;
    const std::string who =
        fmt::format("plugin {} on pair {:06d}-{:06d}", options_.library, in.base, in.target);
    if (!host) {  // a fresh child could not load the plugin
      out.status = WarpStatus::kFailed;
      out.message = fmt::format("{}: a new isolated process could not load the plugin", who);
      return out;
    }
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options_.timeoutS));
    Io io = Io::kOk;
    if (!host->prepared && !prepareMessage_.empty())
      io = sendMessage(host->fd, prepareMessage_, deadline);
    host->prepared = true;
    std::string reply;
    const size_t pixelCount = size_t(in.intrinsics.pixelCount());
    if (!host->pixels.reserve(host->shm, pixelCount * kFloatsPerPixel * sizeof(float), true)) {
      throw RuntimeFailure(fmt::format("isolated plugin: cannot map {} bytes of shared memory: {}",
                                       pixelCount * kFloatsPerPixel * sizeof(float),
                                       std::strerror(errno)));
    }
    float* shared = host->pixels.data();
    std::copy(in.baseRgb.begin(), in.baseRgb.end(), shared);
    std::copy(in.baseDepth.begin(), in.baseDepth.end(), shared + 3 * pixelCount);
    if (io == Io::kOk) io = sendMessage(host->fd, request(in), deadline);
    if (io == Io::kOk) io = recvMessage(host->fd, reply, deadline);
    if (io == Io::kTimedOut) {
      host->kill();
      out.status = WarpStatus::kTimeout;
      out.message = fmt::format(
          "{}: warpcheck_plugin_warp ran longer than --timeout-s {}; its "
          "isolated process was killed with its process group",
          who, options_.timeoutS);
      return out;
    }
    if (io == Io::kClosed) {
      const int status = host->kill();
      out.status = WarpStatus::kFailed;
      out.message = fmt::format(
          "{}: the isolated plugin process {} during "
          "warpcheck_plugin_warp (a new one serves the next pair)",
          who, endText(status));
      return out;
    }
    out = decode(reply, shared + 4 * pixelCount, pixelCount);
    release(std::move(host));
    return out;
  }

 private:
  /// A new child with the plugin loaded; `first` makes a failure the run's InputError (exit 2),
  /// otherwise a null pointer.
  std::unique_ptr<Host> startHost(bool first) {
    std::unique_ptr<Host> host = spawnHost(options_.hostExecutable);
    Writer w;
    w.put('I').text(options_.library).text(options_.config);
    // Starting the executable and loading the plugin get at least a minute: a short per-pair
    // --timeout-s must not fail a slow start on a loaded machine.
    const double loadS = std::max(options_.timeoutS, kMinLoadSeconds);
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(loadS));
    std::string reply;
    Io io = sendMessage(host->fd, w.bytes(), deadline);
    if (io == Io::kOk) io = recvMessage(host->fd, reply, deadline);
    if (io != Io::kOk) {
      const std::string what =
          io == Io::kTimedOut
              ? fmt::format("loading the plugin in its isolated process took longer than {} s",
                            loadS)
              : fmt::format(
                    "the isolated plugin process {} while loading the plugin (dlopen "
                    "or warpcheck_plugin_create)",
                    endText(host->kill()));
      if (io == Io::kTimedOut) host->kill();
      if (!first) return nullptr;
      throw InputError(options_.library, kFlag, what);
    }
    Reader r(reply);
    if (r.get<uint8_t>() == 0) {
      const auto kind = r.get<uint8_t>();
      std::string file = r.text(), where = r.text(), what = r.text();
      host->finish();
      if (!first) return nullptr;
      if (kind == 2) throw InputError(file, where, what);
      throw RuntimeFailure(what);
    }
    const std::string name = r.text(), description = r.text();
    const auto product = r.get<uint8_t>();
    if (first) {
      name_ = name;
      description_ = description;
      product_ = product ? WarpProduct::kImage : WarpProduct::kFlow;
    }
    return host;
  }

  std::unique_ptr<Host> acquire() const {
    {
      const std::lock_guard lock(mutex_);
      if (!idle_.empty()) {
        std::unique_ptr<Host> h = std::move(idle_.back());
        idle_.pop_back();
        return h;
      }
    }
    return const_cast<IsolatedPluginWarp*>(this)->startHost(false);
  }

  void release(std::unique_ptr<Host> host) const {
    const std::lock_guard lock(mutex_);
    idle_.push_back(std::move(host));
  }

  static std::string request(const WarpInput& in) {
    Writer w;
    w.put('W').put<int32_t>(in.pairIndex).put<int32_t>(in.base).put<int32_t>(in.target);
    w.put<int32_t>(in.intrinsics.width).put<int32_t>(in.intrinsics.height);
    w.put(in.intrinsics.fx).put(in.intrinsics.fy).put(in.intrinsics.cx).put(in.intrinsics.cy);
    w.put(in.worldFromBase).put(in.worldFromTarget);
    for (int i = 0; i < 6; ++i) w.put(in.p[i]);
    // The pixels are in shared memory: only whether there is colour.
    w.put<uint8_t>(in.baseRgb.empty() ? 0 : 1);
    return w.bytes();
  }

  /// The reply, with the output's floats read from `shared` (at most 4 per pixel).
  static WarpOutput decode(const std::string& reply, const float* shared, size_t pixelCount) {
    Reader r(reply);
    WarpOutput out;
    out.status = WarpStatus(r.get<int32_t>());
    out.message = r.text();
    out.file = r.text();
    const auto width = r.get<int32_t>(), height = r.get<int32_t>(), channels = r.get<int32_t>();
    const bool image = r.get<uint8_t>() != 0;
    const size_t n = size_t(std::max(width, 0)) * size_t(std::max(height, 0));
    if (n > pixelCount || channels < 0 || channels > 4) {
      throw RuntimeFailure("isolated plugin: an output larger than the shared buffer");
    }
    if (image) {
      out.image = WarpedImage{width, height, channels,
                              std::vector<float>(shared, shared + n * size_t(channels))};
    } else {
      out.flow.width = width;
      out.flow.height = height;
      out.flow.u.assign(shared, shared + n);
      out.flow.v.assign(shared + n, shared + 2 * n);
    }
    return out;
  }

  IsolatedPluginOptions options_;
  std::string name_, description_, prepareMessage_;
  WarpProduct product_ = WarpProduct::kFlow;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Host>> idle_;
};

/// The child's reply to one warp request; the pixels are in `pixels` (fd kSharedFd).
std::string warpReply(const Warp& warp, Reader& r, SharedPixels& pixels) {
  WarpInput in;
  in.pairIndex = r.get<int32_t>();
  in.base = r.get<int32_t>();
  in.target = r.get<int32_t>();
  in.intrinsics.width = r.get<int32_t>();
  in.intrinsics.height = r.get<int32_t>();
  in.intrinsics.fx = r.get<double>();
  in.intrinsics.fy = r.get<double>();
  in.intrinsics.cx = r.get<double>();
  in.intrinsics.cy = r.get<double>();
  in.worldFromBase = r.get<glm::dmat4>();
  in.worldFromTarget = r.get<glm::dmat4>();
  for (int i = 0; i < 6; ++i) in.p[i] = r.get<double>();
  const bool hasRgb = r.get<uint8_t>() != 0;
  const size_t n =
      size_t(std::max(in.intrinsics.width, 0)) * size_t(std::max(in.intrinsics.height, 0));
  if (!pixels.reserve(kSharedFd, n * kFloatsPerPixel * sizeof(float), false)) {
    throw RuntimeFailure("isolated plugin: cannot map the shared pixels");
  }
  float* shared = pixels.data();
  if (hasRgb) in.baseRgb = std::span<const float>(shared, 3 * n);
  in.baseDepth = std::span<const float>(shared + 3 * n, n);
  const WarpOutput out = warp.warp(in);
  float* output = shared + 4 * n;
  Writer w;
  w.put<int32_t>(int32_t(out.status)).text(out.message).text(out.file);
  if (warp.product() == WarpProduct::kImage) {
    w.put<int32_t>(out.image.width).put<int32_t>(out.image.height).put<int32_t>(out.image.channels);
    w.put<uint8_t>(1);
    std::copy(out.image.pixels.begin(), out.image.pixels.end(), output);
  } else {
    w.put<int32_t>(out.flow.width).put<int32_t>(out.flow.height).put<int32_t>(2);
    w.put<uint8_t>(0);
    std::copy(out.flow.u.begin(), out.flow.u.end(), output);
    std::copy(out.flow.v.begin(), out.flow.v.end(), output + out.flow.u.size());
  }
  return w.bytes();
}

}  // namespace

std::unique_ptr<Warp> makeIsolatedPluginWarp(const IsolatedPluginOptions& options) {
  return std::make_unique<IsolatedPluginWarp>(options);
}

int runPluginHost(int fd) {
  SharedPixels pixels;  // unmapped after the plugin is destroyed
  std::unique_ptr<Warp> warp;
  std::string message;
  while (recvMessage(fd, message, kNoDeadline) == Io::kOk) {
    Reader r(message);
    const char type = r.get<char>();
    if (type == 'I') {
      const std::string library = r.text(), config = r.text();
      Writer w;
      try {
        warp = makePluginWarp(library, config);
        w.put<uint8_t>(1).text(warp->name()).text(warp->description());
        w.put<uint8_t>(warp->product() == WarpProduct::kImage ? 1 : 0);
      } catch (const InputError& e) {
        w.put<uint8_t>(0).put<uint8_t>(2).text(e.file()).text(e.where()).text(e.whatPart());
      } catch (const std::exception& e) {
        w.put<uint8_t>(0).put<uint8_t>(3).text("").text("").text(e.what());
      }
      if (sendMessage(fd, w.bytes(), kNoDeadline) != Io::kOk || !warp) return 2;
    } else if (type == 'P' && warp) {
      DatasetIndex dataset;
      dataset.frames.resize(r.get<uint64_t>());
      for (DatasetFrame& f : dataset.frames) f.timeS = r.get<double>();
      warp->prepare(dataset);
    } else if (type == 'W' && warp) {
      if (sendMessage(fd, warpReply(*warp, r, pixels), kNoDeadline) != Io::kOk) return 3;
    } else {
      return 3;
    }
  }
  warp.reset();  // warpcheck_plugin_destroy, then dlclose
  return 0;
}

}  // namespace warpcheck
