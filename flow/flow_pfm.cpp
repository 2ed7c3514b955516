#include <fmt/format.h>
#include <warpcheck/flow/flow_formats.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace warpcheck {

using namespace flowio;

namespace {

/// Longest accepted PFM header ("PF\n<width> <height>\n<scale>\n"); real ones are ~20 bytes.
constexpr uint64_t kPfmMaxHeaderBytes = 256;

struct PfmLayout {
  int width, height, channels;
  bool littleEndian;
  uint64_t dataOffset;
  std::endian byteOrder() const { return littleEndian ? std::endian::little : std::endian::big; }
};

bool isPfmSpace(uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

PfmLayout checkPfmHeader(Bytes head, uint64_t totalBytes, const std::string& name) {
  if (head.size() < 2 || head[0] != 'P' || (head[1] != 'F' && head[1] != 'f'))
    throw InputError(name, "identifier", "file does not start with 'PF' or 'Pf' (not a PFM file)");
  size_t pos = 2;
  // A token is preceded by at least one whitespace byte and ends at the next whitespace byte.
  const auto nextToken = [&](const char* field) {
    if (pos >= head.size() || !isPfmSpace(head[pos]))
      throw InputError(name, field,
                       "expected whitespace before the field (truncated or malformed header)");
    while (pos < head.size() && isPfmSpace(head[pos])) ++pos;
    const size_t start = pos;
    while (pos < head.size() && !isPfmSpace(head[pos])) ++pos;
    if (pos >= head.size())
      throw InputError(name, field,
                       fmt::format("header ends before this field is terminated (truncated, or "
                                   "header longer than {} bytes)",
                                   kPfmMaxHeaderBytes));
    return std::string_view(reinterpret_cast<const char*>(head.data()) + start, pos - start);
  };
  const auto parseSide = [&](const char* field) {
    const std::string_view token = nextToken(field);
    int64_t value = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || token[0] == '+' || ec == std::errc::invalid_argument ||
        end != token.data() + token.size())
      throw InputError(name, field, fmt::format("'{}' is not an integer", token));
    if (ec == std::errc::result_out_of_range) value = int64_t(1) << 40;  // rejected below
    return value;
  };
  const int64_t width = parseSide("width");
  const int64_t height = parseSide("height");
  const std::string_view scaleToken = nextToken("scale");
  double scale = 0;
  const auto [end, ec] =
      std::from_chars(scaleToken.data(), scaleToken.data() + scaleToken.size(), scale);
  if (ec != std::errc() || end != scaleToken.data() + scaleToken.size() || !std::isfinite(scale) ||
      scale == 0)
    throw InputError(
        name, "scale",
        fmt::format("'{}' is not a finite non-zero number (its sign gives the byte order)",
                    scaleToken));
  const uint64_t dataOffset = pos + 1;  // exactly one whitespace byte ends the header
  checkImageSize(name, "width", width, "height", height);
  const int channels = head[1] == 'F' ? 3 : 1;
  if (channels != 3)
    throw InputError(
        name, "identifier",
        "'Pf' is a 1-channel PFM and cannot hold flow u, v; expected 'PF' (3 channels)");
  checkBodySize(name, dataOffset, uint64_t(width) * uint64_t(height) * 4 * channels, totalBytes,
                fmt::format("PFM {}x{} with {} channels", width, height, channels));
  return {int(width), int(height), channels, scale < 0, dataOffset};
}

}  // namespace

FlowField parsePfm(std::span<const uint8_t> bytes, const std::string& name) {
  const PfmLayout layout = checkPfmHeader(
      bytes.first(std::min<size_t>(bytes.size(), kPfmMaxHeaderBytes)), bytes.size(), name);
  FlowField flow;
  flow.allocate(layout.width, layout.height, WithMask::kNo);
  const uint8_t* data = bytes.data() + layout.dataOffset;
  const size_t stride = 4 * size_t(layout.channels);
  for (int fileRow = 0; fileRow < layout.height; ++fileRow) {
    const size_t row = size_t(layout.height - 1 - fileRow);  // PFM rows are stored bottom-to-top
    const uint8_t* src = data + size_t(fileRow) * size_t(layout.width) * stride;
    for (int i = 0; i < layout.width; ++i) {
      const size_t k = row * size_t(layout.width) + size_t(i);
      flow.u[k] = loadF32(src + stride * size_t(i), layout.byteOrder());
      flow.v[k] = loadF32(src + stride * size_t(i) + 4, layout.byteOrder());
    }
  }
  return flow;
}

std::vector<uint8_t> encodePfm(const FlowField& flow) {
  checkWritable(flow, "<.pfm>");
  std::vector<uint8_t> out;
  appendText(out, fmt::format("PF\n{} {}\n-1\n", flow.width, flow.height));
  out.reserve(out.size() + 12 * flow.pixelCount());
  for (int fileRow = 0; fileRow < flow.height; ++fileRow) {
    const size_t row = size_t(flow.height - 1 - fileRow);
    for (int i = 0; i < flow.width; ++i) {
      const size_t k = row * size_t(flow.width) + size_t(i);
      appendF32LE(out, flow.u[k]);
      appendF32LE(out, flow.v[k]);
      appendF32LE(out, 0.0f);
    }
  }
  return out;
}

FlowField readPfm(const std::string& path) {
  return readChecked(path, kPfmMaxHeaderBytes, checkPfmHeader, parsePfm);
}

void writePfm(const std::string& path, const FlowField& flow) { writeBytes(path, encodePfm(flow)); }

}  // namespace warpcheck
