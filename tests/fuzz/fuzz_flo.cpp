// libFuzzer target: parseFlo on arbitrary bytes (docs/design.md §8). See fuzz_check.h for the checks.
#include <warpcheck/flow/flow_io.h>
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  warpcheck::fuzz::checkParser(data, size, warpcheck::parseFlo, warpcheck::encodeFlo);
  return 0;
}
