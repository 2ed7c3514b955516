#pragma once
/// Shared checks of the flow-file fuzz targets: a parser either throws InputError or returns a
/// consistent FlowField within the caps, and parse → encode → parse reproduces it bit for bit.
/// Any other exception, a sanitizer report or a failed check (abort) is a finding.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck::fuzz {

inline void require(bool condition) {
  if (!condition) std::abort();
}

inline bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

template <class Parse, class Encode>
void checkParser(const uint8_t* data, size_t size, Parse parse, Encode encode) {
  FlowField flow;
  try {
    flow = parse(std::span<const uint8_t>(data, size), "fuzz-input");
  } catch (const InputError&) {
    return;  // rejected cleanly
  }
  require(flow.width >= 1 && flow.width <= kMaxImageSide);
  require(flow.height >= 1 && flow.height <= kMaxImageSide);
  require((long long)flow.pixelCount() <= kMaxImagePixels);
  require(flow.u.size() == flow.pixelCount() && flow.v.size() == flow.pixelCount());
  require(flow.mask.empty());
  const std::vector<uint8_t> encoded = encode(flow);
  const FlowField again = parse(std::span<const uint8_t>(encoded), "fuzz-reencoded");
  require(again.width == flow.width && again.height == flow.height);
  require(sameBits(flow.u, again.u) && sameBits(flow.v, again.v));
}

}  // namespace warpcheck::fuzz
