// libFuzzer target: the bytes as JSON text through warpcheck::parseExperiment (docs/design.md §8).
// Invalid JSON is skipped (nlohmann's parser is not ours); a valid JSON document must either
// parse into an experiment or be rejected with an InputError. Anything else is a finding, and
// so is a parsed experiment outside the ranges the parser enforces. The document is treated
// as a file in scenes/experiments/, so the seeds' "../hills.json" and "../paths/*.json"
// resolve to the shipped files (the parser checks that they exist; nothing is read).
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <string>

#include <warpcheck/validate/experiment/experiment.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

void checkRefresh(const warpcheck::RefreshPolicy& r) {
  require(r.interval >= 1 && r.interval <= 100000);
  require(r.thresholdPx > 0);
  require(r.sampleStridePx >= 1 && r.sampleStridePx <= 1024);
  require(r.initialInterval >= 1 && r.initialInterval <= 100000);
  require(r.maxInterval >= 1 && r.maxInterval <= 100000);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string file = warpcheck::scenesDirectory() + "/experiments/fuzz.json";
  const nlohmann::json json =
      nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return 0;
  warpcheck::ExperimentConfig config;
  try {
    config = warpcheck::parseExperiment(json, file);
  } catch (const warpcheck::InputError&) {
    return 0;  // rejected cleanly
  }
  require(config.file == file && !config.sceneFile.empty());
  require(!config.sequences.empty());
  for (const warpcheck::SequenceSpec& s : config.sequences) {
    require(!s.pathFile.empty());
    checkRefresh(s.refresh);
  }
  require(config.timingRepeats >= 1 && config.timingRepeats <= 1000);
  require(config.frameLimit >= 0 && config.frameLimit <= 1000000);
  require(config.widthOverride >= 0 && config.widthOverride <= 16384);
  require(config.heightOverride >= 0 && config.heightOverride <= 16384);
  return 0;
}
