#include <warpcheck/flow/flow_io.h>

#include <ImathBox.h>
#include <ImathVec.h>
#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string_view>

#include <warpcheck/raytrace/atomic_file.h>
#include <warpcheck/raytrace/camera.h>
#include <warpcheck/raytrace/frame.h>
#include <warpcheck/raytrace/input_error.h>

namespace warpcheck {

namespace {

using Bytes = std::span<const uint8_t>;

// ---- little/big-endian scalars (explicit byte order, so the code is host-independent) --------

uint32_t loadU32(const uint8_t* p, bool littleEndian) {
  if (littleEndian)
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
  return uint32_t(p[3]) | uint32_t(p[2]) << 8 | uint32_t(p[1]) << 16 | uint32_t(p[0]) << 24;
}
float loadF32(const uint8_t* p, bool littleEndian) {
  return std::bit_cast<float>(loadU32(p, littleEndian));
}
int32_t loadI32LE(const uint8_t* p) { return std::bit_cast<int32_t>(loadU32(p, true)); }
uint16_t loadU16LE(const uint8_t* p) { return uint16_t(p[0] | p[1] << 8); }

void appendU32LE(std::vector<uint8_t>& out, uint32_t x) {
  for (int k = 0; k < 4; ++k) out.push_back(uint8_t(x >> (8 * k)));
}
void appendF32LE(std::vector<uint8_t>& out, float f) { appendU32LE(out, std::bit_cast<uint32_t>(f)); }
void appendText(std::vector<uint8_t>& out, std::string_view s) { out.insert(out.end(), s.begin(), s.end()); }

// ---- shared header checks ----------------------------------------------------------------------

/// DESIGN.md §8: sizes from a header are checked against the documented caps before anything is
/// allocated from them.
void checkImageSize(const std::string& name, const char* widthField, int64_t width,
                    const char* heightField, int64_t height) {
  const auto checkSide = [&](const char* field, int64_t side) {
    if (side < 1 || side > kMaxImageSide)
      throw InputError(name, field,
                       fmt::format("value {} is outside [1, {}] (kMaxImageSide)", side, kMaxImageSide));
  };
  checkSide(widthField, width);
  checkSide(heightField, height);
  if (width * height > kMaxImagePixels)
    throw InputError(name, "width*height",
                     fmt::format("{}x{} = {} pixels exceeds the cap of {} (kMaxImagePixels)", width,
                                 height, width * height, kMaxImagePixels));
}

/// The pixel data must fill the rest of the file exactly: truncated files and trailing bytes are
/// both rejected, naming expected and actual sizes.
void checkBodySize(const std::string& name, uint64_t headerBytes, uint64_t expectedBody,
                   uint64_t totalBytes, const std::string& what) {
  if (totalBytes == headerBytes + expectedBody) return;
  const uint64_t actualBody = totalBytes > headerBytes ? totalBytes - headerBytes : 0;
  throw InputError(
      name, "body",
      fmt::format("{}: expected {} bytes of pixel data after the {}-byte header ({} bytes in "
                  "total), found {} ({}; the file has {} bytes)",
                  what, expectedBody, headerBytes, headerBytes + expectedBody, actualBody,
                  totalBytes < headerBytes + expectedBody ? "truncated" : "trailing bytes",
                  totalBytes));
}

/// Programming errors in the caller (not user input): inconsistent FlowField buffers.
void checkWritable(const FlowField& flow, const std::string& path) {
  if (flow.width < 1 || flow.height < 1 || flow.width > kMaxImageSide ||
      flow.height > kMaxImageSide || (long long)flow.pixelCount() > kMaxImagePixels)
    throw std::invalid_argument(
        fmt::format("{}: cannot write a {}x{} flow field", path, flow.width, flow.height));
  if (flow.u.size() != flow.pixelCount() || flow.v.size() != flow.pixelCount() ||
      (!flow.mask.empty() && flow.mask.size() != flow.pixelCount()))
    throw std::invalid_argument(
        fmt::format("{}: flow field buffers do not match its size {}x{}", path, flow.width,
                    flow.height));
}

// ---- files ---------------------------------------------------------------------------------------

uint64_t fileSizeOf(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path, "", ec ? "cannot read file: " + ec.message()
                                  : std::string("not a regular file (missing or a directory)"));
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path, "", "cannot read file size: " + ec.message());
  return size;
}

