#pragma once
/// `warpcheck sweep SWEEP.json --out DIR [--shard i/N] [--resume] [--jobs K] [--list]`
/// (docs/sweeps.md): runs a sweep's jobs, one shard of them, or lists them.
namespace CLI {
class App;
}

namespace warpcheck {

/// Registers the `sweep` subcommand on `app`.
void addSweepCommand(CLI::App& app);

}  // namespace warpcheck
