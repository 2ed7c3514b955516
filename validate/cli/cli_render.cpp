#include "cli_render.h"

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <string>

#include "cli_common.h"

namespace warpcheck {

namespace {

struct RenderArgs {
  std::string scene, camera, out, preview;
  bool depthOnly = false;
  bool noShadows = false;
};

void runRender(const RenderArgs& args) {
  // Validate every input before the expensive work (docs/design.md §8): outputs first (cheap),
  // then the camera, then the scene (parsing and building it reads the heightmap).
  cli::checkOutput(args.out, ".exr", "--out");
  if (!args.preview.empty()) {
    cli::checkOutput(args.preview, ".png", "--preview");
    cli::requireDistinctOutputs(args.out, "--out", args.preview, "--preview");
  }
  const Camera camera = loadCamera(args.camera);
  const Scene scene = Scene::load(args.scene);

  RenderOptions options;
  options.depthOnly = args.depthOnly;
  options.shadows = !args.noShadows;
  const Frame frame = render(scene, camera, options);

  FrameMetadata meta;
  meta.camera = camera;
  meta.sceneName = scene.name();
  meta.sceneSeed = scene.seed();
  writeFrameExr(args.out, frame, meta);
  if (!args.preview.empty()) {
    try {
      writePngPreview(args.preview, frame);
    } catch (...) {
      // All or nothing: a failed preview must not leave the EXR of a half-finished command.
      std::error_code ignored;
      std::filesystem::remove(args.out, ignored);
      throw;
    }
  }
  cli::reportOutput(args.out);
  if (!args.preview.empty()) cli::reportOutput(args.preview);
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render",
                                     "Ray trace one frame of a scene to an EXR "
                                     "(R,G,B, Z, N.X/Y/Z, id) and a PNG preview");
  cmd->add_option("scene", args->scene, "Scene JSON file (e.g. scenes/hills.json)")->required();
  cmd->add_option("--camera", args->camera, "Camera JSON file (e.g. scenes/cameras/default.json)")
      ->required();
  cmd->add_option("--out", args->out, "Output frame EXR (.exr)")->required();
  cmd->add_option("--preview", args->preview, "Also write an 8-bit sRGB preview (.png)");
  cmd->add_flag("--depth-only", args->depthOnly,
                "Depth and geometry id only (no shading, normals or shadows); the preview "
                "shows inverse depth");
  cmd->add_flag("--no-shadows", args->noShadows, "Shade without shadow rays");
  cmd->callback([args] { runRender(*args); });
}

}  // namespace warpcheck
