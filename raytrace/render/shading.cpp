#include <warpcheck/raytrace/render/shading.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <warpcheck/raytrace/scene/forest.h>
#include <warpcheck/raytrace/scene/heightfield.h>

namespace warpcheck {

namespace {

glm::dvec3 vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Terrain palette (linear reflectance).
constexpr glm::dvec3 kMeadow{0.16, 0.26, 0.08};
constexpr glm::dvec3 kDryGrass{0.32, 0.30, 0.14};
constexpr glm::dvec3 kSoil{0.28, 0.20, 0.12};
constexpr glm::dvec3 kRock{0.36, 0.34, 0.32};
constexpr glm::dvec3 kTrunk{0.20, 0.12, 0.07};
constexpr glm::dvec3 kNeedles{0.05, 0.14, 0.05};

// Quintic fade, as in valueNoise (C2-smooth noise).
double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// Upward unit normal at a vertex from central differences of the heights (one-sided on the
// border): smooth across cells, unlike the flat triangle normals, so the rock blend that
// depends on it interpolates without creases.
glm::dvec3 vertexNormal(const Heightfield& hf, int ix, int iy) {
  const int x0 = std::max(ix - 1, 0), x1 = std::min(ix + 1, hf.cols() - 1);
  const int y0 = std::max(iy - 1, 0), y1 = std::min(iy + 1, hf.rows() - 1);
  const double dhdx = (double(hf.at(x1, iy)) - hf.at(x0, iy)) / ((x1 - x0) * hf.cellM());
  const double dhdy = (double(hf.at(ix, y1)) - hf.at(ix, y0)) / ((y1 - y0) * hf.cellM());
  return glm::normalize(glm::dvec3(-dhdx, -dhdy, 1.0));
}

// A point's lattice cell of the fine noise: the four corners' table indices (rows j, columns
// i; the lattice repeats every kFineLatticeSide cells, two's complement wraps negative
// indices) and the faded weights.
struct FineCell {
  uint64_t i0, i1, j0, j1;
  double u, v;
};

FineCell fineCell(double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  constexpr uint64_t kMask = Shader::kFineLatticeSide - 1;
  const uint64_t i0 = uint64_t(int64_t(fx)) & kMask, j0 = uint64_t(int64_t(fy)) & kMask;
  return {i0, (i0 + 1) & kMask, j0, (j0 + 1) & kMask, fade(x - fx), fade(y - fy)};
}

// Bilinear blend of the corners (column 0/1, row 0/1) with the cell's weights.
double blendFine(float c00, float c10, float c01, float c11, double u, double v) {
  const double bottom = c00 + u * (double(c10) - c00);
  const double top = c01 + u * (double(c11) - c01);
  return bottom + v * (top - bottom);
}

// A point's grid cell of the vertex albedo from its coordinates in cells (clamped to the
// grid): the index of its south-west vertex and the weights.
struct AlbedoCell {
  size_t index;
  double u, v;
};

AlbedoCell albedoCell(double xCells, double yCells, int cols, int rows) {
  const double fx = std::clamp(xCells, 0.0, double(cols - 1));
  const double fy = std::clamp(yCells, 0.0, double(rows - 1));
  const int ix = std::min(int(fx), cols - 2), iy = std::min(int(fy), rows - 2);
  return {size_t(iy) * size_t(cols) + size_t(ix), fx - ix, fy - iy};
}

// x / divisor bit for bit, as a product where the divisor is a power of two (the default
// 4 m cells and 2 m detail scale): its inverse is then exact and x * inverse is the same
// exact quotient, rounded once. A division costs several multiplications.
class ExactDivision {
 public:
  explicit ExactDivision(double divisor) : divisor_(divisor) {
    int exponent = 0;
    const bool powerOfTwo = std::frexp(divisor, &exponent) == 0.5;
    if (powerOfTwo && std::isnormal(divisor) && std::isnormal(1.0 / divisor))
      inverse_ = 1.0 / divisor;
  }
  double operator()(double x) const { return inverse_ != 0 ? x * inverse_ : x / divisor_; }

