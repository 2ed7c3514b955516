#include <warpcheck/raytrace/io/library_stderr.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace warpcheck {

namespace {

std::mutex& stderrMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

LibraryStderr::LibraryStderr() {
  stderrMutex().lock();
  locked_ = true;
  char name[] = "/tmp/warpcheck-stderr-XXXXXX";
  file_ = ::mkstemp(name);
  if (file_ < 0) return;  // nothing caught: messages go to stderr as before
  ::unlink(name);
  std::fflush(stderr);
  saved_ = ::dup(2);
  if (saved_ < 0 || ::dup2(file_, 2) < 0) {
    if (saved_ >= 0) ::close(saved_);
    saved_ = -1;
  }
}

std::string LibraryStderr::take() {
  std::string text;
  if (saved_ >= 0) {
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
    char buffer[4096];
    ::lseek(file_, 0, SEEK_SET);
    for (ssize_t n; (n = ::read(file_, buffer, sizeof buffer)) > 0 && text.size() < 65536;) {
      text.append(buffer, size_t(n));
    }
  }
  if (file_ >= 0) ::close(file_);
  file_ = -1;
  if (locked_) stderrMutex().unlock();
  locked_ = false;
  return text;
}

LibraryStderr::~LibraryStderr() {
  const std::string text = take();
  if (!text.empty()) {
    std::fwrite(text.data(), 1, text.size(), stderr);
    std::fflush(stderr);
  }
}

std::string withLibraryText(const std::string& message, const std::string& caught) {
  std::string joined;
  size_t start = 0;
  while (start < caught.size()) {
    size_t end = caught.find('\n', start);
    if (end == std::string::npos) end = caught.size();
    std::string line = caught.substr(start, end - start);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    start = end + 1;
    if (line.empty()) continue;
    // "libpng error: X" repeats what OpenImageIO already reported as "X".
    const size_t colon = line.find(": ");
    const std::string core = colon == std::string::npos ? line : line.substr(colon + 2);
    if (message.find(core) != std::string::npos) continue;
    if (!joined.empty()) joined += "; ";
    joined += line;
  }
  return joined.empty() ? message : message + " (" + joined + ")";
}

}  // namespace warpcheck
