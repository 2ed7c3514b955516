// libFuzzer target: the bytes as a dataset.json through warpcheck::parseJsonText and
// warpcheck::parseDatasetIndex (docs/design.md §5, §8). Each step returns or throws an
// InputError; a parsed index must be consistent: one record per frame, indexed in order,
// pairs naming existing frames, and no file name leaving the dataset directory. Anything else
// is a finding.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string_view>

#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

bool staysInside(const std::string& relative) {
  const std::filesystem::path p(relative);
  if (relative.empty() || p.is_absolute()) return false;
  for (const std::filesystem::path& part : p)
    if (part == "..") return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  warpcheck::DatasetIndex index;
  try {
    const nlohmann::json json = warpcheck::parseJsonText(text, "fuzz/dataset.json");
    index = warpcheck::parseDatasetIndex(json, "fuzz/dataset.json", "fuzz");
  } catch (const warpcheck::InputError&) {
    return 0;  // rejected cleanly
  }
  require(index.version == warpcheck::kDatasetVersion);
  require(!index.frames.empty());
  for (size_t k = 0; k < index.frames.size(); ++k) {
    require(index.frames[k].index == int(k));
    require(staysInside(index.frames[k].image));
  }
  for (const warpcheck::DatasetPair& pair : index.pairs) {
    require(pair.base >= 0 && size_t(pair.base) < index.frames.size());
    require(pair.target >= 0 && size_t(pair.target) < index.frames.size());
    require(staysInside(pair.flow));
  }
  return 0;
}
