#include <warpcheck/raytrace/shading.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <warpcheck/raytrace/heightfield.h>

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

}  // namespace

Shader::Shader(const ShadingDesc& desc, uint64_t seed, const Heightfield& terrain)
    : desc_(desc),
      seed_(hashMix(seed ^ 0xC0104Bull)),
      minHeight_(terrain.minHeight()),
      heightRange_(std::max(1.0, double(terrain.maxHeight()) - terrain.minHeight())),
      cols_(terrain.cols()),
      rows_(terrain.rows()),
      cellM_(terrain.cellM()),
      vertexAlbedo_(terrain.vertexCount()),
      fineLattice_(size_t(kFineLatticeSide) * kFineLatticeSide) {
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
  const double fx = std::clamp(x / cellM_, 0.0, double(cols_ - 1));
  const double fy = std::clamp(y / cellM_, 0.0, double(rows_ - 1));
  const int ix = std::min(int(fx), cols_ - 2), iy = std::min(int(fy), rows_ - 2);
  const double u = fx - ix, v = fy - iy;
  const glm::dvec3 a(vertexAlbedo(ix, iy)), b(vertexAlbedo(ix + 1, iy));
  const glm::dvec3 c(vertexAlbedo(ix, iy + 1)), d(vertexAlbedo(ix + 1, iy + 1));
  return glm::mix(glm::mix(a, b, u), glm::mix(c, d, u), v);
}

double Shader::fineNoise(double x, double y) const {
  const double fx = std::floor(x), fy = std::floor(y);
  const double u = fade(x - fx), v = fade(y - fy);
  // The lattice repeats every kFineLatticeSide cells (two's complement wraps negative indices).
  constexpr uint64_t kMask = kFineLatticeSide - 1;
  const uint64_t i0 = uint64_t(int64_t(fx)) & kMask, i1 = (i0 + 1) & kMask;
  const uint64_t j0 = uint64_t(int64_t(fy)) & kMask, j1 = (j0 + 1) & kMask;
  const float* row0 = &fineLattice_[j0 * kFineLatticeSide];
  const float* row1 = &fineLattice_[j1 * kFineLatticeSide];
  const double bottom = row0[i0] + u * (double(row0[i1]) - row0[i0]);
  const double top = row1[i0] + u * (double(row1[i1]) - row1[i0]);
  return bottom + v * (top - bottom);
}

double Shader::fineDetail(double x, double y) const {
  const double s = desc_.detailScaleM;
  return 1.0 + 0.6 * desc_.detailStrength * fineNoise(x / s, y / s);
}

glm::dvec3 Shader::albedo(const SurfacePoint& p) const {
  const double x = p.position.x, y = p.position.y;
  if (p.kind == SurfaceKind::Terrain) return interpolatedBaseAlbedo(x, y) * fineDetail(x, y);
  if (p.kind == SurfaceKind::Trunk) return kTrunk * fineDetail(x, y);
  const glm::dvec3 tinted = kNeedles * (1.0 + 0.35 * p.tint) +
                            glm::dvec3(0.02, 0.015, 0.0) * double(std::max(0.0f, p.tint));
  return tinted * fineDetail(x, y);
}

glm::dvec3 Shader::radiance(const SurfacePoint& p, bool sunVisible) const {
  const double lambert = std::max(0.0, glm::dot(p.normal, sun_));
  const glm::dvec3 light = vec(desc_.sunRgb) * (sunVisible ? lambert : 0.0) +
                           vec(desc_.ambientRgb) * (0.5 * (1.0 + p.normal.z));
  return albedo(p) * light;
}

glm::dvec3 Shader::sky(const glm::dvec3& direction) const {
  const glm::dvec3 d = glm::normalize(direction);
  const double up = std::clamp(d.z, 0.0, 1.0);
  glm::dvec3 c = glm::mix(vec(desc_.skyHorizonRgb), vec(desc_.skyZenithRgb), std::sqrt(up));
  // Sun glow cos^64 by six squarings (std::pow costs more than the rest of the sky).
  double glow = std::max(0.0, glm::dot(d, sun_));
  for (int i = 0; i < 6; ++i) glow *= glow;
  return c + vec(desc_.sunRgb) * (0.25 * glow);
}

}  // namespace warpcheck
