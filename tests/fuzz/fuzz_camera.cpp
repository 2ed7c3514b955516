// libFuzzer target: the bytes as a camera file through warpcheck::parseJsonText and
// warpcheck::parseCamera (docs/design.md §8). Each step returns or throws an InputError; a
// parsed camera must keep the contract the renderer relies on: image size within the caps,
// a finite focal length whose horizontal field of view is within (0°, kMaxHfovDeg], and a
// rigid pose whose position is within kMaxCoordinateM. Anything else is a finding.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  warpcheck::Camera camera;
  try {
    const nlohmann::json json = warpcheck::parseJsonText(text, "fuzz.json");
    warpcheck::JsonObject object(json, "fuzz.json");
    camera = warpcheck::parseCamera(object);
  } catch (const warpcheck::InputError&) {
    return 0;  // rejected cleanly
  }
  const warpcheck::Intrinsics& in = camera.intrinsics;
  require(warpcheck::imageSizeWithinCaps(in.width, in.height));
  require(std::isfinite(in.fx) && in.fx >= warpcheck::minFocalPx(in.width));
  require(in.cx >= 0 && in.cx <= in.width && in.cy >= 0 && in.cy <= in.height);
  require(!warpcheck::positionProblem(camera.position()));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) require(std::isfinite(camera.worldFromCamera[c][r]));
  return 0;
}
