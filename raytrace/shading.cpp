#include <warpcheck/raytrace/shading.h>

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

}  // namespace

Shader::Shader(const ShadingDesc& desc, uint64_t seed, double minHeight, double maxHeight)
    : desc_(desc),
      seed_(hashMix(seed ^ 0xC0104Bull)),
      minHeight_(minHeight),
      heightRange_(std::max(1.0, maxHeight - minHeight)) {
  const double az = desc.sunAzimuthDeg * std::numbers::pi / 180.0;
  const double el = desc.sunElevationDeg * std::numbers::pi / 180.0;
  // Azimuth like heading: 0 = north (+y), 90 = east (+x).
  sun_ = {std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el)};
}

glm::dvec3 Shader::albedo(const SurfacePoint& p) const {
  const double x = p.position.x, y = p.position.y;
  const double s = desc_.detailScaleM;
  // Detail texture: three octaves of value noise from detail_scale_m up to 16x coarser, plus a
  // fine speckle, so every few pixels differ even far away (warps are judged on texture).
  const double coarse = fractalNoise(seed_, x / (16 * s), y / (16 * s), 3, 2.0, 0.5);
  const double fine = valueNoise(seed_ + 7, x / s, y / s);
  const double detail = 1.0 + desc_.detailStrength * (0.8 * coarse + 0.6 * fine);
  if (p.kind == SurfaceKind::Trunk) return kTrunk * detail;
  if (p.kind == SurfaceKind::Foliage) {
    const glm::dvec3 tinted = kNeedles * (1.0 + 0.35 * p.tint) +
                              glm::dvec3(0.02, 0.015, 0.0) * double(std::max(0.0f, p.tint));
    return tinted * (1.0 + 0.5 * desc_.detailStrength * fine);
  }
  const double h = (p.position.z - minHeight_) / heightRange_;
  const double slope = std::sqrt(std::max(0.0, 1.0 - p.normal.z * p.normal.z));  // sin(slope)
  // Meadow low, dry grass higher up, soil patches by a mid-frequency mask, rock on steep ground.
  glm::dvec3 a = glm::mix(kMeadow, kDryGrass, smoothstep(0.45, 0.85, h + 0.15 * coarse));
  const double patches = valueNoise(seed_ + 3, x / (40 * s), y / (40 * s));
  a = glm::mix(a, kSoil, 0.6 * smoothstep(0.35, 0.7, patches));
  a = glm::mix(a, kRock, smoothstep(0.45, 0.7, slope + 0.1 * fine));
  return a * detail;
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
  const double glow = std::pow(std::max(0.0, glm::dot(d, sun_)), 64.0);
  return c + vec(desc_.sunRgb) * (0.25 * glow);
}

}  // namespace warpcheck
