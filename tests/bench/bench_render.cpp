// Ray tracing benchmarks (docs/design.md §7), not run by ctest:
//  - depth-only and full render() of scenes/hills.json at 320x240 and 1920x1080, in rays/s,
//    beside a bare Embree rtcIntersect16 loop over the same committed scene with the same
//    camera, packets and TBB tiling that writes nothing but depth (goal: depth-only >= 0.9x);
//  - the terrain geometry choice: grid vs triangles vs quads on the hills terrain alone —
//    build seconds, Embree bytes per triangle and depth-only rays/s;
//  - shaded vs depth-only render of the same view in one loop (BM_ShadedVsDepthOnly: the
//    ratio, and the split into shading and shadow rays);
//  - scene build time (Embree, generation, shading's vertex albedo) and peak RSS (getrusage
//    ru_maxrss) as counters;
//  - watertightness: the bare loop and depth-only render without robust mode and
//    exact fallback ("plain"); the exact heightfield traversal's cost per ray over every
//    primary ray of the benchmark view (= per re-traced ray) and over its box misses, and the
//    side test that screens each box miss.
//  - mesh scenes (issue 22): a small town of boxes (a ground slab and 50 houses, each its own
//    object instance, no terrain) rendered depth-only beside the same bare loop, and the
//    build time and Embree bytes of a generated mesh of ~1M triangles (per million).
// Run: build/<dir>/tests/bench/bench_render --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <time.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/scene/heightfield_tracer.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/scene/scene_desc.h>
#include <warpcheck/raytrace/render/shading.h>

#include "mesh_shapes.h"

namespace warpcheck {
namespace {

const std::string kHills = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json";

double peakRssMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // ru_maxrss is in kilobytes on Linux
}

// Scenes are built once per variant and kept for the whole run. "full" is the default scene
// as warpcheck traces it; "full-plain" the same without robust mode and exact fallback.
const Scene& hillsScene(const std::string& variant) {
  static std::map<std::string, std::unique_ptr<Scene>> scenes;
  auto& slot = scenes[variant];
  if (!slot) {
    SceneDesc desc = loadSceneDesc(kHills);
    const bool plain = variant == "full-plain";
    SceneBuildOptions options;
    if (plain) options = {.robust = false, .exactTerrainFallback = false};
    if (variant != "full" && !plain) {
      desc.forest.reset();  // terrain only: bytes and speed of the terrain geometry alone
      desc.terrain.geometry = variant == "triangles" ? TerrainGeometry::Triangles
                              : variant == "quads"   ? TerrainGeometry::Quads
                                                     : TerrainGeometry::Grid;
    }
    slot = std::make_unique<Scene>(std::move(desc), options);
  }
  return *slot;
}

// The benchmark camera: a helicopter 60 m above the ground, pitch -10 degrees, hfov 60.
Camera helicopter(const Scene& scene, int width, int height) {
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(width, height, 60.0);
  const double x = 3000, y = 3000;
  camera.worldFromCamera =
      poseFromHeadingPitchRoll({x, y, scene.terrainHeight(x, y) + 60.0}, 40.0, -10.0, 0.0);
  return camera;
}

// The bare loop: the renderer's packets (4x4, rtcIntersect16, coherent context, every field
// set), tiles (16x16 over a blocked_range2d) and FTZ/DAZ, writing only depth.
void bareIntersect16(const Scene& scene, const Camera& camera, std::vector<float>& depth) {
  constexpr int kTile = 16;
  const Intrinsics& in = camera.intrinsics;
  const glm::dmat3 r(camera.worldFromCamera);
  const glm::vec3 o(camera.position());
  const int width = in.width, height = in.height;
  const float inf = std::numeric_limits<float>::infinity();
  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, (height + kTile - 1) / kTile, 1, 0, (width + kTile - 1) / kTile,
                                1),
      [&](const tbb::blocked_range2d<int>& range) {
        const unsigned csr = _mm_getcsr();
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        for (int ty = range.rows().begin(); ty != range.rows().end(); ++ty) {
          for (int tx = range.cols().begin(); tx != range.cols().end(); ++tx) {
            const int y1 = std::min(ty * kTile + kTile, height);
            const int x1 = std::min(tx * kTile + kTile, width);
            for (int py = ty * kTile; py < y1; py += 4) {
              for (int px = tx * kTile; px < x1; px += 4) {
                alignas(64) RTCRayHit16 rh;
                alignas(64) int valid[16];
                for (int k = 0; k < 16; ++k) {
                  const int i = px + k % 4, j = py + k / 4;
                  valid[k] = (i < width && j < height) ? -1 : 0;
                  const glm::vec3 d(r * glm::dvec3((std::min(i, width - 1) + 0.5 - in.cx) / in.fx,
                                                   (std::min(j, height - 1) + 0.5 - in.cy) / in.fy,
                                                   1.0));
                  rh.ray.org_x[k] = o.x;
                  rh.ray.org_y[k] = o.y;
                  rh.ray.org_z[k] = o.z;
                  rh.ray.tnear[k] = 0.0f;
                  rh.ray.dir_x[k] = d.x;
                  rh.ray.dir_y[k] = d.y;
                  rh.ray.dir_z[k] = d.z;
                  rh.ray.time[k] = 0.0f;
                  rh.ray.tfar[k] = inf;
                  rh.ray.mask[k] = 0xFFFFFFFFu;
                  rh.ray.id[k] = unsigned(k);
                  rh.ray.flags[k] = 0;
                  rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                  rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
                  rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
                }
                rtcIntersect16(valid, scene.handle(), &context, &rh);
                for (int k = 0; k < 16; ++k) {
                  if (valid[k])
                    depth[size_t(py + k / 4) * width + px + k % 4] =
                        rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar[k] : inf;
                }
              }
            }
          }
        }
        _mm_setcsr(csr);
      });
}

