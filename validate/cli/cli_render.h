#pragma once
/// `warpcheck render SCENE --camera CAM.json --out F.exr [--preview F.png] [--depth-only]`:
/// ray traces one frame of a scene and writes the frame EXR (exr_io.h) and optionally an 8-bit
/// PNG preview.
namespace CLI {
class App;
}

namespace warpcheck {

/// Registers the `render` subcommand on `app`.
void addRenderCommand(CLI::App& app);

}  // namespace warpcheck
