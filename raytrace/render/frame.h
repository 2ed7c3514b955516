#pragma once
/// Per-pixel output of the renderer (row-major, row 0 at the top, pixel index j*width + i).
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/scene/exact_fallback.h>

namespace warpcheck {

inline constexpr uint32_t kNoGeometry = 0xFFFFFFFFu;  ///< geomId of a sky pixel

struct Frame {
  int width = 0, height = 0;
  std::vector<float> rgb;        ///< linear RGB, 3 per pixel (empty for depth-only renders)
  std::vector<float> depth;      ///< camera-space z of the first hit, metres; +inf for sky
  std::vector<float> normal;     ///< world-space unit normal, 3 per pixel (0 for sky)
  std::vector<uint32_t> geomId;  ///< Embree geometry id of the hit (instance id for trees/objects)
  /// The hit's object (Scene::objectChannel): object index + 1 in scene-file order, 0 for the
  /// terrain and trees, 0xFFFFFFFF for sky. Filled by every render, depth-only ones too.
  std::vector<uint32_t> object;
  /// Engine-style motion vectors (`mv.u`, `mv.v`; docs/formats.md): per pixel the backward
  /// flow to the previous frame, in pixels, u right, v down (where this pixel's surface was
  /// in frame k − 1, minus the pixel centre); NaN in frame 0. Set by dataset export, empty
  /// after a render; the frame EXR carries them when set.
  std::vector<float> mvU, mvV;
  ExactFallbackCounts fallback;  ///< primary rays re-traced by the exact terrain traversal

  size_t pixelCount() const { return size_t(width) * size_t(height); }
  void allocate(int w, int h, bool withShading);
  /// Sizes the buffers without clearing values already there (new elements are zero);
  /// for writers that overwrite every pixel.
  void resize(int w, int h, bool withShading);
};

/// What a frame EXR carries besides its pixels (docs/design.md §5).
struct FrameMetadata {
  Camera camera;
  std::string sceneName;
  uint64_t sceneSeed = 0;
  int frameIndex = -1;
  double timeS = 0;
};

/// The conventions string written into every output's metadata (docs/design.md §2).
const char* conventionsText();

}  // namespace warpcheck
