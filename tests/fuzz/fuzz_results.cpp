// libFuzzer target: the bytes as a results.json through warpcheck::parseJsonText and
// warpcheck::report::parseResults, the reader of `warpcheck report` (docs/design.md §5, §8).
// Each step returns or throws an InputError; a parsed file must be of the version the reader
// knows, with every per-frame array as long as its sequence's frames. Anything else is a
// finding.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/report/report_results.h>

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  warpcheck::report::ResultsData results;
  try {
    const nlohmann::json json = warpcheck::parseJsonText(text, "fuzz/results.json");
    results = warpcheck::report::parseResults(json, "fuzz/results.json");
  } catch (const warpcheck::InputError&) {
    return 0;  // rejected cleanly
  }
  for (const warpcheck::report::SequenceData& s : results.sequences) {
    for (const auto& [name, values] : s.perFrame) require(values.size() == size_t(s.frames));
  }
  return 0;
}
