#pragma once
namespace CLI {
class App;
}
namespace warpcheck {
/// `warpcheck run EXP.json --out DIR`: runs an experiment file (docs/design.md §4).
void addRunCommand(CLI::App& app);
/// `warpcheck paper [--out DIR]`: the paper's Table 3 reproduction — the main job.
void addPaperCommand(CLI::App& app);
}  // namespace warpcheck
