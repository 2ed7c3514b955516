#include "cli_dataset.h"

#include <fmt/format.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"
#include "progress.h"

namespace warpcheck {

namespace {

struct DatasetArgs {
  std::string scene, path, out;
  int refresh = kDefaultDatasetRefresh;
  std::string models = "gt,di,di-incremental,lf,lf-incremental";
  bool flo = false, kitti = false;
};

/// Splits the comma-separated --models value; an empty item ("di,,lf") is a usage error.
std::vector<std::string> splitModels(const std::string& list) {
  std::vector<std::string> models;
  size_t start = 0;
  while (true) {
    const size_t comma = list.find(',', start);
    const std::string item = list.substr(start, comma == std::string::npos ? comma : comma - start);
    if (item.empty()) {
      throw InputError(
          "", "--models",
          fmt::format("'{}' has an empty model name (expected a comma-separated list)", list));
    }
    models.push_back(item);
    if (comma == std::string::npos) return models;
    start = comma + 1;
  }
}

void runDataset(const DatasetArgs& args) {
  // Validate everything before the expensive work (docs/design.md §8): options and the output
  // location first (cheap, nothing created), then the scene (building it takes seconds) and
  // the path (its altitudes above ground need the scene's terrain).
  DatasetOptions options;
  options.refresh = args.refresh;
  options.models = splitModels(args.models);
  options.flo = args.flo;
  options.kitti = args.kitti;
  checkDatasetOptions(options);
  checkDatasetDirectory(args.out);
  const Scene scene = Scene::load(args.scene);
  const CameraPath path = loadCameraPath(args.path, terrainHeightOf(scene));

  ProgressLine progress(fmt::format("dataset [{}]", path.name));
  options.onProgress = [&progress](int done, int total) {
    progress.setTotal(total);
    progress.update(done);
  };
  exportDataset(scene, path, options, args.out, args.scene, args.path);
  progress.finish();
  cli::reportOutput(args.out + "/dataset.json");
}

}  // namespace

void addDatasetCommand(CLI::App& app) {
  auto args = std::make_shared<DatasetArgs>();
  CLI::App* cmd = app.add_subcommand(
      "dataset",
      "Ray trace every frame of a camera path and write a dataset for your own warps: "
      "frames/NNNNNN.exr, flow/BBBBBB-KKKKKK.exr (exact ground truth with visibility mask, "
      "plus each model) and dataset.json (written last)");
  cmd->add_option("scene", args->scene, "Scene JSON file (e.g. scenes/hills.json)")->required();
  cmd->add_option("path", args->path, "Camera path JSON file (e.g. scenes/paths/tz.json)")
      ->required();
  cmd->add_option("--out", args->out, "Output directory (created if missing)")->required();
  cmd->add_option("--refresh", args->refresh,
                  "Open-loop refresh interval N: bases 0, N, 2N, ...; base b is paired with "
                  "frames b+1 .. b+N (the next base included)");
  cmd->add_option("--models", args->models,
                  "Comma-separated models written beside the ground truth: any of gt, di, "
                  "di-incremental, lf, lf-incremental (gt is always written)");
  cmd->add_flag("--flo", args->flo, "Also write the ground-truth flow as Middlebury .flo");
  cmd->add_flag("--kitti", args->kitti,
                "Also write the ground-truth flow as KITTI 16-bit .png (valid = visible pixels)");
  cmd->callback([args] { runDataset(*args); });
}

}  // namespace warpcheck