/// Reads the first `count` bytes of `path`; callers bound `count` by a header cap or by a size a
/// header check has already validated.
std::vector<uint8_t> readBytes(const std::string& path, uint64_t count) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) throw InputError(path, "", std::string("cannot open for reading: ") + std::strerror(errno));
  std::vector<uint8_t> bytes(count);
  if (count > 0 && std::fread(bytes.data(), 1, count, file.get()) != count)
    throw InputError(path, "", fmt::format("could not read {} bytes (file changed or I/O error)", count));
  return bytes;
}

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

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  writeFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// ---- .flo ----------------------------------------------------------------------------------------

constexpr uint64_t kFloHeaderBytes = 12;

struct FloLayout {
  int width, height;
};

FloLayout checkFloHeader(Bytes head, uint64_t totalBytes, const std::string& name) {
  if (head.size() < kFloHeaderBytes)
    throw InputError(name, "header",
                     fmt::format("file has {} bytes; a .flo header needs {}", totalBytes, kFloHeaderBytes));
  const float magic = loadF32(head.data(), true);
  if (std::bit_cast<uint32_t>(magic) != std::bit_cast<uint32_t>(kFloMagic))
    throw InputError(name, "magic",
                     fmt::format("bytes {:02x} {:02x} {:02x} {:02x} are not 'PIEH' (float 202021.25 "
                                 "little-endian) of a Middlebury .flo file",
                                 head[0], head[1], head[2], head[3]));
  const int64_t width = loadI32LE(head.data() + 4), height = loadI32LE(head.data() + 8);
  checkImageSize(name, "width", width, "height", height);
  checkBodySize(name, kFloHeaderBytes, uint64_t(width) * uint64_t(height) * 8, totalBytes,
                fmt::format(".flo {}x{}", width, height));
  return {int(width), int(height)};
}

// ---- .npy ----------------------------------------------------------------------------------------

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
    throw InputError(name, "header", fmt::format("file has {} bytes; an .npy header needs at least 10", totalBytes));
  if (!std::equal(kMagic, kMagic + 6, head.begin()))
    throw InputError(name, "magic", "file does not start with \"\\x93NUMPY\" (not a numpy .npy file)");
  const int major = head[6], minor = head[7];
  if ((major != 1 && major != 2) || minor != 0)
    throw InputError(name, "version",
                     fmt::format("npy format version {}.{} is not supported (1.0 or 2.0)", major, minor));
  const uint64_t lengthBytes = major == 1 ? 2 : 4;
  if (head.size() < 8 + lengthBytes)
    throw InputError(name, "header length", fmt::format("file has {} bytes; truncated header", totalBytes));
  const uint64_t headerLength = major == 1 ? loadU16LE(head.data() + 8) : loadU32(head.data() + 8, true);
  if (headerLength > kNpyMaxHeaderBytes)
    throw InputError(name, "header length",
                     fmt::format("{} bytes exceeds the cap of {}", headerLength, kNpyMaxHeaderBytes));
  const uint64_t dataOffset = 8 + lengthBytes + headerLength;
  if (head.size() < dataOffset)
    throw InputError(name, "header",
                     fmt::format("file has {} bytes; the header needs {} (truncated header)", totalBytes, dataOffset));
  std::string_view text(reinterpret_cast<const char*>(head.data()) + 8 + lengthBytes, headerLength);
  // numpy terminates the dict with '\n' (after space padding to a multiple of 64 bytes).
  if (text.empty() || text.back() != '\n') throw InputError(name, "header", "header dict does not end with a newline");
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
                                       "little-endian), e.g. arr.astype('<f4')", descr));
      haveDescr = true;
    } else if (key == "fortran_order" && !haveOrder) {
      const std::string word = parser.parseWord();
      if (word == "True") parser.fail(where, "Fortran order is not supported; save a C-order array");
      if (word != "False") parser.fail(where, "expected False");
      haveOrder = true;
    } else if (key == "shape" && !haveShape) {
      shape = parser.parseShape(where);
      haveShape = true;
    } else {
      parser.fail("header", fmt::format("unexpected or repeated key '{}' (expected descr, "
                                        "fortran_order and shape once each)", key));
    }
    if (!parser.consume(',')) {
      parser.expect('}', "header");
      break;
    }
  }
  if (!parser.atEnd()) parser.fail("header", "unexpected text after the header dict");
  if (!haveDescr || !haveOrder || !haveShape)
    throw InputError(name, "header", "header dict must have the keys descr, fortran_order and shape");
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

