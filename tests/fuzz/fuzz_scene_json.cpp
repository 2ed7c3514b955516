// libFuzzer target: the bytes as JSON text through warpcheck::parseSceneDesc (docs/design.md §8).
// Invalid JSON is skipped (nlohmann's parser is not ours); a valid JSON document must either
// parse into a scene or be rejected with an InputError. Anything else is a finding.
#include <nlohmann/json.hpp>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json json = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return 0;
  try {
    const warpcheck::SceneDesc scene = warpcheck::parseSceneDesc(json, "fuzz.json");
    (void)scene.seed();
  } catch (const warpcheck::InputError&) {
  }
  return 0;
}
