#pragma once
/// A dense flow field stored at the source (base) frame: target − source in pixels, u then v
/// (docs/design.md §2), with the per-pixel class of docs/design.md §5.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace warpcheck {

/// Mask classes of flow EXRs (contract, docs/design.md §5).
enum class PixelClass : uint8_t {
  Visible = 0,
  Occluded = 1,
  OutOfFrame = 2,
  Behind = 3,
  Sky = 4,
};

/// Whether FlowField::allocate also makes the per-pixel mask (ground truth has one, models not).
enum class WithMask : bool { kNo, kYes };

struct FlowField {
  int width = 0, height = 0;
  std::vector<float> u, v;    ///< pixels; NaN where a model or file gives no value
  std::vector<uint8_t> mask;  ///< PixelClass per pixel; empty when unknown

  size_t pixelCount() const { return size_t(width) * size_t(height); }
  /// Sizes u, v (NaN) and, with WithMask::kYes, the mask (all Visible).
  void allocate(int w, int h, WithMask withMask);
};

}  // namespace warpcheck
