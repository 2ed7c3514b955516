// Shading tests: the terrain albedo precomputed per grid vertex equals the direct evaluation
// at the vertex, interpolates continuously across cells and close to the direct evaluation
// between vertices, is identical for any thread count; the fine-detail noise and the sky in
// closed form (docs/raytrace-notes.md "Shading").
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <warpcheck/raytrace/heightfield.h>
#include <warpcheck/raytrace/scene.h>
#include <warpcheck/raytrace/scene_desc.h>
#include <warpcheck/raytrace/shading.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

namespace warpcheck {
namespace {

// The vertex albedo is stored in float: one float rounding of values below 1.
constexpr double kFloatTol = 1e-7;

// 5 m cells, 40 m of relief over 60 m features: steep enough for rock, high and low enough for
// the whole meadow-to-dry-grass range.
ProceduralTerrainDesc bumpyTerrain() {
  ProceduralTerrainDesc d;
  d.seed = 5;
  d.sizeXM = 200;
  d.sizeYM = 150;
  d.cellM = 5.0;
  d.amplitudeM = 40.0;
  d.wavelengthM = 60.0;
  d.octaves = 3;
  return d;
}

// Flat ground at the default scene's 4 m cells: only the noise varies.
ProceduralTerrainDesc flatTerrain() {
  ProceduralTerrainDesc d;
  d.sizeXM = 400;
  d.sizeYM = 400;
  d.cellM = 4.0;
  d.amplitudeM = 0.0;
  d.baseHeightM = 100.0;
  d.wavelengthM = 100.0;
  d.octaves = 1;
  return d;
}

constexpr uint64_t kSeed = 17;

// The upward vertex normal by central differences (one-sided on the border), written out
// independently of the shader's.
glm::dvec3 centralDifferenceNormal(const Heightfield& hf, int ix, int iy) {
  const int x0 = std::max(ix - 1, 0), x1 = std::min(ix + 1, hf.cols() - 1);
  const int y0 = std::max(iy - 1, 0), y1 = std::min(iy + 1, hf.rows() - 1);
  const double gx = (double(hf.at(x1, iy)) - double(hf.at(x0, iy))) / ((x1 - x0) * hf.cellM());
  const double gy = (double(hf.at(ix, y1)) - double(hf.at(ix, y0))) / ((y1 - y0) * hf.cellM());
  return glm::normalize(glm::dvec3(-gx, -gy, 1.0));
}

double maxAbsDifference(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = glm::abs(a - b);
  return std::max({d.x, d.y, d.z});
}

TEST(Shading, VertexAlbedoIsTheDirectEvaluationAtTheVertex) {
  const Heightfield hf = makeProceduralHeightfield(bumpyTerrain());
  const Shader shader(ShadingDesc{}, kSeed, hf);
  double minGreenShare = 1, maxGreenShare = 0;
  for (int iy = 0; iy < hf.rows(); ++iy) {
    for (int ix = 0; ix < hf.cols(); ++ix) {
      const double x = ix * hf.cellM(), y = iy * hf.cellM();
      const glm::dvec3 direct =
          shader.terrainBaseAlbedo(x, y, hf.at(ix, iy), centralDifferenceNormal(hf, ix, iy));
      const glm::dvec3 stored(shader.vertexAlbedo(ix, iy));
      ASSERT_LE(maxAbsDifference(stored, direct), kFloatTol) << ix << ", " << iy;
      // At a vertex the interpolation returns the stored value itself.
      ASSERT_EQ(shader.interpolatedBaseAlbedo(x, y), stored) << ix << ", " << iy;
      const double share = direct.y / (direct.x + direct.y + direct.z);
      minGreenShare = std::min(minGreenShare, share);
      maxGreenShare = std::max(maxGreenShare, share);
    }
  }
  // Green meadow (share 0.52) and grey rock or soil (share <= 0.36) both occur: the palette's
  // height and slope terms were sampled, not a constant.
  EXPECT_GT(maxGreenShare, 0.45);
  EXPECT_LT(minGreenShare, 0.40);
}

// Bilinear interpolation is continuous: on both sides of every kind of cell edge (vertical,
// horizontal, through a vertex) the albedo agrees to within its gradient times the step.
TEST(Shading, InterpolatedAlbedoIsContinuousAcrossCellEdges) {
  const Heightfield hf = makeProceduralHeightfield(bumpyTerrain());
  const Shader shader(ShadingDesc{}, kSeed, hf);
  const double cell = hf.cellM(), eps = 1e-7;
  // |d albedo / dx| <= (largest vertex difference = 1) / cell, so the two sides differ by
  // at most 2 eps / cell plus the float rounding of the corners.
  const double tol = 2 * eps / cell + kFloatTol;
  for (int iy = 1; iy + 1 < hf.rows(); iy += 3) {
    for (int ix = 1; ix + 1 < hf.cols(); ix += 3) {
      const double x = ix * cell, y = iy * cell, along = 0.37 * cell;
      EXPECT_LE(maxAbsDifference(shader.interpolatedBaseAlbedo(x - eps, y + along),
                                 shader.interpolatedBaseAlbedo(x + eps, y + along)),
                tol);
      EXPECT_LE(maxAbsDifference(shader.interpolatedBaseAlbedo(x + along, y - eps),
                                 shader.interpolatedBaseAlbedo(x + along, y + eps)),
                tol);
      EXPECT_LE(maxAbsDifference(shader.interpolatedBaseAlbedo(x - eps, y - eps),
                                 shader.interpolatedBaseAlbedo(x + eps, y + eps)),
                tol);
      // The cell centre is the mean of its four corners (bilinear, not the triangle split).
      const glm::dvec3 mean = 0.25 * (glm::dvec3(shader.vertexAlbedo(ix, iy)) +
                                      glm::dvec3(shader.vertexAlbedo(ix + 1, iy)) +
                                      glm::dvec3(shader.vertexAlbedo(ix, iy + 1)) +
                                      glm::dvec3(shader.vertexAlbedo(ix + 1, iy + 1)));
      EXPECT_LE(
          maxAbsDifference(shader.interpolatedBaseAlbedo(x + 0.5 * cell, y + 0.5 * cell), mean),
          1e-12);
    }
  }
}

// Between vertices the interpolation stands in for the direct evaluation: on flat ground at
// the default 4 m cells and 2 m detail scale (coarse octaves of 32, 16 and 8 m) it is within
// a few per cent of it.
TEST(Shading, InterpolatedAlbedoFollowsTheDirectEvaluation) {
  const Heightfield hf = makeProceduralHeightfield(flatTerrain());
  const Shader shader(ShadingDesc{}, kSeed, hf);
  double sumError = 0, sumAlbedo = 0, maxRelError = 0;
  uint64_t h = 1;
  for (int k = 0; k < 4000; ++k) {
    h = hashMix(h);
    const double x = 4.0 + 390.0 * unitFromHash(h);
    h = hashMix(h);
    const double y = 4.0 + 390.0 * unitFromHash(h);
    const glm::dvec3 direct = shader.terrainBaseAlbedo(x, y, 100.0, {0.0, 0.0, 1.0});
    const glm::dvec3 interpolated = shader.interpolatedBaseAlbedo(x, y);
    const double error = glm::length(interpolated - direct), size = glm::length(direct);
    sumError += error;
    sumAlbedo += size;
    maxRelError = std::max(maxRelError, error / size);
  }
  RecordProperty("mean_relative_error", std::to_string(sumError / sumAlbedo));
  RecordProperty("max_relative_error", std::to_string(maxRelError));
  EXPECT_LT(sumError / sumAlbedo, 0.03);
  EXPECT_LT(maxRelError, 0.15);
}

TEST(Shading, PrecomputedAlbedoIsIdenticalForAnyThreadCount) {
  const Heightfield hf = makeProceduralHeightfield(bumpyTerrain());
  auto albedoWith = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const Shader shader(ShadingDesc{}, kSeed, hf);
    std::vector<glm::vec3> values;
    for (int iy = 0; iy < hf.rows(); ++iy)
      for (int ix = 0; ix < hf.cols(); ++ix) values.push_back(shader.vertexAlbedo(ix, iy));
    return values;
  };
  const std::vector<glm::vec3> one = albedoWith(1), two = albedoWith(2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(glm::vec3)));
}

