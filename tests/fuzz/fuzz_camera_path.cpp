// libFuzzer target: the bytes as JSON text through warpcheck::parseCameraPath (docs/design.md §8).
// Invalid JSON is skipped (nlohmann's parser is not ours); a valid JSON document must either
// parse into a camera path or be rejected with an InputError. Anything else is a finding, and
// so is a parsed path that breaks its own contract: one finite rigid pose per frame, within
// the caps of camera_path.h.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>

#include <warpcheck/flow/camera_path.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

// A smooth, bounded terrain (±50 m) for "altitude_agl_m", finite for every finite x, y.
double terrain(double x, double y) { return 50.0 * std::sin(1e-3 * x) * std::cos(1e-3 * y); }

bool finitePose(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return m[0][3] == 0 && m[1][3] == 0 && m[2][3] == 0 && m[3][3] == 1;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json json =
      nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return 0;
  warpcheck::CameraPath path;
  try {
    path = warpcheck::parseCameraPath(json, "fuzz.json", terrain);
  } catch (const warpcheck::InputError&) {
    return 0;  // rejected cleanly
  }
  require(path.frames >= 1 && path.frames <= warpcheck::kMaxPathFrames);
  require(path.substeps >= 1 && path.substeps <= warpcheck::kMaxPathSubsteps);
  require(path.fps > 0 && path.fps <= 1000);
  require(path.worldFromCamera.size() == size_t(path.frames));
  const warpcheck::Intrinsics& in = path.intrinsics;
  require(in.width >= 1 && in.height >= 1 && in.pixelCount() <= warpcheck::kMaxImagePixels);
  require(std::isfinite(in.fx) && in.fx > 0 && std::isfinite(in.fy) && in.fy > 0);
  for (const glm::dmat4& pose : path.worldFromCamera) require(finitePose(pose));
  return 0;
}
