#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdint>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_formats.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

using namespace flowio;

namespace {

constexpr uint64_t kFloHeaderBytes = 12;

struct FloLayout {
  int width, height;
};

FloLayout checkFloHeader(Bytes head, uint64_t totalBytes, const std::string& name) {
  if (head.size() < kFloHeaderBytes)
    throw InputError(
        name, "header",
        fmt::format("file has {} bytes; a .flo header needs {}", totalBytes, kFloHeaderBytes));
  const float magic = loadF32(head.data(), std::endian::little);
  if (std::bit_cast<uint32_t>(magic) != std::bit_cast<uint32_t>(kFloMagic))
    throw InputError(
        name, "magic",
        fmt::format("bytes {:02x} {:02x} {:02x} {:02x} are not 'PIEH' (float 202021.25 "
                    "little-endian) of a Middlebury .flo file",
                    head[0], head[1], head[2], head[3]));
  const int64_t width = loadI32LE(head.data() + 4), height = loadI32LE(head.data() + 8);
  checkImageSize(name, "width", width, "height", height);
  checkBodySize(name, kFloHeaderBytes, uint64_t(width) * uint64_t(height) * 8, totalBytes,
                fmt::format(".flo {}x{}", width, height));
  return {int(width), int(height)};
}

bool isUnknownFlo(float u, float v) {
  // docs/design.md §5 / Middlebury: unknown if |u| or |v| > 1e9; NaN counts as unknown too.
  return !(std::fabs(u) <= kFloUnknownThreshold && std::fabs(v) <= kFloUnknownThreshold);
}

}  // namespace

FlowField parseFlo(std::span<const uint8_t> bytes, const std::string& name) {
  const FloLayout layout = checkFloHeader(bytes, bytes.size(), name);
  FlowField flow;
  flow.allocate(layout.width, layout.height, WithMask::kNo);
  const uint8_t* data = bytes.data() + kFloHeaderBytes;
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const float u = loadF32(data + 8 * k, std::endian::little), v = loadF32(data + 8 * k + 4, std::endian::little);
    if (!isUnknownFlo(u, v)) {
      flow.u[k] = u;
      flow.v[k] = v;
    }  // else stays NaN (allocate())
  }
  return flow;
}

std::vector<uint8_t> encodeFlo(const FlowField& flow) {
  checkWritable(flow, "<.flo>");
  std::vector<uint8_t> out;
  out.reserve(kFloHeaderBytes + 8 * flow.pixelCount());
  appendF32LE(out, kFloMagic);
  appendU32LE(out, uint32_t(flow.width));
  appendU32LE(out, uint32_t(flow.height));
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const bool unknown = !std::isfinite(flow.u[k]) || !std::isfinite(flow.v[k]) ||
                         isUnknownFlo(flow.u[k], flow.v[k]);
    appendF32LE(out, unknown ? kFloUnknownValue : flow.u[k]);
    appendF32LE(out, unknown ? kFloUnknownValue : flow.v[k]);
  }
  return out;
}

FlowField readFlo(const std::string& path) {
  return readChecked(path, kFloHeaderBytes, checkFloHeader, parseFlo);
}

void writeFlo(const std::string& path, const FlowField& flow) { writeBytes(path, encodeFlo(flow)); }

}  // namespace warpcheck
