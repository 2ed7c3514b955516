#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <string_view>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_formats.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

using namespace flowio;

namespace {

constexpr uint64_t kNpyMaxPrefixBytes = 12 + uint64_t(kNpyMaxHeaderBytes);

/// Strict reader of the header dict numpy writes: a Python literal with string keys, a string,
/// a boolean and a tuple of non-negative integers.
class NpyDictParser {
 public:
  NpyDictParser(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(name_, where, fmt::format("{} (at byte {} of the header dict)", what, pos_));
  }
  void skipSpaces() {
    while (pos_ < text_.size() && text_[pos_] == ' ') ++pos_;
  }
  bool consume(char c) {
    skipSpaces();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(char c, const std::string& where) {
    if (!consume(c)) fail(where, fmt::format("expected '{}'", c));
  }
  std::string parseString(const std::string& where) {
    skipSpaces();
    if (pos_ >= text_.size() || (text_[pos_] != '\'' && text_[pos_] != '"'))
      fail(where, "expected a quoted string");
    const char quote = text_[pos_++];
    const size_t end = text_.find(quote, pos_);
    if (end == std::string_view::npos) fail(where, "unterminated string");
    std::string value(text_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return value;
  }
  std::string parseWord() {
    skipSpaces();
    const size_t start = pos_;
    while (pos_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return std::string(text_.substr(start, pos_ - start));
  }
  int64_t parseInt(const std::string& where) {
    skipSpaces();
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
    if (pos_ == start) fail(where, "expected a non-negative integer");
    // Sizes with more than 12 digits are far above every cap; clamping keeps them rejectable by
    // checkImageSize without overflow.
    if (pos_ - start > 12) return int64_t(1) << 40;
    int64_t value = 0;
    std::from_chars(text_.data() + start, text_.data() + pos_, value);
    return value;
  }
  std::vector<int64_t> parseShape(const std::string& where) {
    expect('(', where);
    std::vector<int64_t> dims;
    while (!consume(')')) {
      if (dims.size() >= 8) fail(where, "too many dimensions");
      dims.push_back(parseInt(where));
      if (!consume(',')) {
        expect(')', where);
        break;
      }
    }
    return dims;
  }
  bool atEnd() {
    skipSpaces();
    return pos_ == text_.size();
  }

 private:
  std::string_view text_;
  const std::string& name_;
  size_t pos_ = 0;
};

struct NpyLayout {
  int width, height;
  uint64_t dataOffset;
};

NpyLayout checkNpyHeader(Bytes head, uint64_t totalBytes, const std::string& name) {
  static constexpr uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (head.size() < 10)
    throw InputError(
        name, "header",
        fmt::format("file has {} bytes; an .npy header needs at least 10", totalBytes));
  if (!std::equal(kMagic, kMagic + 6, head.begin()))
    throw InputError(name, "magic",
                     "file does not start with \"\\x93NUMPY\" (not a numpy .npy file)");
  const int major = head[6], minor = head[7];
  if ((major != 1 && major != 2) || minor != 0)
    throw InputError(
        name, "version",
        fmt::format("npy format version {}.{} is not supported (1.0 or 2.0)", major, minor));
  const uint64_t lengthBytes = major == 1 ? 2 : 4;
  if (head.size() < 8 + lengthBytes)
    throw InputError(name, "header length",
                     fmt::format("file has {} bytes; truncated header", totalBytes));
  const uint64_t headerLength =
      major == 1 ? loadU16LE(head.data() + 8) : loadU32(head.data() + 8, std::endian::little);
  if (headerLength > kNpyMaxHeaderBytes)
    throw InputError(
        name, "header length",
        fmt::format("{} bytes exceeds the cap of {}", headerLength, kNpyMaxHeaderBytes));
  const uint64_t dataOffset = 8 + lengthBytes + headerLength;
  if (head.size() < dataOffset)
    throw InputError(name, "header",
                     fmt::format("file has {} bytes; the header needs {} (truncated header)",
                                 totalBytes, dataOffset));
  std::string_view text(reinterpret_cast<const char*>(head.data()) + 8 + lengthBytes, headerLength);
  // numpy terminates the dict with '\n' (after space padding to a multiple of 64 bytes).
  if (text.empty() || text.back() != '\n')
    throw InputError(name, "header", "header dict does not end with a newline");
  text.remove_suffix(1);

  NpyDictParser parser(text, name);
  bool haveDescr = false, haveOrder = false, haveShape = false;
  std::vector<int64_t> shape;
  parser.expect('{', "header");
  while (!parser.consume('}')) {
    const std::string key = parser.parseString("header");
    parser.expect(':', "header/" + key);
    const std::string where = "header/" + key;
    if (key == "descr" && !haveDescr) {
      const std::string descr = parser.parseString(where);
      if (descr != "<f4")
        parser.fail(where, fmt::format("dtype '{}' is not supported; flow must be '<f4' (float32 "
                                       "little-endian), e.g. arr.astype('<f4')",
                                       descr));
      haveDescr = true;
    } else if (key == "fortran_order" && !haveOrder) {
      const std::string word = parser.parseWord();
      if (word == "True")
        parser.fail(where, "Fortran order is not supported; save a C-order array");
      if (word != "False") parser.fail(where, "expected False");
      haveOrder = true;
    } else if (key == "shape" && !haveShape) {
      shape = parser.parseShape(where);
      haveShape = true;
    } else {
      parser.fail("header", fmt::format("unexpected or repeated key '{}' (expected descr, "
                                        "fortran_order and shape once each)",
                                        key));
    }
    if (!parser.consume(',')) {
      parser.expect('}', "header");
      break;
    }
  }
  if (!parser.atEnd()) parser.fail("header", "unexpected text after the header dict");
  if (!haveDescr || !haveOrder || !haveShape)
    throw InputError(name, "header",
                     "header dict must have the keys descr, fortran_order and shape");
  if (shape.size() != 3 || shape[2] != 2) {
    std::string dims;
    for (const int64_t d : shape) dims += (dims.empty() ? "" : ", ") + std::to_string(d);
    throw InputError(name, "header/shape",
                     fmt::format("shape ({}) is not (H, W, 2) of a flow field", dims));
  }
  checkImageSize(name, "header/shape[1] (width)", shape[1], "header/shape[0] (height)", shape[0]);
  checkBodySize(name, dataOffset, uint64_t(shape[0]) * uint64_t(shape[1]) * 8, totalBytes,
                fmt::format(".npy ({}, {}, 2) float32", shape[0], shape[1]));
  return {int(shape[1]), int(shape[0]), dataOffset};
}

}  // namespace

FlowField parseNpy(std::span<const uint8_t> bytes, const std::string& name) {
  const NpyLayout layout = checkNpyHeader(bytes, bytes.size(), name);
  FlowField flow;
  flow.allocate(layout.width, layout.height, WithMask::kNo);
  const uint8_t* data = bytes.data() + layout.dataOffset;
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    flow.u[k] = loadF32(data + 8 * k, std::endian::little);
    flow.v[k] = loadF32(data + 8 * k + 4, std::endian::little);
  }
  return flow;
}

std::vector<uint8_t> encodeNpy(const FlowField& flow) {
  checkWritable(flow, "<.npy>");
  std::string dict =
      fmt::format("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}, 2), }}", flow.height,
                  flow.width);
  // numpy pads with spaces so that magic + version + length + dict + '\n' is a multiple of 64.
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict.push_back('\n');
  std::vector<uint8_t> out = {
      0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, uint8_t(dict.size() & 0xFF), uint8_t(dict.size() >> 8)};
  out.reserve(out.size() + dict.size() + 8 * flow.pixelCount());
  appendText(out, dict);
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    appendF32LE(out, flow.u[k]);
    appendF32LE(out, flow.v[k]);
  }
  return out;
}

FlowField readNpy(const std::string& path) {
  return readChecked(path, kNpyMaxPrefixBytes, checkNpyHeader, parseNpy);
}

void writeNpy(const std::string& path, const FlowField& flow) { writeBytes(path, encodeNpy(flow)); }

}  // namespace warpcheck
