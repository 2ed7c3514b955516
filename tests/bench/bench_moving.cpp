// Moving objects (issue 23), measured beside their references in one binary (docs/design.md §7):
//  - BM_MovingObjectsPerFrameUpdate: Scene::setTime with 10 moving cubes over the default hills
//    (the static world is never rebuilt) beside BM_MovingHillsPrimary, a 320x240 depth-only render
//    of the same scene: goal update <= 10 % of the render;
//  - BM_MovingGroundTruthWithVisibility: pairTruth's forward half (flow with moved points and
//    occlusion at the target's time) beside the primary render: goal <= 1.5x.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/object_flow.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

#include "mesh_shapes.h"

namespace warpcheck {
namespace {

const std::string kHills = std::string(WARPCHECK_SOURCE_DIR) + "/scenes/hills.json";

// The camera of bench_render's helicopter: 60 m above (3000, 3000), heading 40, pitch -10.
Camera helicopter(const Scene& scene, int width, int height) {
  Camera camera;
  camera.intrinsics = Intrinsics::fromHfov(width, height, 60.0);
  camera.worldFromCamera = poseFromHeadingPitchRoll(
      {3000.0, 3000.0, scene.terrainHeight(3000.0, 3000.0) + 60.0}, 40.0, -10.0, 0.0);
  return camera;
}

/// The default hills with 10 cubes (4 m) driving in front of the helicopter camera.
const Scene& movingHills() {
  static std::unique_ptr<Scene> scene;
  if (scene) return *scene;
  SceneDesc desc = loadSceneDesc(kHills);
  std::vector<Mesh> meshes;
  const Scene probe(loadSceneDesc(kHills));  // for the ground height under each cube
  for (int k = 0; k < 10; ++k) {
    // Along the view direction (heading 40 deg), 60..240 m ahead.
    const double along = 60.0 + 20.0 * k, h = 40.0 * 3.14159265358979 / 180.0;
    const double x = 3000.0 + along * std::sin(h), y = 3000.0 + along * std::cos(h);
    ObjectDesc o = test::objectDesc("cube" + std::to_string(k),
                                    {x, y, probe.terrainHeight(x, y) + 2.0}, 2.0);
    o.jsonPath = "/objects/" + std::to_string(k);
    o.motion.kind = ObjectMotion::Kind::Velocity;
    o.motion.linearMS = {8.0 * std::cos(k), 8.0 * std::sin(k), 0.0};
    o.motion.angularDegS = {0.0, 0.0, 15.0 * k};
    desc.objects.push_back(o);
    meshes.push_back(test::boxMesh());
  }
  scene = std::make_unique<Scene>(std::move(desc), std::move(meshes));
  return *scene;
}

void BM_MovingHillsPrimary(benchmark::State& state) {
  const Scene& scene = movingHills();
  const Camera camera = helicopter(scene, int(state.range(0)), int(state.range(1)));
  Frame frame;
  for (auto _ : state) {
    renderInto(scene, camera, {.depthOnly = true}, frame);
    benchmark::DoNotOptimize(frame.depth.data());
  }
}

void BM_MovingObjectsPerFrameUpdate(benchmark::State& state) {
  const Scene& scene = movingHills();
  int frame = 0;
  for (auto _ : state) scene.setTime(double(++frame) / 30.0);
  scene.setTime(0.0);
}

void BM_MovingGroundTruthWithVisibility(benchmark::State& state) {
  const Scene& scene = movingHills();
  const Camera base = helicopter(scene, int(state.range(0)), int(state.range(1)));
  Camera target = base;
  target.worldFromCamera[3] += glm::dvec4(0.3, 0.4, 0.0, 0.0);
  scene.setTime(0.0);
  const Frame baseFrame = render(scene, base, {.depthOnly = true});
  const PairObjectMotion motion{scene.objectWorldMotions(0.0, 1.0 / 30.0)};
  scene.setTime(1.0 / 30.0);
  FlowField flow;
  for (auto _ : state) {
    groundTruthFlowWithObjects(base.intrinsics, baseFrame.depth, baseFrame.object,
                               base.worldFromCamera, target.worldFromCamera, motion, flow);
    markOcclusions(scene, base, target, baseFrame.depth, flow, {}, baseFrame.object, &motion);
    benchmark::DoNotOptimize(flow.u.data());
  }
  scene.setTime(0.0);
}

void resolutions(benchmark::internal::Benchmark* b) {
  b->Args({320, 240})->Args({1920, 1080})->UseRealTime()->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_MovingHillsPrimary)->Apply(resolutions);
BENCHMARK(BM_MovingGroundTruthWithVisibility)->Apply(resolutions);
BENCHMARK(BM_MovingObjectsPerFrameUpdate)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace warpcheck

BENCHMARK_MAIN();