// ---- .pfm ----------------------------------------------------------------------------------------

/// Longest accepted PFM header ("PF\n<width> <height>\n<scale>\n"); real ones are ~20 bytes.
constexpr uint64_t kPfmMaxHeaderBytes = 256;

struct PfmLayout {
  int width, height, channels;
  bool littleEndian;
  uint64_t dataOffset;
};

bool isPfmSpace(uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

PfmLayout checkPfmHeader(Bytes head, uint64_t totalBytes, const std::string& name) {
  if (head.size() < 2 || head[0] != 'P' || (head[1] != 'F' && head[1] != 'f'))
    throw InputError(name, "identifier", "file does not start with 'PF' or 'Pf' (not a PFM file)");
  size_t pos = 2;
  // A token is preceded by at least one whitespace byte and ends at the next whitespace byte.
  const auto nextToken = [&](const char* field) {
    if (pos >= head.size() || !isPfmSpace(head[pos]))
      throw InputError(name, field, "expected whitespace before the field (truncated or malformed header)");
    while (pos < head.size() && isPfmSpace(head[pos])) ++pos;
    const size_t start = pos;
    while (pos < head.size() && !isPfmSpace(head[pos])) ++pos;
    if (pos >= head.size())
      throw InputError(name, field,
                       fmt::format("header ends before this field is terminated (truncated, or "
                                   "header longer than {} bytes)", kPfmMaxHeaderBytes));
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
  const auto [end, ec] = std::from_chars(scaleToken.data(), scaleToken.data() + scaleToken.size(), scale);
  if (ec != std::errc() || end != scaleToken.data() + scaleToken.size() || !std::isfinite(scale) || scale == 0)
    throw InputError(name, "scale",
                     fmt::format("'{}' is not a finite non-zero number (its sign gives the byte order)", scaleToken));
  const uint64_t dataOffset = pos + 1;  // exactly one whitespace byte ends the header
  checkImageSize(name, "width", width, "height", height);
  const int channels = head[1] == 'F' ? 3 : 1;
  if (channels != 3)
    throw InputError(name, "identifier",
                     "'Pf' is a 1-channel PFM and cannot hold flow u, v; expected 'PF' (3 channels)");
  checkBodySize(name, dataOffset, uint64_t(width) * uint64_t(height) * 4 * channels, totalBytes,
                fmt::format("PFM {}x{} with {} channels", width, height, channels));
  return {int(width), int(height), channels, scale < 0, dataOffset};
}

// ---- EXR -----------------------------------------------------------------------------------------

void checkModelName(const std::string& name, const std::string& path) {
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  if (!ok)
    throw std::invalid_argument(
        fmt::format("{}: flow model name '{}' must be non-empty [A-Za-z0-9_-]", path, name));
}

std::string modelChannel(const std::string& model, char component) {
  return fmt::format("flow.{}.{}", model, component);
}

void insertFloatSlice(Imf::FrameBuffer& fb, const std::string& channel, const std::vector<float>& data,
                      int width) {
  fb.insert(channel, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(data.data())),
                                sizeof(float), sizeof(float) * size_t(width)));
}

