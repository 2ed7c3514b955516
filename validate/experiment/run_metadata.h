#pragma once
/// Who ran what, where and when: the metadata written beside every result (docs/design.md §2:
/// conventions in every output). Collected by the engine, written by validate/report.
#include <string>
#include <vector>

#include <warpcheck/validate/experiment/phase_profile.h>

namespace warpcheck {

struct RunMetadata {
  std::string warpcheckVersion, gitCommit, machine, date, command;
  double wallSeconds = 0;
  /// Seconds per phase of the run, written to results.json as "profile" when not empty
  /// (`--profile`).
  std::vector<PhaseTime> phases;
};

/// Version, the source tree's git commit (empty outside a checkout), host, UTC date and
/// `command` as given; wallSeconds is left for the caller to fill.
RunMetadata collectRunMetadata(const std::string& command);

}  // namespace warpcheck
