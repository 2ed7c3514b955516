#pragma once
/// A one-line progress display for long commands (paper, run, dataset): items done,
/// rate and ETA, redrawn on stderr at most a few times per second — only when stderr is a
/// terminal, so pipes and CI logs stay clean (docs/design.md §6).
#include <chrono>
#include <string>

namespace warpcheck {

class ProgressLine {
 public:
  /// `enabled` defaults to "stderr is a terminal".
  ProgressLine(std::string label, long long total, bool enabled);
  explicit ProgressLine(std::string label, long long total = 0);
  ~ProgressLine();
  void setLabel(std::string label) { label_ = std::move(label); }
  void setTotal(long long total) { total_ = total; }
  /// Marks `done` items complete and redraws when due.
  void update(long long done);
  void finish();
  /// The text drawn for `done` items after `elapsedS` seconds (for tests).
  std::string text(long long done, double elapsedS) const;

 private:
  std::string label_;
  long long total_ = 0;
  bool enabled_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, lastDraw_;
};

/// True when stderr is a terminal.
bool stderrIsTerminal();

}  // namespace warpcheck