/// Writes the channels of `content`; motion attributes only if `withMotion` (writeFlowFile has
/// none to give).
void writeExr(const std::string& path, const FlowExrContent& content, bool withMotion) {
  const FlowField& gt = content.gt;
  checkWritable(gt, path);
  Imf::Header header(gt.width, gt.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.insert(kAttrConventions, Imf::StringAttribute(conventionsText()));
  header.insert(kAttrVersion, Imf::StringAttribute(WARPCHECK_VERSION));
  if (withMotion) {
    header.insert(kAttrBaseFrame, Imf::IntAttribute(content.base));
    header.insert(kAttrTargetFrame, Imf::IntAttribute(content.target));
    const auto& p = content.p;
    const auto& p0 = content.p0;
    header.insert(kAttrPT, Imf::V3dAttribute(Imath::V3d(p[0], p[1], p[2])));
    header.insert(kAttrPOmega, Imf::V3dAttribute(Imath::V3d(p[3], p[4], p[5])));
    header.insert(kAttrP0T, Imf::V3dAttribute(Imath::V3d(p0[0], p0[1], p0[2])));
    header.insert(kAttrP0Omega, Imf::V3dAttribute(Imath::V3d(p0[3], p0[4], p0[5])));
  }
  Imf::FrameBuffer fb;
  header.channels().insert(kFlowChannelU, Imf::Channel(Imf::FLOAT));
  header.channels().insert(kFlowChannelV, Imf::Channel(Imf::FLOAT));
  insertFloatSlice(fb, kFlowChannelU, gt.u, gt.width);
  insertFloatSlice(fb, kFlowChannelV, gt.v, gt.width);
  std::vector<uint32_t> mask32(gt.mask.begin(), gt.mask.end());
  if (!mask32.empty()) {
    header.channels().insert(kMaskChannel, Imf::Channel(Imf::UINT));
    fb.insert(kMaskChannel, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(mask32.data()),
                                       sizeof(uint32_t), sizeof(uint32_t) * size_t(gt.width)));
  }
  for (const auto& [model, field] : content.models) {
    checkModelName(model, path);
    if (field.width != gt.width || field.height != gt.height || field.u.size() != gt.pixelCount() ||
        field.v.size() != gt.pixelCount())
      throw std::invalid_argument(fmt::format("{}: flow model '{}' is {}x{}, ground truth {}x{}",
                                              path, model, field.width, field.height, gt.width, gt.height));
    for (const char component : {'u', 'v'}) {
      const std::string channel = modelChannel(model, component);
      if (header.channels().findChannel(channel))
        throw std::invalid_argument(fmt::format("{}: flow model '{}' given twice", path, model));
      header.channels().insert(channel, Imf::Channel(Imf::FLOAT));
      insertFloatSlice(fb, channel, component == 'u' ? field.u : field.v, gt.width);
    }
  }
  AtomicOutput output(path);
  try {
    Imf::OutputFile file(output.tempPath().c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(gt.height);
  } catch (const std::exception& e) {
    throw RuntimeFailure(fmt::format("{}: writing EXR failed: {}", path, e.what()));
  }
  output.commit();
}

struct ExrRequest {
  std::string model;          ///< empty: the gt channels flow.u/.v (+ mask if present)
  bool allModels = false;     ///< also every flow.<model>.u/.v pair
  bool motion = false;        ///< require and read the frame and motion attributes
};

const Imf::Channel& requireFlowChannel(const Imf::Header& header, const std::string& channel,
                                       const std::string& path) {
  const Imf::Channel* c = header.channels().findChannel(channel);
  if (!c) throw InputError(path, "channels", fmt::format("missing channel '{}' (flow EXR contract, DESIGN.md §5)", channel));
  if (c->type != Imf::FLOAT && c->type != Imf::HALF)
    throw InputError(path, "channels/" + channel, "must be FLOAT (or HALF), found UINT");
  if (c->xSampling != 1 || c->ySampling != 1)
    throw InputError(path, "channels/" + channel, "subsampled channels are not supported");
  return *c;
}

template <class Attr>
const Attr& requireAttribute(const Imf::Header& header, const char* attr, const std::string& path,
                             const char* type) {
  const Attr* a = header.findTypedAttribute<Attr>(attr);
  if (!a)
    throw InputError(path, attr, fmt::format("missing {} header attribute (flow EXR contract, DESIGN.md §5)", type));
  return *a;
}

/// Model names from `flow.<model>.u/.v` channels; an unpaired component is an error.
std::vector<std::string> listModels(const Imf::Header& header, const std::string& path) {
  std::vector<std::string> models;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    const std::string channel = it.name();
    if (channel.size() <= 7 || channel.rfind("flow.", 0) != 0) continue;
    const char component = channel.back();
    if (channel[channel.size() - 2] != '.' || (component != 'u' && component != 'v')) continue;
    const std::string model = channel.substr(5, channel.size() - 7);
    const std::string other = modelChannel(model, component == 'u' ? 'v' : 'u');
    if (!header.channels().findChannel(other))
      throw InputError(path, "channels", fmt::format("channel '{}' has no partner '{}'", channel, other));
    if (component == 'u') models.push_back(model);
  }
  return models;
}

void insertReadSlice(Imf::FrameBuffer& fb, const std::string& channel, std::vector<float>& data,
                     const Imath::Box2i& window) {
  fb.insert(channel, Imf::Slice::Make(Imf::FLOAT, data.data(), window, sizeof(float), 0));
}

