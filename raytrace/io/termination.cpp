#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>
#include <warpcheck/raytrace/io/termination.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <iterator>
#include <list>
#include <mutex>
#include <thread>

namespace warpcheck {

namespace {

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

std::atomic<bool> gInstalled{false};
std::atomic<bool> gRequested{false};
std::atomic<void (*)()> gHook{nullptr};
std::atomic<void (*)()> gThreadHook{nullptr};
int gWake[2] = {-1, -1};  ///< the handler writes the signal number; the cleanup thread reads it

/// The registered paths, in order of registration (removed newest first).
std::mutex& registryMutex() {
  static std::mutex m;
  return m;
}
std::list<std::string>& registry() {
  static std::list<std::string> paths;
  return paths;
}

// Async-signal-safe only: an atomic load, the hook (kill), write.
void onSignal(int sig) {
  gRequested.store(true);
  if (void (*hook)() = gHook.load()) hook();
  const unsigned char byte = static_cast<unsigned char>(sig);
  const int saved = errno;
  [[maybe_unused]] const ssize_t n = ::write(gWake[1], &byte, 1);
  errno = saved;
}

void cleanupThread() {
  unsigned char byte = 0;
  for (;;) {
    const ssize_t n = ::read(gWake[0], &byte, 1);
    if (n == 1) break;
    if (n < 0 && errno == EINTR) continue;
    return;  // the pipe is gone: nothing to do
  }
  const int sig = byte;
  {
    // Held to the end: nothing registers or unregisters while the paths go.
    registryMutex().lock();
    // Workers may still be finishing a file or a directory in them: a second pass after they
    // have noticed (terminationRequested) removes what they made meanwhile.
    for (int pass = 0; pass < 2; ++pass) {
      if (pass > 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      for (auto it = registry().rbegin(); it != registry().rend(); ++it) {
        std::error_code ec;
        std::filesystem::remove_all(*it, ec);
      }
    }
  }
  // Programs started between the handler's kill and now: the hook once more.
  if (void (*hook)() = gHook.load()) hook();
  if (void (*hook)() = gThreadHook.load()) hook();
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, sig);
  ::pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
  ::kill(::getpid(), sig);  // ends the process as the signal's default action does
  for (;;) ::pause();
}

}  // namespace

void installTerminationCleanup() {
  if (gInstalled.exchange(true)) return;
  if (::pipe2(gWake, O_CLOEXEC) != 0) return;
  std::thread(cleanupThread).detach();
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  for (const int sig : kSignals) {
    struct sigaction previous {};
    ::sigaction(sig, &action, &previous);
    // `nohup warpcheck …` asked for SIGHUP to be ignored: it stays ignored.
    if (sig == SIGHUP && previous.sa_handler == SIG_IGN) ::sigaction(sig, &previous, nullptr);
  }
}

bool terminationRequested() { return gRequested.load(); }

void setTerminationSignalHook(void (*hook)()) { gHook.store(hook); }

void setTerminationThreadHook(void (*hook)()) { gThreadHook.store(hook); }

RemoveOnTermination::RemoveOnTermination(std::string path) : path_(std::move(path)) {
  const std::lock_guard lock(registryMutex());
  registry().push_back(path_);
}

RemoveOnTermination::~RemoveOnTermination() {
  const std::lock_guard lock(registryMutex());
  auto& paths = registry();
  for (auto it = paths.end(); it != paths.begin();) {
    if (*--it == path_) {
      paths.erase(it);
      return;
    }
  }
}

}  // namespace warpcheck