void setRayCounters(benchmark::State& state, const Camera& camera) {
  state.SetItemsProcessed(state.iterations() * camera.intrinsics.pixelCount());
  state.counters["peak_rss_MB"] = peakRssMegabytes();
}

void BM_BareIntersect16(benchmark::State& state, const std::string& variant) {
  const Scene& scene = hillsScene(variant);
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  std::vector<float> depth(camera.intrinsics.pixelCount());
  for (auto _ : state) {
    bareIntersect16(scene, camera, depth);
    benchmark::DoNotOptimize(depth.data());
  }
  setRayCounters(state, camera);
}

void BM_RenderDepthOnly(benchmark::State& state, const std::string& variant) {
  const Scene& scene = hillsScene(variant);
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  Frame frame;  // reused, like the bare loop's depth buffer (renderInto)
  renderInto(scene, camera, {.depthOnly = true}, frame);  // untimed: the frame's page faults
  for (auto _ : state) {
    renderInto(scene, camera, {.depthOnly = true}, frame);
    benchmark::DoNotOptimize(frame.depth.data());
  }
  setRayCounters(state, camera);
  state.counters["fallback_traced"] = double(frame.fallback.traced);
  state.counters["fallback_hits"] = double(frame.fallback.hits);
}

// The float primary rays of the benchmark view, as the renderer builds them.
struct FloatRay {
  glm::dvec3 origin, direction;
};
FloatRay primaryRay(const Camera& camera, int i, int j) {
  const glm::dvec3 d = glm::dmat3(camera.worldFromCamera) * camera.directionAt(i + 0.5, j + 0.5);
  return {glm::dvec3(glm::vec3(camera.position())), glm::dvec3(glm::vec3(d))};
}

