// libFuzzer target: the bytes through warpcheck::parseJsonText, the strict text parser every
// JSON reader uses (docs/design.md §8, docs/input-checks.md). It must return a document or
// throw an InputError; a returned document is nested at most kMaxJsonDepth deep and parses
// back to itself from its dump (so no duplicated key survived). Anything else is a finding.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

int depthOf(const nlohmann::json& value) {
  int deepest = 0;
  if (value.is_structured()) {
    for (const auto& child : value) deepest = std::max(deepest, depthOf(child));
    return deepest + 1;
  }
  return 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  nlohmann::json value;
  try {
    value = warpcheck::parseJsonText(text, "fuzz.json");
  } catch (const warpcheck::InputError&) {
    return 0;  // rejected cleanly
  }
  require(depthOf(value) <= warpcheck::kMaxJsonDepth);
  require(warpcheck::shortDump(value).size() <= 60);
  const std::string again = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  require(warpcheck::parseJsonText(again, "fuzz-again.json") == value);
  return 0;
}