/// OpenEXR allocates its line-offset and tile tables from the header's data window when a file
/// is opened; these process-wide limits make its sanity check reject oversized (damaged or
/// hostile) headers before that allocation (DESIGN.md §8). Same cap as every other image.
void limitOpenExrSizes() {
  static const bool limited = [] {
    Imf::Header::setMaxImageSize(kMaxImageSide, kMaxImageSide);
    Imf::Header::setMaxTileSize(kMaxImageSide, kMaxImageSide);
    return true;
  }();
  (void)limited;
}

FlowExrContent readExr(const std::string& path, const ExrRequest& request) {
  limitOpenExrSizes();
  try {
    fileSizeOf(path);  // a clear message for a missing file
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const int64_t width = int64_t(window.max.x) - window.min.x + 1;
    const int64_t height = int64_t(window.max.y) - window.min.y + 1;
    checkImageSize(path, "dataWindow width", width, "dataWindow height", height);

    FlowExrContent content;
    if (const auto* a = header.findTypedAttribute<Imf::StringAttribute>(kAttrConventions)) content.conventions = a->value();
    if (const auto* a = header.findTypedAttribute<Imf::StringAttribute>(kAttrVersion)) content.version = a->value();
    if (request.motion) {
      content.base = requireAttribute<Imf::IntAttribute>(header, kAttrBaseFrame, path, "int").value();
      content.target = requireAttribute<Imf::IntAttribute>(header, kAttrTargetFrame, path, "int").value();
      const auto sixFrom = [&](const char* tName, const char* omegaName) {
        const Imath::V3d t = requireAttribute<Imf::V3dAttribute>(header, tName, path, "V3d").value();
        const Imath::V3d w = requireAttribute<Imf::V3dAttribute>(header, omegaName, path, "V3d").value();
        return std::array<double, 6>{t.x, t.y, t.z, w.x, w.y, w.z};
      };
      content.p = sixFrom(kAttrPT, kAttrPOmega);
      content.p0 = sixFrom(kAttrP0T, kAttrP0Omega);
    }

    const std::string uName = request.model.empty() ? kFlowChannelU : modelChannel(request.model, 'u');
    const std::string vName = request.model.empty() ? kFlowChannelV : modelChannel(request.model, 'v');
    if (!request.model.empty() && !header.channels().findChannel(uName)) {
      std::string available;
      for (const std::string& m : listModels(header, path)) available += (available.empty() ? "" : ", ") + m;
      throw InputError(path, "channels",
                       fmt::format("no flow model '{}' (channels '{}', '{}'); models in the file: {}",
                                   request.model, uName, vName, available.empty() ? "none" : available));
    }
    requireFlowChannel(header, uName, path);
    requireFlowChannel(header, vName, path);
    const Imf::Channel* maskChannel = request.model.empty() ? header.channels().findChannel(kMaskChannel) : nullptr;
    if (maskChannel && (maskChannel->type != Imf::UINT || maskChannel->xSampling != 1 || maskChannel->ySampling != 1))
      throw InputError(path, std::string("channels/") + kMaskChannel, "must be a full-resolution UINT channel");
    std::vector<std::string> models;
    if (request.allModels) {
      models = listModels(header, path);
      for (const std::string& m : models) {
        requireFlowChannel(header, modelChannel(m, 'u'), path);
        requireFlowChannel(header, modelChannel(m, 'v'), path);
      }
    }

    // All checks passed: allocate.
    FlowField& gt = content.gt;
    gt.allocate(int(width), int(height), false);
    Imf::FrameBuffer fb;
    insertReadSlice(fb, uName, gt.u, window);
    insertReadSlice(fb, vName, gt.v, window);
    std::vector<uint32_t> mask32;
    if (maskChannel) {
      mask32.assign(gt.pixelCount(), 0);
      fb.insert(kMaskChannel, Imf::Slice::Make(Imf::UINT, mask32.data(), window, sizeof(uint32_t), 0));
    }
    content.models.reserve(models.size());
    for (const std::string& m : models) {
      content.models.emplace_back(m, FlowField{});
      FlowField& field = content.models.back().second;
      field.allocate(int(width), int(height), false);
      insertReadSlice(fb, modelChannel(m, 'u'), field.u, window);
      insertReadSlice(fb, modelChannel(m, 'v'), field.v, window);
    }
    file.setFrameBuffer(fb);
    file.readPixels(window.min.y, window.max.y);

    if (maskChannel) {
      gt.mask.resize(gt.pixelCount());
      for (size_t k = 0; k < mask32.size(); ++k) {
        if (mask32[k] > uint32_t(PixelClass::Sky))
          throw InputError(path, kMaskChannel,
                           fmt::format("pixel ({}, {}) has class {}; classes are 0..4 (DESIGN.md §5)",
                                       k % gt.width, k / gt.width, mask32[k]));
        gt.mask[k] = uint8_t(mask32[k]);
      }
    }
    return content;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // OpenEXR (Iex) exceptions: unreadable, corrupt or truncated files.
    throw InputError(path, "EXR", e.what());
  }
}

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

