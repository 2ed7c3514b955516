#pragma once
/// `warpcheck report DIR...`: writes DIR/report/ (index.html, summary.md, plots, images, data
/// copies; report.h) for each results directory written by `warpcheck run` or `warpcheck paper`.
namespace CLI {
class App;
}

namespace warpcheck {

/// Registers the `report` subcommand on `app`.
void addReportCommand(CLI::App& app);

}  // namespace warpcheck
