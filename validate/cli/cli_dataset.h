#pragma once
/// `warpcheck dataset SCENE PATH --out DIR [--refresh N] [--models LIST] [--flo] [--kitti]`:
/// ray traces every frame of a camera path and writes a dataset directory for users' warps
/// (flow/dataset.h, docs/design.md §5, docs/dataset-notes.md).
namespace CLI {
class App;
}

namespace warpcheck {

/// Registers the `dataset` subcommand on `app`.
void addDatasetCommand(CLI::App& app);

}  // namespace warpcheck
