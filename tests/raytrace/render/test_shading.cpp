// Shading tests: the terrain albedo precomputed per grid vertex equals the direct evaluation
// at the vertex, interpolates continuously across cells and close to the direct evaluation
// between vertices, is identical for any thread count; the fine-detail noise and the sky in
// closed form; the renderer's packet shading equals the per-hit reference bit for bit and its
// shadows equal plain rtcOccluded1 rays (docs/raytrace-notes.md "Shading").
#include <embree3/rtcore.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/scene/forest.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/scene/scene_desc.h>
#include <warpcheck/raytrace/render/shading.h>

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
                size_t(Shader::kFineLatticeSide) * Shader::kFineLatticeSide * sizeof(float) +
                scene.trees().size() * sizeof(TreeLook));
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

// A uniform double in [lo, hi) from a running hash.
double uniform(uint64_t& h, double lo, double hi) {
  h = hashMix(h);
  return lo + (hi - lo) * unitFromHash(h);
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// radiancePacket is radiance() lane by lane, bit for bit: random hits of all three kinds,
// inside and outside the grid (the clamp), at negative coordinates (the lattice wrap), lit and
// unlit, with random lane masks (lanes outside the mask keep whatever they held); for cell
// sizes and detail scales that are powers of two (the packet multiplies by their exact
// inverse) and that are not (it divides).
void expectRadiancePacketEqualsRadiance(double cellM, double detailScaleM) {
  ProceduralTerrainDesc terrain = bumpyTerrain();
  terrain.cellM = cellM;
  const Heightfield hf = makeProceduralHeightfield(terrain);
  ShadingDesc desc;
  desc.detailScaleM = detailScaleM;
  const Shader shader(desc, kSeed, hf);
  SCOPED_TRACE(testing::Message() << "cell " << cellM << " m, detail scale " << detailScaleM);
  constexpr int kLanes = HitPacket::kLanes;
  uint64_t h = 3;
  int checked = 0;
  for (int packet = 0; packet < 500; ++packet) {
    HitPacket hits;
    SurfacePoint points[kLanes];
    bool lit[kLanes];
    h = hashMix(h);
    hits.lanes = packet == 0 ? 0xFFFFu : uint32_t(h & 0xFFFFu);
    for (int k = 0; k < kLanes; ++k) {
      SurfacePoint& p = points[k];
      p.position = {uniform(h, -30.0, 230.0), uniform(h, -30.0, 180.0), uniform(h, 0, 50)};
      p.normal = glm::normalize(
          glm::dvec3(uniform(h, -1, 1), uniform(h, -1, 1), uniform(h, -0.3, 1)));
      p.kind = SurfaceKind(int(uniform(h, 0, 3)));
      p.tint = float(uniform(h, -1, 1));
      lit[k] = uniform(h, 0, 1) < 0.5;
      hits.x[k] = p.position.x, hits.y[k] = p.position.y;
      hits.nx[k] = p.normal.x, hits.ny[k] = p.normal.y, hits.nz[k] = p.normal.z;
      hits.kind[k] = p.kind;
      hits.tint[k] = p.tint;
      hits.sunVisible[k] = lit[k];
    }
    RgbPacket out;
    for (int k = 0; k < kLanes; ++k) out.r[k] = out.g[k] = out.b[k] = -1.0;
    shader.radiancePacket(hits, out);
    for (int k = 0; k < kLanes; ++k) {
      if (!(hits.lanes >> k & 1u)) {
        ASSERT_EQ(out.r[k], -1.0) << "lane outside the mask was written";
        continue;
      }
      const glm::dvec3 expected = shader.radiance(points[k], lit[k]);
      ASSERT_TRUE(sameBits(out.r[k], expected.x) && sameBits(out.g[k], expected.y) &&
                  sameBits(out.b[k], expected.z))
          << "packet " << packet << " lane " << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 3000);
}

TEST(Shading, RadiancePacketEqualsRadianceBitForBit) {
  expectRadiancePacketEqualsRadiance(4.0, 2.0);   // the default scene's: powers of two
  expectRadiancePacketEqualsRadiance(5.0, 3.0);   // neither
  expectRadiancePacketEqualsRadiance(0.5, 0.75);  // a power of two below one, and not
}

// skyPacket is sky() of the float directions lane by lane, bit for bit, above and below the
// horizon and near the sun.
TEST(Shading, SkyPacketEqualsSkyBitForBit) {
  const Heightfield hf = makeProceduralHeightfield(flatTerrain());
  const Shader shader(ShadingDesc{}, kSeed, hf);
  constexpr int kLanes = HitPacket::kLanes;
  const glm::dvec3 sun = shader.sunDirection();
  uint64_t h = 11;
  for (int packet = 0; packet < 300; ++packet) {
    float dx[kLanes], dy[kLanes], dz[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      glm::dvec3 d(uniform(h, -1, 1), uniform(h, -1, 1), uniform(h, -0.5, 1));
      if (k % 4 == 0) d = sun + 0.05 * d;  // inside the glow
      const glm::vec3 scaled(3.7 * d);     // unnormalised, like the renderer's rays
      dx[k] = scaled.x, dy[k] = scaled.y, dz[k] = scaled.z;
    }
    const uint32_t lanes = packet == 0 ? 0xFFFFu : uint32_t(hashMix(h) & 0xFFFFu);
    RgbPacket out;
    shader.skyPacket(lanes, dx, dy, dz, out);
    for (int k = 0; k < kLanes; ++k) {
      if (!(lanes >> k & 1u)) continue;
      const glm::dvec3 expected = shader.sky(glm::dvec3(dx[k], dy[k], dz[k]));
      ASSERT_TRUE(sameBits(out.r[k], expected.x) && sameBits(out.g[k], expected.y) &&
                  sameBits(out.b[k], expected.z))
          << "packet " << packet << " lane " << k;
    }
  }
}

// A 600 m square of bumpy terrain, half covered by forest, sun low enough for long shadows.
SceneDesc forestSceneDesc() {
  const nlohmann::json j = {{"name", "forest"},
                            {"terrain",
                             {{"type", "procedural"},
                              {"seed", 9},
                              {"size_m", {600, 600}},
                              {"cell_m", 4.0},
                              {"amplitude_m", 30.0},
                              {"wavelength_m", 200.0},
                              {"octaves", 3}}},
                            {"forest",
                             {{"coverage", 0.5},
                              {"mask_wavelength_m", 150},
                              {"spacing_m", 10},
                              {"density", 0.8},
                              {"height_m", {8, 20}}}},
                            {"shading", {{"sun_azimuth_deg", 200}, {"sun_elevation_deg", 20}}}};
  return parseSceneDesc(j, "forest.json");
}

// The scene's shader keeps each tree's yaw (cos, sin in float) and tint, in planting order.
TEST(Shading, TreeLooksAreTheTreesYawAndTint) {
  const Scene scene(forestSceneDesc());
  ASSERT_GT(scene.trees().size(), 100u);
  for (size_t k = 0; k < scene.trees().size(); ++k) {
    const TreeInstance& tree = scene.trees()[k];
    const TreeLook& look = scene.shader().treeLook(k);
    ASSERT_EQ(look.cosYaw, float(tree.cosYaw)) << k;
    ASSERT_EQ(look.sinYaw, float(tree.sinYaw)) << k;
    ASSERT_EQ(look.tint, tree.tint) << k;
  }
}

// The renderer's shadows are exact ray-traced shadows: a hit pixel is lit (its colour with
// shadow rays differs from the colour without, which has no sun at all) exactly when it faces
// the sun and a plain rtcOccluded1 ray from the same offset origin towards the sun is free.
TEST(Shading, LitPixelsAreThoseAPlainOccludedRayFindsFree) {
  const Scene scene(forestSceneDesc());
  const glm::dvec3 sun = scene.shader().sunDirection();
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(96, 64, 70.0);
  const double x = 300, y = 420;
  camera.worldFromCamera =
      poseFromHeadingPitchRoll({x, y, scene.terrainHeight(x, y) + 35.0}, 200.0, -30.0, 0.0);
  const Frame shaded = render(scene, camera);
  const Frame unlit = render(scene, camera, {.shadows = false});
  const glm::vec3 origin(camera.position());
  const glm::dmat3 rotation(camera.worldFromCamera);
  const Intrinsics& in = camera.intrinsics;
  int lit = 0, shadowed = 0, facingAway = 0, trees = 0;
  for (int j = 0; j < in.height; ++j) {
    for (int i = 0; i < in.width; ++i) {
      const size_t p = size_t(j) * in.width + i;
      if (std::isinf(shaded.depth[p])) continue;
      trees += scene.isTree(shaded.geomId[p]);
      // The renderer's float ray, hit point and shading normal, rebuilt from the frame.
      const glm::vec3 d(rotation *
                        glm::dvec3((i + 0.5 - in.cx) / in.fx, (j + 0.5 - in.cy) / in.fy, 1.0));
      const glm::dvec3 point = glm::dvec3(origin) + double(shaded.depth[p]) * glm::dvec3(d);
      const glm::dvec3 normal(shaded.normal[3 * p], shaded.normal[3 * p + 1],
                              shaded.normal[3 * p + 2]);
      bool expectLit = false;
      if (glm::dot(normal, sun) > 0) {
        const glm::vec3 o(point + normal * (0.02 + 1e-5 * double(shaded.depth[p])));
        RTCRay ray{};
        ray.org_x = o.x, ray.org_y = o.y, ray.org_z = o.z;
        ray.dir_x = float(sun.x), ray.dir_y = float(sun.y), ray.dir_z = float(sun.z);
        ray.tnear = 0.0f;
        ray.tfar = std::numeric_limits<float>::infinity();
        ray.mask = 0xFFFFFFFFu;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        rtcOccluded1(scene.handle(), &context, &ray);
        expectLit = ray.tfar >= 0.0f;  // Embree sets tfar = -inf when occluded
        (expectLit ? lit : shadowed) += 1;
      } else {
        ++facingAway;
      }
      const bool rendered = std::memcmp(&shaded.rgb[3 * p], &unlit.rgb[3 * p], 3 * sizeof(float));
      ASSERT_EQ(rendered, expectLit) << "pixel " << i << ", " << j;
    }
  }
  // The view holds every case, so the comparison is not vacuous.
  EXPECT_GT(lit, 200);
  EXPECT_GT(shadowed, 200);
  EXPECT_GT(facingAway, 20);
  EXPECT_GT(trees, 200);  // tree normals are turned by the instance's yaw
  RecordProperty("lit", lit);
  RecordProperty("shadowed", shadowed);
}

}  // namespace
}  // namespace warpcheck