[[noreturn]] void unsupportedExtension(const std::string& path, const std::string& ext) {
  throw InputError(path, "extension",
                   fmt::format("unsupported flow format '{}'; expected .exr, .flo, .png (KITTI), .npy or .pfm",
                               ext));
}

bool isUnknownFlo(float u, float v) {
  // DESIGN.md §5 / Middlebury: unknown if |u| or |v| > 1e9; NaN counts as unknown too.
  return !(std::fabs(u) <= kFloUnknownThreshold && std::fabs(v) <= kFloUnknownThreshold);
}

}  // namespace

// ---- .flo ----------------------------------------------------------------------------------------

FlowField parseFlo(std::span<const uint8_t> bytes, const std::string& name) {
  const FloLayout layout = checkFloHeader(bytes, bytes.size(), name);
  FlowField flow;
  flow.allocate(layout.width, layout.height, false);
  const uint8_t* data = bytes.data() + kFloHeaderBytes;
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const float u = loadF32(data + 8 * k, true), v = loadF32(data + 8 * k + 4, true);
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

// ---- .npy ----------------------------------------------------------------------------------------

FlowField parseNpy(std::span<const uint8_t> bytes, const std::string& name) {
  const NpyLayout layout = checkNpyHeader(bytes, bytes.size(), name);
  FlowField flow;
  flow.allocate(layout.width, layout.height, false);
  const uint8_t* data = bytes.data() + layout.dataOffset;
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    flow.u[k] = loadF32(data + 8 * k, true);
    flow.v[k] = loadF32(data + 8 * k + 4, true);
  }
  return flow;
}

std::vector<uint8_t> encodeNpy(const FlowField& flow) {
  checkWritable(flow, "<.npy>");
  std::string dict = fmt::format("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}, 2), }}",
                                 flow.height, flow.width);
  // numpy pads with spaces so that magic + version + length + dict + '\n' is a multiple of 64.
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict.push_back('\n');
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0,
                              uint8_t(dict.size() & 0xFF), uint8_t(dict.size() >> 8)};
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

// ---- .pfm ----------------------------------------------------------------------------------------