// Embree's misses in the benchmark view whose ray enters the terrain's box (mostly sky just
// above the horizon; from the plain scene, whose misses differ from robust mode's by a
// handful of rays): the rays the fallback screens with its side test. With `allRays`, every
// primary ray: the traversal's cost on rays that hit, i.e. per re-traced ray.
std::vector<FloatRay> exactTraversalRays(const Scene& scene, const Camera& camera, bool allRays) {
  const Frame embree = render(hillsScene("full-plain"), camera, {.depthOnly = true});
  const HeightfieldTracer& tracer = *scene.exactTerrainFallback();
  std::vector<FloatRay> rays;
  for (int j = 0; j < camera.intrinsics.height; ++j) {
    for (int i = 0; i < camera.intrinsics.width; ++i) {
      const FloatRay r = primaryRay(camera, i, j);
      const bool missed = !std::isfinite(embree.depth[size_t(j) * camera.intrinsics.width + i]);
      if (allRays || (missed && tracer.mayHit(r.origin, r.direction, 0.0, INFINITY)))
        rays.push_back(r);
    }
  }
  return rays;
}

// One thread, one ray at a time: the exact traversal's cost per ray (items = rays); on the
// box misses this is what re-tracing every one of them would cost.
void BM_ExactTraversal(benchmark::State& state, bool allRays) {
  const Scene& scene = hillsScene("full");
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  const std::vector<FloatRay> rays = exactTraversalRays(scene, camera, allRays);
  const HeightfieldTracer& tracer = *scene.exactTerrainFallback();
  size_t hits = 0;
  for (auto _ : state) {
    hits = 0;
    for (const FloatRay& r : rays)
      hits += tracer.intersect(r.origin, r.direction, 0.0, INFINITY).hit();
    benchmark::DoNotOptimize(hits);
  }
  state.SetItemsProcessed(state.iterations() * int64_t(rays.size()));
  state.counters["rays"] = double(rays.size());
  state.counters["hits"] = double(hits);
  state.counters["ns_per_ray"] =
      benchmark::Counter(double(state.iterations()) * double(rays.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The fallback's screening of a miss (HeightfieldTracer::mayChangeSide), per box miss.
void BM_FallbackSideTest(benchmark::State& state) {
  const Scene& scene = hillsScene("full");
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  const std::vector<FloatRay> rays = exactTraversalRays(scene, camera, false);
  const HeightfieldTracer& tracer = *scene.exactTerrainFallback();
  size_t retraced = 0;
  for (auto _ : state) {
    retraced = 0;
    for (const FloatRay& r : rays)
      retraced += tracer.mayChangeSide(r.origin, r.direction, 0.0, INFINITY);
    benchmark::DoNotOptimize(retraced);
  }
  state.counters["rays"] = double(rays.size());
  state.counters["retraced"] = double(retraced);
  state.counters["ns_per_ray"] =
      benchmark::Counter(double(state.iterations()) * double(rays.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Full shading: primary rays plus one shadow ray per lit hit; items = primary rays.
void BM_RenderFull(benchmark::State& state) {
  const Scene& scene = hillsScene("full");
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  Frame frame;
  renderInto(scene, camera, {}, frame);  // untimed: the frame's page faults
  for (auto _ : state) {
    renderInto(scene, camera, {}, frame);
    benchmark::DoNotOptimize(frame.rgb.data());
  }
  setRayCounters(state, camera);
}

// Seconds of CPU time of the calling thread: with one TBB thread the whole render runs on it,
// so this is the render's work, unaffected by other processes sharing the machine.
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Shading's cost against the depth-only render of the same view, measured in one loop so the
// three variants see the same machine load: each iteration renders depth-only, shaded without
// shadow rays and fully shaded (reused frames, like renderInto in the paper run). Arguments:
// width, height, TBB threads (0 = all). Counters: per-variant wall milliseconds (mean over the
// iterations), the ratio full / depth-only (goal <= 2), shading_ms = unshadowed - depth-only,
// shadow_ms = full - unshadowed; with one thread also the same from the thread's CPU time.
void BM_ShadedVsDepthOnly(benchmark::State& state) {
  const Scene& scene = hillsScene("full");
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  const int threads = int(state.range(2));
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  const RenderOptions variants[] = {{.depthOnly = true}, {.shadows = false}, {}};
  Frame frames[3];
  // One untimed render each first: a new frame's page faults (66 MB at 1080p) are no part of
  // a renderer's cost, and a few timed iterations would otherwise carry them.
  for (int v = 0; v < 3; ++v) renderInto(scene, camera, variants[v], frames[v]);
  double wall[3] = {0, 0, 0}, cpu[3] = {0, 0, 0};
  for (auto _ : state) {
    for (int v = 0; v < 3; ++v) {
      const double cpuStart = threadCpuSeconds();
      const auto start = std::chrono::steady_clock::now();
      renderInto(scene, camera, variants[v], frames[v]);
      benchmark::DoNotOptimize(frames[v].depth.data());
      wall[v] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      cpu[v] += threadCpuSeconds() - cpuStart;
    }
  }
  auto report = [&](const std::string& prefix, const double (&seconds)[3]) {
    const double ms = 1e3 / double(state.iterations());
    const double depth = seconds[0] * ms, unshadowed = seconds[1] * ms, full = seconds[2] * ms;
    state.counters[prefix + "depth_ms"] = depth;
    state.counters[prefix + "full_ms"] = full;
    state.counters[prefix + "shading_ms"] = unshadowed - depth;
    state.counters[prefix + "shadow_ms"] = full - unshadowed;
    state.counters[prefix + "full_per_depth"] = full / depth;
  };
  report("", wall);
  if (threads == 1) report("cpu_", cpu);
}

// Builds the default scene from its file (noise, trees, Embree commit) once per iteration.
void BM_SceneBuild(benchmark::State& state) {
  double build = 0, generate = 0, shading = 0, bytes = 0, peakBytes = 0, shaderBytes = 0, trees = 0;
  for (auto _ : state) {
    const Scene scene = Scene::load(kHills);
    build += scene.buildSeconds();
    generate += scene.generateSeconds();
    shading += scene.shadingSeconds();
    shaderBytes = double(scene.shader().bytes());
    bytes = double(scene.embreeBytes());
    peakBytes = double(scene.embreePeakBytes());
    trees = double(scene.trees().size());
  }
  const double n = double(state.iterations());
  state.counters["build_s"] = build / n;
  state.counters["generate_s"] = generate / n;
  state.counters["shading_s"] = shading / n;
  state.counters["shader_MB"] = shaderBytes / 1e6;
  state.counters["embree_MB"] = bytes / 1e6;
  state.counters["embree_peak_MB"] = peakBytes / 1e6;
  state.counters["trees"] = trees;
  state.counters["peak_rss_MB"] = peakRssMegabytes();
}

// The terrain geometry choice: the same hills terrain (no trees) as Embree grids, triangles
// or quads. Depth-only rays/s at 1920x1080; counters: build seconds and bytes per triangle
// (Embree's allocations, BVH included, from the device memory monitor).
void BM_TerrainGeometry(benchmark::State& state, const std::string& variant) {
  const Scene& scene = hillsScene(variant);
  const Camera camera = helicopter(scene, 1920, 1080);
  Frame frame;  // reused, like the bare loop's depth buffer (renderInto)
  for (auto _ : state) {
    renderInto(scene, camera, {.depthOnly = true}, frame);
    benchmark::DoNotOptimize(frame.depth.data());
  }
  setRayCounters(state, camera);
  state.counters["build_s"] = scene.buildSeconds();
  state.counters["bytes_per_tri"] =
      double(scene.embreeBytes()) / double(scene.terrainTriangleCount());
  state.counters["buffer_bytes_per_tri"] =
      double(scene.terrainGeometryBytes()) / double(scene.terrainTriangleCount());
}

// The town: a 400 m x 400 m ground slab (top at z = 0) and 50 houses on a jittered 10 x 5
// grid, 8-20 m wide and 6-40 m tall, every one its own object (an instance of a 12-triangle
// box); no terrain. Deterministic (a fixed linear congruential sequence).
const Scene& townScene() {
  static std::unique_ptr<Scene> scene;
  if (!scene) {
    SceneDesc desc;
    desc.name = "bench-town";
    desc.hasTerrain = false;
    std::vector<Mesh> meshes;
    auto addBox = [&](const std::string& name, glm::dvec3 centre, glm::dvec3 half) {
      ObjectDesc o = test::objectDesc(name, {centre.x, centre.y, centre.z});
      o.jsonPath = "/objects/" + std::to_string(desc.objects.size());
      desc.objects.push_back(o);
      meshes.push_back(test::boxMesh(-glm::vec3(half), glm::vec3(half)));
    };
    addBox("ground", {0.0, 0.0, -0.5}, {200.0, 200.0, 0.5});
    uint32_t lcg = 12345;
    auto next = [&lcg] {
      lcg = lcg * 1664525u + 1013904223u;
      return double(lcg >> 8) / double(1u << 24);
    };
    for (int k = 0; k < 50; ++k) {
      const double x = -150.0 + 32.0 * (k % 10) + 8.0 * next();
      const double y = -100.0 + 45.0 * (k / 10) + 8.0 * next();
      const glm::dvec3 half(4.0 + 6.0 * next(), 4.0 + 6.0 * next(), 3.0 + 17.0 * next());
      addBox("house" + std::to_string(k), {x, y, half.z}, half);
    }
    scene = std::make_unique<Scene>(std::move(desc), std::move(meshes));
  }
  return *scene;
}

// Standing south-west of the town at roof height, looking north-east and slightly down:
// houses, ground and sky in one view.
Camera townCamera(int width, int height) {
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(width, height, 70.0);
  camera.worldFromCamera = poseFromHeadingPitchRoll({-220.0, -190.0, 35.0}, 45.0, -8.0, 0.0);
  return camera;
}

void BM_MeshBareIntersect16(benchmark::State& state) {
  const Scene& scene = townScene();
  const Camera camera = townCamera(int(state.range(0)), int(state.range(1)));
  std::vector<float> depth(camera.intrinsics.pixelCount());
  for (auto _ : state) {
    bareIntersect16(scene, camera, depth);
    benchmark::DoNotOptimize(depth.data());
  }
  setRayCounters(state, camera);
}

void BM_MeshRenderDepthOnly(benchmark::State& state) {
  const Scene& scene = townScene();
  const Camera camera = townCamera(int(state.range(0)), int(state.range(1)));
  Frame frame;
  renderInto(scene, camera, {.depthOnly = true}, frame);  // untimed: the frame's page faults
  size_t objectPixels = 0;
  for (auto _ : state) {
    renderInto(scene, camera, {.depthOnly = true}, frame);
    benchmark::DoNotOptimize(frame.depth.data());
  }
  for (const uint32_t o : frame.object) objectPixels += o != kSkyObject;
  setRayCounters(state, camera);
  state.counters["hit_frac"] = double(objectPixels) / double(frame.pixelCount());
}

// A generated mesh of `side` x `side` x 2 triangles (a bumpy sheet, shared vertices) as one
// object; each iteration builds the scene from it (placeObject's checks, the Embree object
// scene and its instance). Counters per million triangles: build seconds, Embree bytes
// (buffers and BVH, device memory monitor) and the mesh's own bytes in memory.
Mesh sheetMesh(int side) {
  Mesh mesh;
  mesh.file = "sheet (generated)";
  mesh.materials.push_back({"sheet", glm::vec3(0.5f), -1});
  MeshPart& part = mesh.parts.emplace_back();
  part.positions.reserve(size_t(side + 1) * size_t(side + 1));
  for (int j = 0; j <= side; ++j)
    for (int i = 0; i <= side; ++i)
      part.positions.push_back({float(i), float(j), float(std::sin(0.05 * i) * std::cos(0.07 * j))});
  part.triangles.reserve(2 * size_t(side) * size_t(side));
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      const unsigned v0 = unsigned(j * (side + 1) + i), v1 = v0 + 1;
      const unsigned v3 = v0 + unsigned(side + 1), v2 = v3 + 1;
      part.triangles.push_back({v0, v1, v2});
      part.triangles.push_back({v0, v2, v3});
    }
  }
  return mesh;
}

void BM_MeshBuildPerMillionTriangles(benchmark::State& state) {
  const Mesh mesh = sheetMesh(int(state.range(0)));
  SceneDesc desc;
  desc.name = "bench-sheet";
  desc.hasTerrain = false;
  ObjectDesc o = test::objectDesc("sheet", {0.0, 0.0, 0.0});
  o.jsonPath = "/objects/0";
  desc.objects.push_back(o);
  double build = 0, total = 0, bytes = 0, peak = 0;
  for (auto _ : state) {
    std::vector<Mesh> meshes{mesh};  // the copy stands in for the file's decoding
    const auto start = std::chrono::steady_clock::now();
    const Scene scene(desc, std::move(meshes));
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    build += scene.buildSeconds();
    bytes = double(scene.embreeBytes());
    peak = double(scene.embreePeakBytes());
  }
  const double millions = double(mesh.triangleCount()) / 1e6, n = double(state.iterations());
  const double meshBytes = double(mesh.vertexCount() * sizeof(glm::vec3) +
                                  mesh.triangleCount() * sizeof(glm::uvec3));
  state.counters["triangles_M"] = millions;
  state.counters["scene_s_per_Mtri"] = total / n / millions;
  state.counters["embree_build_s_per_Mtri"] = build / n / millions;
  state.counters["embree_MB_per_Mtri"] = bytes / 1e6 / millions;
  state.counters["embree_peak_MB_per_Mtri"] = peak / 1e6 / millions;
  state.counters["mesh_MB_per_Mtri"] = meshBytes / 1e6 / millions;
  state.counters["peak_rss_MB"] = peakRssMegabytes();
}

void resolutions(benchmark::internal::Benchmark* b) {
  b->Args({320, 240})->Args({1920, 1080})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK_CAPTURE(BM_BareIntersect16, robust, std::string("full"))->Apply(resolutions);
BENCHMARK_CAPTURE(BM_RenderDepthOnly, watertight, std::string("full"))->Apply(resolutions);
BENCHMARK_CAPTURE(BM_BareIntersect16, plain, std::string("full-plain"))->Apply(resolutions);
BENCHMARK_CAPTURE(BM_RenderDepthOnly, plain, std::string("full-plain"))->Apply(resolutions);
BENCHMARK_CAPTURE(BM_ExactTraversal, box_misses, false)->Args({320, 240})->UseRealTime();
BENCHMARK(BM_FallbackSideTest)->Args({320, 240})->UseRealTime();
BENCHMARK_CAPTURE(BM_ExactTraversal, all_rays, true)->Args({320, 240})->UseRealTime();
BENCHMARK(BM_RenderFull)->Apply(resolutions);
BENCHMARK(BM_ShadedVsDepthOnly)
    ->ArgsProduct({{320}, {240}, {0, 1}})
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MeshBareIntersect16)->Apply(resolutions);
BENCHMARK(BM_MeshRenderDepthOnly)->Apply(resolutions);
BENCHMARK(BM_MeshBuildPerMillionTriangles)
    ->Arg(708)  // 708^2 x 2 = 1.0M triangles
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_SceneBuild)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK_CAPTURE(BM_TerrainGeometry, grid, std::string("grid"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_TerrainGeometry, triangles, std::string("triangles"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_TerrainGeometry, quads, std::string("quads"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace warpcheck

BENCHMARK_MAIN();
