#pragma once
/// Internal to warpcheck::flow, not installed: the per-format entry points that flow_io.cpp
/// dispatches to (one file per format: flow_exr.cpp, flow_flo.cpp, flow_kitti.cpp, flow_npy.cpp,
/// flow_pfm.cpp) and the byte- and file-level helpers the byte formats (.flo, .npy, .pfm) share
/// (flow_formats.cpp). The public API and the format rules are in flow_io.h.
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/flow/flow_io.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck::flowio {

using Bytes = std::span<const uint8_t>;

// ---- little/big-endian scalars (explicit byte order, so the code is host-independent) --------

inline uint32_t loadU32(const uint8_t* p, std::endian order) {
  if (order == std::endian::little)
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
  return uint32_t(p[3]) | uint32_t(p[2]) << 8 | uint32_t(p[1]) << 16 | uint32_t(p[0]) << 24;
}
inline float loadF32(const uint8_t* p, std::endian order) {
  return std::bit_cast<float>(loadU32(p, order));
}
inline int32_t loadI32LE(const uint8_t* p) {
  return std::bit_cast<int32_t>(loadU32(p, std::endian::little));
}
inline uint16_t loadU16LE(const uint8_t* p) { return uint16_t(p[0] | p[1] << 8); }

inline void appendU32LE(std::vector<uint8_t>& out, uint32_t x) {
  for (int k = 0; k < 4; ++k) out.push_back(uint8_t(x >> (8 * k)));
}
inline void appendF32LE(std::vector<uint8_t>& out, float f) {
  appendU32LE(out, std::bit_cast<uint32_t>(f));
}
inline void appendText(std::vector<uint8_t>& out, std::string_view s) {
  out.insert(out.end(), s.begin(), s.end());
}

// ---- checks ----------------------------------------------------------------------------------

/// The pixel data must fill the rest of the file exactly: truncated files and trailing bytes are
/// both rejected, naming expected and actual sizes.
void checkBodySize(const std::string& name, uint64_t headerBytes, uint64_t expectedBody,
                   uint64_t totalBytes, const std::string& what);

/// Programming errors in the caller (not user input): inconsistent FlowField buffers.
void checkWritable(const FlowField& flow, const std::string& path);

// ---- files -----------------------------------------------------------------------------------

/// The size of a regular file; a missing file or a directory is an InputError.
uint64_t fileSizeOf(const std::string& path);

/// Reads the first `count` bytes of `path`; callers bound `count` by a header cap or by a size a
/// header check has already validated.
std::vector<uint8_t> readBytes(const std::string& path, uint64_t count);

/// Reads a file in two steps so no allocation is sized by an unchecked header or file size: the
/// first `maxHeaderBytes` bytes go through `checkHeader(head, fileSize, path)` (which validates
/// the whole-file size), and only then is the whole file read and parsed.
template <class CheckHeader, class Parse>
FlowField readChecked(const std::string& path, uint64_t maxHeaderBytes, CheckHeader checkHeader,
                      Parse parse) {
  const uint64_t size = fileSizeOf(path);
  const std::vector<uint8_t> head = readBytes(path, std::min(size, maxHeaderBytes));
  checkHeader(Bytes(head), size, path);
  const std::vector<uint8_t> bytes = readBytes(path, size);
  return parse(Bytes(bytes), path);
}

/// Writes `bytes` atomically (temporary name + rename).
void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes);

// ---- flow EXR (flow_exr.cpp) -----------------------------------------------------------------

/// What to read from a flow EXR.
struct FlowExrRequest {
  std::string model;       ///< empty: the gt channels flow.u/.v (+ mask if present)
  bool allModels = false;  ///< also every flow.<model>.u/.v pair
  bool motion = false;     ///< require and read the frame and motion attributes
};

FlowExrContent readFlowExr(const std::string& path, const FlowExrRequest& request);

/// Whether a flow EXR gets the frame and motion attributes (writeFlowFile has none to give).
enum class FlowExrMotion { Write, Omit };

void writeFlowExr(const std::string& path, const FlowExrContent& content, FlowExrMotion motion);

}  // namespace warpcheck::flowio
