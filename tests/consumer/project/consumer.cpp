// A downstream program built against the *installed* warpcheck package (find_package(warpcheck),
// linking warpcheck::report, which brings validate, flow and raytrace): loads a scene, renders a
// small frame from 60 m above the terrain's centre, writes it as a frame EXR and prints the
// header of table3.csv. Usage: consumer SCENE.json OUT.exr
// Headers are included with their layer prefix, as the package installs them
// (include/warpcheck/<layer>/), so this program's own camera.h could not shadow ours.
#include <cstdio>
#include <exception>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/report/table3_columns.h>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer SCENE.json OUT.exr\n");
    return 2;
  }
  try {
    const warpcheck::Scene scene = warpcheck::Scene::load(argv[1]);
    const double x = 0.5 * scene.heightfield().extentXM();
    const double y = 0.5 * scene.heightfield().extentYM();
    warpcheck::Camera camera;
    camera.intrinsics = warpcheck::Intrinsics::fromHfov(32, 24, 60.0);
    camera.worldFromCamera = warpcheck::poseFromHeadingPitchRoll(
        {x, y, scene.terrainHeight(x, y) + 60.0}, 0.0, -20.0, 0.0);
    const warpcheck::Frame frame = warpcheck::render(scene, camera);

    warpcheck::FrameMetadata meta;
    meta.camera = camera;
    meta.sceneName = scene.name();
    meta.sceneSeed = scene.seed();
    warpcheck::writeFrameExr(argv[2], frame, meta);
    const warpcheck::Frame back = warpcheck::readFrameExr(argv[2]);
    if (back.width != 32 || back.height != 24) {
      std::fprintf(stderr, "consumer: read back %dx%d\n", back.width, back.height);
      return 3;
    }
    std::printf("wrote %s\n", argv[2]);
    std::printf("%s", warpcheck::report::table3Csv({}).c_str());
    return 0;
  } catch (const warpcheck::InputError& e) {
    std::fprintf(stderr, "consumer: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: error: %s\n", e.what());
    return 3;
  }
}