// The scene builds its shader from its own description and seed (what render() shades with).
TEST(Shading, SceneShaderIsBuiltFromTheSceneDescription) {
  const nlohmann::json j = {{"name", "bumpy"},
                            {"terrain",
                             {{"type", "procedural"},
                              {"seed", 5},
                              {"size_m", {200, 150}},
                              {"cell_m", 5.0},
                              {"amplitude_m", 40.0},
                              {"wavelength_m", 60.0},
                              {"octaves", 3}}},
                            {"shading", {{"detail_scale_m", 3.0}}}};
  const SceneDesc desc = parseSceneDesc(j, "bumpy.json");
  const Scene scene(desc);
  const Shader direct(desc.shading, desc.seed(), scene.heightfield());
  const Heightfield& hf = scene.heightfield();
  for (int iy = 0; iy < hf.rows(); ++iy)
    for (int ix = 0; ix < hf.cols(); ++ix)
      ASSERT_EQ(scene.shader().vertexAlbedo(ix, iy), direct.vertexAlbedo(ix, iy));
  EXPECT_EQ(scene.shader().bytes(),
            hf.vertexCount() * sizeof(glm::vec3) +
                size_t(Shader::kFineLatticeSide) * Shader::kFineLatticeSide * sizeof(float));
  EXPECT_GE(scene.shadingSeconds(), 0.0);
}

