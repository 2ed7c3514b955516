#include <warpcheck/validate/experiment/phase_profile.h>

#include <fmt/format.h>

#include <algorithm>

namespace warpcheck {

void PhaseProfile::add(std::string_view phase, double seconds) {
  auto it = std::find_if(phases_.begin(), phases_.end(),
                         [&](const PhaseTime& p) { return p.name == phase; });
  if (it == phases_.end()) it = phases_.insert(phases_.end(), PhaseTime{std::string(phase), 0, 0});
  it->seconds += seconds;
  ++it->calls;
}

void PhaseProfile::merge(const PhaseProfile& other) {
  for (const PhaseTime& p : other.phases()) {
    add(p.name, p.seconds);
    // add() counted one call; the other profile's calls are the ones to keep.
    auto it = std::find_if(phases_.begin(), phases_.end(),
                           [&](const PhaseTime& q) { return q.name == p.name; });
    it->calls += p.calls - 1;
  }
}

double PhaseProfile::totalSeconds() const {
  double sum = 0;
  for (const PhaseTime& p : phases_) sum += p.seconds;
  return sum;
}

std::string phaseTable(const PhaseProfile& profile, double wallSeconds) {
  const auto share = [&](double s) { return wallSeconds > 0 ? 100.0 * s / wallSeconds : 0.0; };
  std::string out = fmt::format("{:<24} {:>9} {:>7} {:>8}\n", "phase", "seconds", "share", "calls");
  for (const PhaseTime& p : profile.phases())
    out += fmt::format("{:<24} {:>9.3f} {:>6.1f}% {:>8}\n", p.name, p.seconds, share(p.seconds),
                       p.calls);
  const double rest = wallSeconds - profile.totalSeconds();
  out += fmt::format("{:<24} {:>9.3f} {:>6.1f}%\n", "(not in a phase)", rest, share(rest));
  out += fmt::format("{:<24} {:>9.3f} {:>6.1f}%\n", "wall", wallSeconds, 100.0);
  return out;
}

}  // namespace warpcheck