 private:
  double divisor_, inverse_ = 0;
};

glm::dvec3 blendAlbedo(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c,
                       const glm::vec3& d, double u, double v) {
  return glm::mix(glm::mix(glm::dvec3(a), glm::dvec3(b), u),
                  glm::mix(glm::dvec3(c), glm::dvec3(d), u), v);
}

// The albedo of a tree part before the fine detail: brown trunks, needles with the tint.
glm::dvec3 treeBaseAlbedo(SurfaceKind kind, float tint) {
  if (kind == SurfaceKind::Trunk) return kTrunk;
  return kNeedles * (1.0 + 0.35 * tint) + glm::dvec3(0.02, 0.015, 0.0) * double(std::max(0.0f, tint));
}

// The lights and sky colours as vectors, converted once per packet instead of once per lane.
struct Lighting {
  glm::dvec3 sun, sunRgb, ambientRgb, skyHorizonRgb, skyZenithRgb;
};

Lighting lightingOf(const ShadingDesc& desc, const glm::dvec3& sun) {
  return {sun, vec(desc.sunRgb), vec(desc.ambientRgb), vec(desc.skyHorizonRgb),
          vec(desc.skyZenithRgb)};
}

// The light a unit normal receives: sun x max(0, n.l) if the sun is visible, plus the
// ambient sky fill x (1 + n.z) / 2.
glm::dvec3 lightOf(const Lighting& l, const glm::dvec3& normal, bool sunVisible) {
  const double lambert = std::max(0.0, glm::dot(normal, l.sun));
  return l.sunRgb * (sunVisible ? lambert : 0.0) + l.ambientRgb * (0.5 * (1.0 + normal.z));
}

glm::dvec3 skyOf(const Lighting& l, const glm::dvec3& direction) {
  const glm::dvec3 d = glm::normalize(direction);
  const double up = std::clamp(d.z, 0.0, 1.0);
  const glm::dvec3 c = glm::mix(l.skyHorizonRgb, l.skyZenithRgb, std::sqrt(up));
  // Sun glow cos^64 by six squarings (std::pow costs more than the rest of the sky).
  double glow = std::max(0.0, glm::dot(d, l.sun));
  for (int i = 0; i < 6; ++i) glow *= glow;
  return c + l.sunRgb * (0.25 * glow);
}

}  // namespace

Shader::Shader(const ShadingDesc& desc, uint64_t seed, const Heightfield& terrain,
               std::span<const TreeInstance> trees)
    : desc_(desc),
      seed_(hashMix(seed ^ 0xC0104Bull)),
      minHeight_(terrain.minHeight()),
      heightRange_(std::max(1.0, double(terrain.maxHeight()) - terrain.minHeight())),
      cols_(terrain.cols()),
      rows_(terrain.rows()),
      cellM_(terrain.cellM()),
      vertexAlbedo_(terrain.vertexCount()),
      fineLattice_(size_t(kFineLatticeSide) * kFineLatticeSide),
      treeLooks_(trees.size()) {
  for (size_t k = 0; k < trees.size(); ++k)
    treeLooks_[k] = {float(trees[k].cosYaw), float(trees[k].sinYaw), trees[k].tint};
  for (size_t k = 0; k < fineLattice_.size(); ++k)
    fineLattice_[k] = float(2.0 * unitFromHash(hashMix(seed_ + 7 + k)) - 1.0);
  const double az = desc.sunAzimuthDeg * std::numbers::pi / 180.0;
  const double el = desc.sunElevationDeg * std::numbers::pi / 180.0;
  // Azimuth like heading: 0 = north (+y), 90 = east (+x).
  sun_ = {std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el)};
  tbb::parallel_for(0, rows_, [&](int iy) {
    for (int ix = 0; ix < cols_; ++ix) {
      vertexAlbedo_[size_t(iy) * size_t(cols_) + size_t(ix)] = glm::vec3(terrainBaseAlbedo(
          ix * cellM_, iy * cellM_, terrain.at(ix, iy), vertexNormal(terrain, ix, iy)));
    }
  });
}

glm::dvec3 Shader::terrainBaseAlbedo(double x, double y, double z, const glm::dvec3& up) const {
  const double s = desc_.detailScaleM;
  // Three octaves of value noise from 16x the detail scale down to 4x: the coarse part of the
  // detail texture, smooth enough to be sampled at the grid vertices.
  const double coarse = fractalNoise(seed_, x / (16 * s), y / (16 * s), 3, 2.0, 0.5);
  const double h = (z - minHeight_) / heightRange_;
  const double slope = std::sqrt(std::max(0.0, 1.0 - up.z * up.z));  // sin(slope)
  // Meadow low, dry grass higher up, soil patches by a mid-frequency mask, rock on steep ground.
  glm::dvec3 a = glm::mix(kMeadow, kDryGrass, smoothstep(0.45, 0.85, h + 0.15 * coarse));
  const double patches = valueNoise(seed_ + 3, x / (40 * s), y / (40 * s));
  a = glm::mix(a, kSoil, 0.6 * smoothstep(0.35, 0.7, patches));
  a = glm::mix(a, kRock, smoothstep(0.45, 0.7, slope));
  return a * (1.0 + 0.8 * desc_.detailStrength * coarse);
}

glm::dvec3 Shader::interpolatedBaseAlbedo(double x, double y) const {
  const AlbedoCell cell = albedoCell(x / cellM_, y / cellM_, cols_, rows_);
  const glm::vec3* corner = &vertexAlbedo_[cell.index];
  const glm::vec3* above = corner + cols_;
  return blendAlbedo(corner[0], corner[1], above[0], above[1], cell.u, cell.v);
}

double Shader::fineNoise(double x, double y) const {
  const FineCell c = fineCell(x, y);
  const float* row0 = &fineLattice_[c.j0 * kFineLatticeSide];
  const float* row1 = &fineLattice_[c.j1 * kFineLatticeSide];
  return blendFine(row0[c.i0], row0[c.i1], row1[c.i0], row1[c.i1], c.u, c.v);
}

