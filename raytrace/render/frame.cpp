#include <warpcheck/raytrace/render/frame.h>

namespace warpcheck {

void Frame::allocate(int w, int h, bool withShading) {
  width = w;
  height = h;
  const size_t n = pixelCount();
  depth.assign(n, std::numeric_limits<float>::infinity());
  geomId.assign(n, kNoGeometry);
  object.assign(n, kNoGeometry);
  normal.assign(withShading ? 3 * n : 0, 0.0f);
  rgb.assign(withShading ? 3 * n : 0, 0.0f);
}

void Frame::resize(int w, int h, bool withShading) {
  width = w;
  height = h;
  const size_t n = pixelCount();
  depth.resize(n);
  geomId.resize(n);
  object.resize(n);
  normal.resize(withShading ? 3 * n : 0);
  rgb.resize(withShading ? 3 * n : 0);
}

const char* conventionsText() {
  return "world: right-handed metres, x east, y north, z up; camera: OpenCV x right, y down, "
         "z forward; pose: world_from_camera; pixel centre (i+0.5, j+0.5); depth: camera-space "
         "z, +inf = sky; flow: target - source in pixels at the source pixel, u then v";
}

}  // namespace warpcheck
