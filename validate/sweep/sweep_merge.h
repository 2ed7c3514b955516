#pragma once
/// The merge of a sweep directory (docs/sweeps.md, docs/design.md §5 "Sweeps"): DIR/sweep.csv,
/// one row per job in grid order (the manifest's order), each row the job's own summary.csv
/// row — so the file is the same whatever the shard count and the order the shards finished in.
#include <string>

namespace warpcheck {

/// True when `dir` holds a sweep manifest (DIR/sweep.json).
bool isSweepDirectory(const std::string& dir);

/// The text of DIR/sweep.csv. InputError when the manifest is unreadable or a job is not
/// complete (naming how many are missing and the first one), or a job's summary.csv does not
/// have the expected header.
std::string sweepCsv(const std::string& dir);

/// Writes DIR/sweep.csv atomically (sweepCsv).
void writeSweepCsv(const std::string& dir);

}  // namespace warpcheck