FlowField parsePfm(std::span<const uint8_t> bytes, const std::string& name) {
  const PfmLayout layout = checkPfmHeader(bytes.first(std::min<size_t>(bytes.size(), kPfmMaxHeaderBytes)),
                                          bytes.size(), name);
  FlowField flow;
  flow.allocate(layout.width, layout.height, false);
  const uint8_t* data = bytes.data() + layout.dataOffset;
  const size_t stride = 4 * size_t(layout.channels);
  for (int fileRow = 0; fileRow < layout.height; ++fileRow) {
    const size_t row = size_t(layout.height - 1 - fileRow);  // PFM rows are stored bottom-to-top
    const uint8_t* src = data + size_t(fileRow) * size_t(layout.width) * stride;
    for (int i = 0; i < layout.width; ++i) {
      const size_t k = row * size_t(layout.width) + size_t(i);
      flow.u[k] = loadF32(src + stride * size_t(i), layout.littleEndian);
      flow.v[k] = loadF32(src + stride * size_t(i) + 4, layout.littleEndian);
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

// ---- KITTI PNG -----------------------------------------------------------------------------------

namespace {
constexpr double kKittiScale = 64.0;    // KITTI devkit: flow = (value − 2^15) / 64
constexpr double kKittiOffset = 32768.0;

uint16_t encodeKittiValue(float flow) {
  const double value = std::nearbyint(double(flow) * kKittiScale + kKittiOffset);
  return uint16_t(std::clamp(value, 0.0, 65535.0));
}
}  // namespace

FlowField readKittiPng(const std::string& path) {
  fileSizeOf(path);
  auto input = OIIO::ImageInput::open(path);
  if (!input) throw InputError(path, "PNG", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  if (std::string(input->format_name()) != "png")
    throw InputError(path, "format", fmt::format("is a '{}' image; KITTI flow is a PNG", input->format_name()));
  checkImageSize(path, "width", spec.width, "height", spec.height);
  if (spec.nchannels != 3)
    throw InputError(path, "channels", fmt::format("{} channels; a KITTI flow PNG has 3 (u, v, valid)", spec.nchannels));
  if (spec.format != OIIO::TypeDesc::UINT16)
    throw InputError(path, "bit depth",
                     fmt::format("pixel type {}; a KITTI flow PNG is 16-bit (uint16)", spec.format.c_str()));
  FlowField flow;
  flow.allocate(spec.width, spec.height, false);
  std::vector<uint16_t> pixels(3 * flow.pixelCount());
  // Row by row: read_image() would allocate a fixed 64 MiB scratch buffer inside OpenImageIO.
  for (int y = 0; y < spec.height; ++y)
    if (!input->read_scanline(spec.y + y, spec.z, OIIO::TypeDesc::UINT16,
                              pixels.data() + 3 * size_t(y) * size_t(spec.width)))
      throw InputError(path, fmt::format("pixels (row {})", y), "cannot decode PNG: " + input->geterror());
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    if (pixels[3 * k + 2] == 0) continue;  // invalid: stays NaN
    flow.u[k] = float((double(pixels[3 * k]) - kKittiOffset) / kKittiScale);
    flow.v[k] = float((double(pixels[3 * k + 1]) - kKittiOffset) / kKittiScale);
  }
  return flow;
}

void writeKittiPng(const std::string& path, const FlowField& flow) {
  checkWritable(flow, path);
  std::vector<uint16_t> pixels(3 * flow.pixelCount());
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const bool valid = std::isfinite(flow.u[k]) && std::isfinite(flow.v[k]);
    pixels[3 * k] = valid ? encodeKittiValue(flow.u[k]) : uint16_t(kKittiOffset);
    pixels[3 * k + 1] = valid ? encodeKittiValue(flow.v[k]) : uint16_t(kKittiOffset);
    pixels[3 * k + 2] = valid ? 1 : 0;
  }
  AtomicOutput output(path);
  // The format is named explicitly rather than taken from the (temporary) file name.
  auto out = OIIO::ImageOutput::create("png");
  if (!out) throw RuntimeFailure("OpenImageIO has no PNG writer: " + OIIO::geterror());
  const OIIO::ImageSpec spec(flow.width, flow.height, 3, OIIO::TypeDesc::UINT16);
  if (!out->open(output.tempPath(), spec) ||
      !out->write_image(OIIO::TypeDesc::UINT16, pixels.data()) || !out->close())
    throw RuntimeFailure(fmt::format("{}: writing PNG failed: {}", path, out->geterror()));
  output.commit();
}

// ---- EXR and dispatch ----------------------------------------------------------------------------

void writeFlowExr(const std::string& path, const FlowExrContent& content) { writeExr(path, content, true); }

FlowExrContent readFlowExr(const std::string& path) {
  ExrRequest request;
  request.allModels = true;
  request.motion = true;
  return readExr(path, request);
}

FlowField readFlowFile(const std::string& path, const std::string& exrModel) {
  const std::string ext = lowerExtension(path);
  if (ext == ".exr") {
    ExrRequest request;
    request.model = exrModel;
    return readExr(path, request).gt;
  }
  if (!exrModel.empty())
    throw InputError(path, "model", fmt::format("model '{}' can only be chosen in a flow EXR", exrModel));
  if (ext == ".flo") return readFlo(path);
  if (ext == ".png") return readKittiPng(path);
  if (ext == ".npy") return readNpy(path);
  if (ext == ".pfm") return readPfm(path);
  unsupportedExtension(path, ext);
}

void writeFlowFile(const std::string& path, const FlowField& flow) {
  const std::string ext = lowerExtension(path);
  if (ext == ".exr") {
    FlowExrContent content;
    content.gt = flow;
    writeExr(path, content, false);
  } else if (ext == ".flo") {
    writeFlo(path, flow);
  } else if (ext == ".png") {
    writeKittiPng(path, flow);
  } else if (ext == ".npy") {
    writeNpy(path, flow);
  } else if (ext == ".pfm") {
    writePfm(path, flow);
  } else {
    unsupportedExtension(path, ext);
  }
}

}  // namespace warpcheck
