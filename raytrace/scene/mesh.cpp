#include <warpcheck/raytrace/scene/mesh.h>

#include <algorithm>
#include <cmath>

namespace warpcheck {

glm::vec3 MeshTexture::sample(glm::vec2 uv) const {
  // REPEAT wrapping: fract maps every u (negative too) into [0, 1); the clamp catches
  // fract's rounding up to exactly 1 for tiny negative inputs.
  const auto texel = [](float t, int size) {
    const float f = t - std::floor(t);
    return std::clamp(int(f * float(size)), 0, size - 1);
  };
  if (width <= 0 || height <= 0 || !std::isfinite(uv.x) || !std::isfinite(uv.y))
    return glm::vec3(1.0f);
  const size_t k = size_t(texel(uv.y, height)) * size_t(width) + size_t(texel(uv.x, width));
  return {rgb[3 * k], rgb[3 * k + 1], rgb[3 * k + 2]};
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
