#pragma once
/// Wall-clock seconds per named phase of a run, for `--profile` (docs/performance.md): where a
/// run's time goes, so a user sees what a sweep job pays for. Phases are timed on the thread that
/// runs the sequence (the work inside a phase may be parallel); an unnamed remainder is what the
/// phases leave of the wall time.
#include <chrono>
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck {

struct PhaseTime {
  std::string name;
  double seconds = 0;
  long long calls = 0;
};

/// Seconds accumulated per phase name, in the order each phase first ran. Not thread-safe: one
/// profile per thread that runs phases.
class PhaseProfile {
 public:
  void add(std::string_view phase, double seconds);
  /// Adds every phase of `other` to this profile.
  void merge(const PhaseProfile& other);
  const std::vector<PhaseTime>& phases() const { return phases_; }
  double totalSeconds() const;

 private:
  std::vector<PhaseTime> phases_;
};

/// Times its own lifetime into `profile` under `phase`; does nothing when `profile` is null.
class ScopedPhase {
 public:
  ScopedPhase(PhaseProfile* profile, std::string_view phase)
      : profile_(profile), phase_(phase), start_(std::chrono::steady_clock::now()) {}
  ~ScopedPhase() {
    if (profile_)
      profile_->add(phase_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
                                .count());
  }
  ScopedPhase(const ScopedPhase&) = delete;
  ScopedPhase& operator=(const ScopedPhase&) = delete;

 private:
  PhaseProfile* profile_;
  std::string_view phase_;
  std::chrono::steady_clock::time_point start_;
};

/// The breakdown as text: one line per phase (seconds, share of `wallSeconds`, calls), then the
/// part of the wall time no phase covers.
std::string phaseTable(const PhaseProfile& profile, double wallSeconds);

}  // namespace warpcheck
