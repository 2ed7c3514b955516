#include <warpcheck/raytrace/scene/forest.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <warpcheck/raytrace/scene/heightfield.h>

namespace warpcheck {

namespace {

// Adds a six-sided open prism of radius r from z0 to z1 (the trunk: its top is hidden inside
// the foliage and its bottom below the ground, so it needs no caps).
void addPrism(PrototypeMesh& m, float r, float z0, float z1, int sides) {
  const auto first = uint32_t(m.vertices.size());
  for (int s = 0; s < sides; ++s) {
    const float a = float(2.0 * std::numbers::pi * s / sides);
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), z0});
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), z1});
  }
  for (int s = 0; s < sides; ++s) {
    const uint32_t a0 = first + 2 * s, a1 = a0 + 1;
    const uint32_t b0 = first + 2 * ((s + 1) % sides), b1 = b0 + 1;
    m.triangles.push_back({a0, b0, b1});
    m.triangles.push_back({a0, b1, a1});
  }
}

// Adds a closed cone (base disc at z0 with radius r, apex at z1): closed because a helicopter
// low over a slope can see under the lowest branches.
void addCone(PrototypeMesh& m, float r, float z0, float z1, int sides) {
  const auto first = uint32_t(m.vertices.size());
  m.vertices.push_back({0, 0, z1});  // apex
  m.vertices.push_back({0, 0, z0});  // base centre
  for (int s = 0; s < sides; ++s) {
    const float a = float(2.0 * std::numbers::pi * s / sides);
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), z0});
  }
  for (int s = 0; s < sides; ++s) {
    const uint32_t a = first + 2 + s, b = first + 2 + (s + 1) % sides;
    m.triangles.push_back({a, b, first});
    m.triangles.push_back({b, a, first + 1});
  }
}

TreePrototype makePrototype(float trunkR, float trunkTop,
                            std::initializer_list<std::array<float, 3>> cones) {
  TreePrototype p;
  addPrism(p.trunk, trunkR, -0.05f, trunkTop, 6);
  for (const auto& c : cones) addCone(p.foliage, c[0], c[1], c[2], 10);
  return p;
}

}  // namespace

const std::vector<TreePrototype>& treePrototypes() {
  // Proportions of a unit-height tree: {radius, base z, apex z} per cone.
  static const std::vector<TreePrototype> prototypes = {
      makePrototype(0.025f, 0.35f, {{0.22f, 0.15f, 0.72f}, {0.15f, 0.45f, 1.0f}}),  // spruce
      makePrototype(0.030f, 0.40f, {{0.17f, 0.22f, 1.0f}}),                         // fir
      makePrototype(0.035f, 0.45f, {{0.30f, 0.32f, 1.0f}}),                         // broad
  };
  return prototypes;
}

double forestMask(const ForestDesc& d, double x, double y) {
  return fractalNoise(hashMix(d.seed ^ 0x5EEDF0E5700ull), x / d.maskWavelengthM,
                      y / d.maskWavelengthM, 3, 2.0, 0.5);
}

namespace {

// The (1 - coverage) quantile of the mask over a fixed 256 x 256 sample of the terrain, so
// `coverage` is the forested fraction of the area.
double maskThreshold(const ForestDesc& d, const Heightfield& t) {
  if (d.coverage <= 0) return std::numeric_limits<double>::infinity();
  if (d.coverage >= 1) return -std::numeric_limits<double>::infinity();
  constexpr int kSamples = 256;
  std::vector<double> values;
  values.reserve(kSamples * kSamples);
  for (int j = 0; j < kSamples; ++j)
    for (int i = 0; i < kSamples; ++i)
      values.push_back(
          forestMask(d, (i + 0.5) / kSamples * t.extentXM(), (j + 0.5) / kSamples * t.extentYM()));
  const auto k =
      size_t(std::clamp((1.0 - d.coverage) * values.size(), 0.0, double(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

}  // namespace

std::vector<TreeInstance> placeTrees(const ForestDesc& d, const Heightfield& t) {
  const double threshold = maskThreshold(d, t);
  const int cellsX = int(t.extentXM() / d.spacingM), cellsY = int(t.extentYM() / d.spacingM);
  if (cellsX < 1 || cellsY < 1 || threshold == std::numeric_limits<double>::infinity()) return {};
  const double maxSlopeCos = std::cos(d.maxSlopeDeg * std::numbers::pi / 180.0);
  const auto prototypeCount = uint32_t(treePrototypes().size());

  // Plant row by row in parallel, then concatenate in row order: the same trees in the same
  // order for any thread count.
  std::vector<std::vector<TreeInstance>> rows(cellsY);
  tbb::parallel_for(0, cellsY, [&](int cy) {
    for (int cx = 0; cx < cellsX; ++cx) {
      uint64_t h = hashMix(d.seed ^ hashMix((uint64_t(cy) << 32) | uint64_t(cx)));
      auto next = [&h] {
        h = hashMix(h);
        return unitFromHash(h);
      };
      const double x = (cx + 0.1 + 0.8 * next()) * d.spacingM;
      const double y = (cy + 0.1 + 0.8 * next()) * d.spacingM;
      const double plant = next(), size = next(), yaw = next(), kind = next(), tint = next();
      if (plant >= d.density || forestMask(d, x, y) <= threshold) continue;
      const glm::dvec3 n = t.normalAt(x, y);
      if (n.z < maxSlopeCos) continue;
      TreeInstance tree;
      tree.heightM = d.minHeightM + (d.maxHeightM - d.minHeightM) * size;
      // Sink the trunk by its radius times the slope (plus 10 cm) so its base never floats.
      const double slopeTan = std::sqrt(std::max(0.0, 1.0 - n.z * n.z)) / n.z;
      tree.base = {x, y, t.heightAt(x, y) - 0.1 - 0.04 * tree.heightM * slopeTan};
      tree.yawRad = 2.0 * std::numbers::pi * yaw;
      tree.cosYaw = std::cos(tree.yawRad);
      tree.sinYaw = std::sin(tree.yawRad);
      tree.prototype = std::min(uint32_t(kind * prototypeCount), prototypeCount - 1);
      tree.tint = float(2.0 * tint - 1.0);
      rows[cy].push_back(tree);
    }
  });
  std::vector<TreeInstance> trees;
  for (auto& row : rows) trees.insert(trees.end(), row.begin(), row.end());
  return trees;
}

glm::dmat4 treeWorldFromObject(const TreeInstance& tree) {
  const double c = tree.cosYaw * tree.heightM, s = tree.sinYaw * tree.heightM;
  glm::dmat4 m(1.0);  // column-major: m[col][row]
  m[0] = {c, s, 0, 0};
  m[1] = {-s, c, 0, 0};
  m[2] = {0, 0, tree.heightM, 0};
  m[3] = glm::dvec4(tree.base, 1.0);
  return m;
}

}  // namespace warpcheck