// The per-hit fine noise: value noise in [-1, 1], continuous across lattice lines (also where
// the table wraps and at negative coordinates), repeating every kFineLatticeSide, not flat.
TEST(Shading, FineNoiseIsContinuousValueNoiseOverARepeatingLattice) {
  const Heightfield hf = makeProceduralHeightfield(bumpyTerrain());
  const Shader shader(ShadingDesc{}, kSeed, hf);
  const double period = Shader::kFineLatticeSide, eps = 1e-9;
  double sum = 0, sumSquares = 0;
  int n = 0;
  for (double x = -3.0; x < 2 * period + 3.0; x += 1.0) {
    for (double y : {-1.0, 0.0, 7.0, period - 1.0, period}) {
      const double along = 0.41;
      EXPECT_NEAR(shader.fineNoise(x - eps, y + along), shader.fineNoise(x + eps, y + along), 1e-6)
          << x << ", " << y;
      EXPECT_NEAR(shader.fineNoise(y + along, x - eps), shader.fineNoise(y + along, x + eps), 1e-6)
          << x << ", " << y;
      const double v = shader.fineNoise(x + 0.5, y + 0.5);
      EXPECT_LE(std::abs(v), 1.0);
      EXPECT_NEAR(v, shader.fineNoise(x + 0.5 + period, y + 0.5), 1e-9);
      sum += v;
      sumSquares += v * v;
      ++n;
    }
  }
  const double variance = sumSquares / n - (sum / n) * (sum / n);
  EXPECT_GT(variance, 0.02);  // cell centres average four uniform values: variance ~ 1/12
}

// The sky in closed form: the horizon-to-zenith gradient by sqrt(elevation sine) plus the sun
// glow 0.25 x sun x cos^64 of the angle to the sun.
TEST(Shading, SkyIsTheGradientPlusTheSunGlow) {
  const Heightfield hf = makeProceduralHeightfield(flatTerrain());
  const ShadingDesc desc;
  const Shader shader(desc, kSeed, hf);
  const glm::dvec3 sun = shader.sunDirection();
  const glm::dvec3 horizon(desc.skyHorizonRgb[0], desc.skyHorizonRgb[1], desc.skyHorizonRgb[2]);
  const glm::dvec3 zenith(desc.skyZenithRgb[0], desc.skyZenithRgb[1], desc.skyZenithRgb[2]);
  const glm::dvec3 sunRgb(desc.sunRgb[0], desc.sunRgb[1], desc.sunRgb[2]);
  for (const double angleDeg : {0.0, 2.0, 5.0, 10.0, 30.0}) {
    // Turn the sun direction down towards the horizon by angleDeg.
    const double a = angleDeg * M_PI / 180.0;
    const glm::dvec3 flat = glm::normalize(glm::dvec3(sun.x, sun.y, 0.0));
    const double elevation = std::asin(sun.z) - a;
    const glm::dvec3 d = std::cos(elevation) * flat + glm::dvec3(0, 0, std::sin(elevation));
    const glm::dvec3 expected = glm::mix(horizon, zenith, std::sqrt(std::max(0.0, d.z))) +
                                sunRgb * (0.25 * std::pow(std::cos(a), 64.0));
    EXPECT_LE(maxAbsDifference(shader.sky(3.0 * d), expected), 1e-12) << angleDeg;
  }
}

// Radiance is Lambertian and depends on the surface point only (no view direction):
// albedo x (sun x max(0, n.l) x lit + ambient x (1 + n_z) / 2).
TEST(Shading, RadianceIsLambertian) {
  const Heightfield hf = makeProceduralHeightfield(bumpyTerrain());
  const ShadingDesc desc;
  const Shader shader(desc, kSeed, hf);
  const glm::dvec3 sunRgb(desc.sunRgb[0], desc.sunRgb[1], desc.sunRgb[2]);
  const glm::dvec3 ambient(desc.ambientRgb[0], desc.ambientRgb[1], desc.ambientRgb[2]);
  for (const SurfaceKind kind : {SurfaceKind::Terrain, SurfaceKind::Trunk, SurfaceKind::Foliage}) {
    SurfacePoint p;
    p.position = {61.3, 42.7, 0.0};
    p.normal = glm::normalize(glm::dvec3(0.3, -0.2, 0.9));
    p.kind = kind;
    p.tint = 0.5f;
    const glm::dvec3 a = shader.albedo(p);
    const double lambert = std::max(0.0, glm::dot(p.normal, shader.sunDirection()));
    const glm::dvec3 shadowed = a * ambient * (0.5 * (1.0 + p.normal.z));
    EXPECT_LE(maxAbsDifference(shader.radiance(p, false), shadowed), 1e-12);
    EXPECT_LE(maxAbsDifference(shader.radiance(p, true), shadowed + a * sunRgb * lambert), 1e-12);
  }
  SurfacePoint ground;
  ground.position = {61.3, 42.7, 0.0};
  EXPECT_LE(maxAbsDifference(shader.albedo(ground), shader.interpolatedBaseAlbedo(61.3, 42.7) *
                                                        shader.fineDetail(61.3, 42.7)),
            1e-15);
}

}  // namespace
}  // namespace warpcheck
