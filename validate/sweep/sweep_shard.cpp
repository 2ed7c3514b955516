#include <warpcheck/validate/sweep/sweep_shard.h>

#include <fmt/format.h>

#include <charconv>
#include <cstdlib>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

/// A whole decimal integer (no sign, no spaces, no trailing text), or nothing.
std::optional<long long> wholeNumber(const std::string& text) {
  long long v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || v < 0) return std::nullopt;
  return v;
}

long long slurmNumber(const EnvLookup& env, const char* name) {
  const std::string text = *env(name);
  const auto v = wholeNumber(text);
  if (!v || *v > kMaxShards) {
    throw InputError("", name,
                     fmt::format("\"{}\" is not a whole number in [0, {}] (a Slurm array task "
                                 "variable)",
                                 text, kMaxShards));
  }
  return *v;
}

}  // namespace

Shard parseShard(const std::string& text, const std::string& where) {
  const size_t slash = text.find('/');
  const auto i = slash == std::string::npos ? std::nullopt : wholeNumber(text.substr(0, slash));
  const auto n = slash == std::string::npos ? std::nullopt : wholeNumber(text.substr(slash + 1));
  if (!i || !n || *n < 1 || *n > kMaxShards || *i < 1 || *i > *n) {
    throw InputError("", where,
                     fmt::format("\"{}\" is not a shard i/N with 1 <= i <= N <= {} (e.g. 2/4)",
                                 text, kMaxShards));
  }
  return {int(*i), int(*n)};
}

std::optional<Shard> shardFromSlurm(const EnvLookup& env) {
  // All three or none: a partial set (a hand-made environment, a Slurm that does not export
  // MIN) would otherwise run every job in every task.
  constexpr const char* kNames[] = {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN",
                                    "SLURM_ARRAY_TASK_COUNT"};
  int set = 0;
  for (const char* name : kNames) set += env(name) ? 1 : 0;
  if (set == 0) return std::nullopt;
  if (set != 3) {
    for (const char* name : kNames) {
      if (env(name)) continue;
      throw InputError("", name,
                       fmt::format("is not set while {} {}; a Slurm array task sets "
                                   "SLURM_ARRAY_TASK_ID, _MIN and _COUNT (or give --shard i/N)",
                                   set == 1 ? "another of the three is" : "the other two are",
                                   "set"));
    }
  }
  const long long id = slurmNumber(env, "SLURM_ARRAY_TASK_ID");
  const long long min = slurmNumber(env, "SLURM_ARRAY_TASK_MIN");
  const long long count = slurmNumber(env, "SLURM_ARRAY_TASK_COUNT");
  // i = ID − MIN + 1 assumes a contiguous array (--array=1-N or 0-(N-1)); a stepped or sparse
  // array would leave shards out, which the check below catches.
  const long long i = id - min + 1;
  if (count < 1 || i < 1 || i > count) {
    throw InputError("", "SLURM_ARRAY_TASK_ID",
                     fmt::format("task {} of an array starting at {} with {} tasks gives shard "
                                 "{}/{}, outside 1..{} (submit a contiguous --array=1-N)",
                                 id, min, count, i, count, count));
  }
  return Shard{int(i), int(count)};
}

std::optional<std::string> processEnv(const char* name) {
  const char* v = std::getenv(name);
  if (!v) return std::nullopt;
  return std::string(v);
}

std::vector<size_t> shardJobs(size_t jobCount, Shard shard) {
  std::vector<size_t> out;
  for (size_t j = size_t(shard.index - 1); j < jobCount; j += size_t(shard.count)) out.push_back(j);
  return out;
}

}  // namespace warpcheck
