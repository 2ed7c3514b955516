#include "progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace warpcheck {

bool stderrIsTerminal() { return isatty(STDERR_FILENO) == 1; }

ProgressLine::ProgressLine(std::string label, long long total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      lastDraw_(start_ - std::chrono::seconds(1)) {}

ProgressLine::ProgressLine(std::string label, long long total)
    : ProgressLine(std::move(label), total, stderrIsTerminal()) {}

ProgressLine::~ProgressLine() { finish(); }

std::string ProgressLine::text(long long done, double elapsedS) const {
  const double rate = elapsedS > 0 ? double(done) / elapsedS : 0.0;
  std::string eta = "--";
  if (rate > 0 && total_ > 0) {
    const long long s = (long long)((double(total_ - done)) / rate + 0.5);
    eta = fmt::format("{}:{:02d}", s / 60, s % 60);
  }
  return total_ > 0 ? fmt::format("{} {}/{} ({:.1f}/s, ETA {})", label_, done, total_, rate, eta)
                    : fmt::format("{} {} ({:.1f}/s)", label_, done, rate);
}

void ProgressLine::update(long long done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - lastDraw_ < std::chrono::milliseconds(200) && done != total_) return;
  lastDraw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  fmt::print(stderr, "\r\033[K{}", text(done, elapsed));
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (enabled_ && !finished_) {
    fmt::print(stderr, "\r\033[K");
    std::fflush(stderr);
  }
  finished_ = true;
}

}  // namespace warpcheck
