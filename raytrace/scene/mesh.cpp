#include <warpcheck/raytrace/scene/mesh.h>

#include <algorithm>
#include <cmath>

namespace warpcheck {

namespace {

/// Texel index of coordinate `t` on a side of `n` texels, wrapping (REPEAT): floor(fract(t) · n),
/// clamped to n − 1 (fract(t) · n may round up to n for t just below an integer). A non-finite
/// coordinate gives texel 0.
int wrapTexel(float t, int n) {
  if (!std::isfinite(t)) return 0;
  const double f = double(t) - std::floor(double(t));  // exact for a float t: in [0, 1)
  return std::clamp(int(std::floor(f * double(n))), 0, n - 1);
}

}  // namespace

glm::vec3 MeshTexture::sample(glm::vec2 uv) const {
  if (width < 1 || height < 1 || rgb.size() < size_t(width) * size_t(height) * 3) {
    return glm::vec3(1.0f);  // no texels: the base colour alone
  }
  const size_t i = size_t(wrapTexel(uv.x, width));
  const size_t j = size_t(wrapTexel(uv.y, height));
  const float* texel = &rgb[(j * size_t(width) + i) * 3];
  return {texel[0], texel[1], texel[2]};
}

size_t Mesh::triangleCount() const {
  size_t n = 0;
  for (const MeshPart& part : parts) n += part.triangles.size();
  return n;
}

size_t Mesh::vertexCount() const {
  size_t n = 0;
  for (const MeshPart& part : parts) n += part.positions.size();
  return n;
}

}  // namespace warpcheck