double Shader::fineDetail(double x, double y) const {
  const double s = desc_.detailScaleM;
  return 1.0 + 0.6 * desc_.detailStrength * fineNoise(x / s, y / s);
}

glm::dvec3 Shader::albedo(const SurfacePoint& p) const {
  const double x = p.position.x, y = p.position.y;
  if (p.kind == SurfaceKind::Terrain) return interpolatedBaseAlbedo(x, y) * fineDetail(x, y);
  if (p.kind == SurfaceKind::Mesh) return glm::dvec3(p.meshAlbedo);
  return treeBaseAlbedo(p.kind, p.tint) * fineDetail(x, y);
}

glm::dvec3 Shader::radiance(const SurfacePoint& p, bool sunVisible) const {
  return albedo(p) * lightOf(lightingOf(desc_, sun_), p.normal, sunVisible);
}

glm::dvec3 Shader::sky(const glm::dvec3& direction) const {
  return skyOf(lightingOf(desc_, sun_), direction);
}

void Shader::radiancePacket(const HitPacket& hits, RgbPacket& out) const {
  constexpr int kLanes = HitPacket::kLanes;
  // Pass 1, where each lane reads: its fine-lattice cell and, on the terrain, its grid cell.
  const ExactDivision byDetailScale(desc_.detailScaleM), byCell(cellM_);
  FineCell fineCells[kLanes];
  AlbedoCell albedoCells[kLanes];
  uint32_t terrainLanes = 0;
  for (int k = 0; k < kLanes; ++k) {
    if (!(hits.lanes >> k & 1u)) continue;
    fineCells[k] = fineCell(byDetailScale(hits.x[k]), byDetailScale(hits.y[k]));
    if (hits.kind[k] != SurfaceKind::Terrain) continue;
    albedoCells[k] = albedoCell(byCell(hits.x[k]), byCell(hits.y[k]), cols_, rows_);
    terrainLanes |= 1u << k;
  }
  // Pass 2, the table reads alone: four fine-lattice values per lane and four vertex albedos
  // per terrain lane (a 27 MB table on the default scene, mostly cache misses). A loop with
  // nothing else in it keeps the misses of all 16 lanes in flight together.
  float fine[kLanes][4];
  glm::vec3 base[kLanes][4];
  for (int k = 0; k < kLanes; ++k) {
    if (!(hits.lanes >> k & 1u)) continue;
    const FineCell& c = fineCells[k];
    const float* row0 = &fineLattice_[c.j0 * kFineLatticeSide];
    const float* row1 = &fineLattice_[c.j1 * kFineLatticeSide];
    fine[k][0] = row0[c.i0], fine[k][1] = row0[c.i1], fine[k][2] = row1[c.i0], fine[k][3] = row1[c.i1];
    if (!(terrainLanes >> k & 1u)) continue;
    const glm::vec3* corner = &vertexAlbedo_[albedoCells[k].index];
    const glm::vec3* above = corner + cols_;
    base[k][0] = corner[0], base[k][1] = corner[1], base[k][2] = above[0], base[k][3] = above[1];
  }
  // Pass 3, the arithmetic of albedo() and radiance(), in their order of operations.
  const double detailGain = 0.6 * desc_.detailStrength;
  const Lighting lighting = lightingOf(desc_, sun_);
  for (int k = 0; k < kLanes; ++k) {
    if (!(hits.lanes >> k & 1u)) continue;
    const FineCell& f = fineCells[k];
    const double detail =
        1.0 + detailGain * blendFine(fine[k][0], fine[k][1], fine[k][2], fine[k][3], f.u, f.v);
    const AlbedoCell& a = albedoCells[k];
    const glm::dvec3 albedo =
        hits.kind[k] == SurfaceKind::Mesh
            ? glm::dvec3(hits.albedoR[k], hits.albedoG[k], hits.albedoB[k])
            : (terrainLanes >> k & 1u
                   ? blendAlbedo(base[k][0], base[k][1], base[k][2], base[k][3], a.u, a.v)
                   : treeBaseAlbedo(hits.kind[k], hits.tint[k])) *
                  detail;
    const glm::dvec3 c =
        albedo * lightOf(lighting, glm::dvec3(hits.nx[k], hits.ny[k], hits.nz[k]), hits.sunVisible[k]);
    out.r[k] = c.x, out.g[k] = c.y, out.b[k] = c.z;
  }
}

void Shader::skyPacket(uint32_t lanes, const float* dx, const float* dy, const float* dz,
                       RgbPacket& out) const {
  const Lighting lighting = lightingOf(desc_, sun_);
  for (int k = 0; k < HitPacket::kLanes; ++k) {
    if (!(lanes >> k & 1u)) continue;
    const glm::dvec3 c = skyOf(lighting, glm::dvec3(dx[k], dy[k], dz[k]));
    out.r[k] = c.x, out.g[k] = c.y, out.b[k] = c.z;
  }
}

}  // namespace warpcheck
