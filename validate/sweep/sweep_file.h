#pragma once
/// Sweep files (scenes/sweeps/*.json, docs/sweeps.md): axes combined as a full grid plus an
/// optional list of extra combinations; each combination is a job, an experiment run of one
/// camera path with the axis values applied. Strictly validated like every input
/// (docs/design.md §8): unknown keys, wrong types, out-of-range values and jobs whose resolved
/// scene or camera path would not load are InputErrors naming the sweep file and the JSON path.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck {

/// The axes in their fixed order: grid order (the last varies fastest) and sweep.csv's columns.
inline constexpr const char* kSweepAxes[] = {"dof",        "speed",    "refresh", "linearization",
                                             "resolution", "hfov_deg", "fps",     "scene",
                                             "scene_seed", "altitude_agl_m"};
inline constexpr size_t kSweepAxisCount = std::size(kSweepAxes);

/// Most jobs one sweep file may expand to (checked before expanding: bounds memory and time).
inline constexpr long long kMaxSweepJobs = 100000;
/// Most values one axis may list.
inline constexpr size_t kMaxAxisValues = 1000;

/// One job: one combination of axis values, resolved into a complete configuration.
struct SweepJob {
  size_t index = 0;     ///< position in grid order (grid first, then the extra combinations)
  std::string id;       ///< jobId(config)
  std::string where;    ///< JSON path of the combination, e.g. "/axes" or "/extra/2" (messages)
  /// The axis values as printed in sweep.csv, in kSweepAxes order (speed as e.g. "2x",
  /// "150kmh", "3deg_s"; refresh "20" open loop or "closed:0.5").
  std::vector<std::string> axisText;
  nlohmann::json config;  ///< the fully resolved configuration (canonical form: sweepJobConfig)
};

struct SweepSpec {
  std::string file;  ///< the sweep file (for messages)
  std::string name;
  std::string description;
  double thresholdPx = 0.5;  ///< the error budget: "longest interval under the threshold"
  std::vector<SweepJob> jobs;
};

/// Loads and validates a sweep file and expands it into its jobs (grid order, then extras).
/// Every job's resolved scene and camera path is parsed here, before any work.
SweepSpec loadSweep(const std::string& path);

/// The same from parsed JSON; `path` is used in messages and as the base of relative paths.
SweepSpec parseSweep(const nlohmann::json& value, const std::string& path);

/// 64-bit FNV-1a (Fowler, Noll, Vo; offset basis 14695981039346656037, prime 1099511628211)
/// of `bytes`: a fixed, documented hash, so ids are the same on every machine and build.
uint64_t fnv1a64(std::string_view bytes);

/// The stable id of a job: 16 lower-case hex digits of fnv1a64 over the canonical JSON of its
/// resolved configuration (nlohmann's dump: keys sorted, shortest round-trip numbers), a
/// newline and "warpcheck <version>". The same job in two sweep files has the same id.
std::string jobId(const nlohmann::json& config, std::string_view version);

}  // namespace warpcheck
