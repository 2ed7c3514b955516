#pragma once
/// Shards of a sweep (docs/sweeps.md): shard i of N (i = 1 … N) holds the jobs whose grid-order
/// index j has j mod N = i − 1. Deterministic, disjoint, and the N shards together are the whole
/// sweep; round robin spreads every axis over the shards so their run times are alike.
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace warpcheck {

/// Largest shard count (a Slurm array is capped far below; this catches typos).
inline constexpr int kMaxShards = 1000000;

struct Shard {
  int index = 1, count = 1;  ///< i and N of "i/N"
  bool whole() const { return count == 1; }
};

/// Parses "i/N" (1 ≤ i ≤ N ≤ kMaxShards). InputError naming `where` (e.g. "--shard") otherwise.
Shard parseShard(const std::string& text, const std::string& where = "--shard");

/// Reads environment variables (getenv in production, a map in tests).
using EnvLookup = std::function<std::optional<std::string>(const char* name)>;

/// The shard of a Slurm array task: i = SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN + 1 of
/// N = SLURM_ARRAY_TASK_COUNT, when all three are set (nothing otherwise). A set but malformed
/// variable, or an i outside 1 … N, is an InputError naming the variable.
std::optional<Shard> shardFromSlurm(const EnvLookup& env);

/// The process environment.
std::optional<std::string> processEnv(const char* name);

/// Grid-order indices of the jobs of `shard` among `jobCount` jobs, ascending.
std::vector<size_t> shardJobs(size_t jobCount, Shard shard);

}  // namespace warpcheck
