#include <warpcheck/raytrace/io/image_io.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/io/library_stderr.h>

namespace warpcheck {

namespace {

void checkWriteSize(int width, int height, int channels) {
  if (width < 1 || height < 1 || channels < 1 || channels > kMaxImageChannels) {
    throw RuntimeFailure(fmt::format("image writer: bad size {}x{}x{}", width, height, channels));
  }
}

// PNG encoding (zlib level 2, the "sub" row filter for every row) instead of libpng's default
// (level 6, a filter chosen per row by trying all five): 3x faster on the report's images for
// sizes within a few per cent (docs/report-notes.md). Other formats ignore "png:" attributes.
constexpr int kPngCompressionLevel = 2;
constexpr int kPngFilterSub = 0x10;  // libpng's PNG_FILTER_SUB

/// Writes through a temporary file so that a failed or killed write leaves no final file.
void writeImage(const std::string& path, int width, int height, int channels,
                OIIO::TypeDesc sourceType, const void* pixels, OIIO::TypeDesc storage) {
  checkWriteSize(width, height, channels);
  AtomicOutput out(path);
  auto writer = OIIO::ImageOutput::create(out.tempPath());
  if (!writer) {
    throw InputError(path, "",
                     fmt::format("no image format for this file extension: {}", OIIO::geterror()));
  }
  OIIO::ImageSpec spec(width, height, channels, storage);
  spec.attribute("png:compressionLevel", kPngCompressionLevel);
  spec.attribute("png:filter", kPngFilterSub);
  if (!writer->open(out.tempPath(), spec) || !writer->write_image(sourceType, pixels) ||
      !writer->close()) {
    throw RuntimeFailure(fmt::format("cannot write image {}: {}", path, writer->geterror()));
  }
  writer.reset();
  out.commit();
}

}  // namespace

void writeImage8(const std::string& path, int width, int height, int channels,
                 const uint8_t* pixels) {
  writeImage(path, width, height, channels, OIIO::TypeDesc::UINT8, pixels, OIIO::TypeDesc::UINT8);
}

void writeImage16(const std::string& path, int width, int height, int channels,
                  const uint16_t* pixels) {
  writeImage(path, width, height, channels, OIIO::TypeDesc::UINT16, pixels, OIIO::TypeDesc::UINT16);
}

namespace {

/// Colours as stored: without the hint OpenImageIO multiplies an unassociated alpha into them.
OIIO::ImageSpec readConfig() {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  return config;
}

/// Reads the first subimage of an open image; `name` names it in messages. A positive expected
/// size is compared with the header's before anything is decoded.
ImageFloat readOpenedImage(OIIO::ImageInput& in, const std::string& name, int expectedWidth,
                           int expectedHeight) {
  const OIIO::ImageSpec& spec = in.spec();
  const long long w = spec.width, h = spec.height;
  if (expectedWidth > 0 && (w != expectedWidth || h != expectedHeight)) {
    throw ImageSizeMismatch(name, w, h, expectedWidth, expectedHeight);
  }
  checkImageSize(name, "width", w, "height", h);
  if (spec.nchannels < 1 || spec.nchannels > kMaxImageChannels || spec.depth > 1) {
    throw InputError(name, "header",
                     fmt::format("{} channels (depth {}) outside 1..{} channels, 2D",
                                 spec.nchannels, spec.depth, kMaxImageChannels));
  }
  ImageFloat image{int(w), int(h), spec.nchannels, {}};
  image.pixels.resize(size_t(w) * size_t(h) * size_t(spec.nchannels));
  if (!in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data())) {
    throw InputError(name, "", fmt::format("corrupt or truncated image: {}", in.geterror()));
  }
  in.close();
  image.colorSpace = spec.get_string_attribute("oiio:ColorSpace");
  image.gamma = spec.get_float_attribute("oiio:Gamma", 0.0f);
  image.channelNames = spec.channelnames;
  image.alphaChannel = spec.alpha_channel;
  if (!spec.format.is_floating_point()) {
    image.integerSigned = spec.format.is_signed();
    image.integerMax = std::ldexp(1.0, int(spec.format.size()) * 8 - int(image.integerSigned)) - 1.0;
  }
  return image;
}

ImageFloat readImageFloatUncaught(const std::string& path, int expectedWidth, int expectedHeight) {
  checkInputFile(path, kMaxImageFileBytes);  // no FIFO or device reaches OpenImageIO
  const OIIO::ImageSpec config = readConfig();
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw InputError(path, "", fmt::format("cannot read image: {}", OIIO::geterror()));
  return readOpenedImage(*in, path, expectedWidth, expectedHeight);
}

ImageFloat readImageFloatMemoryUncaught(std::string_view bytes, const std::string& name,
                                        const std::string& formatHint) {
  if (bytes.size() > kMaxImageFileBytes) {
    throw InputError(name, "",
                     fmt::format("{} bytes of image data, above the cap of {} bytes", bytes.size(),
                                 kMaxImageFileBytes));
  }
  // OpenImageIO picks the reader by the name's extension and falls back to trying every
  // reader that can read from memory.
  std::string hint = formatHint;
  std::erase_if(hint, [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); });
  const std::string proxyName = "memory." + (hint.empty() ? std::string("png") : hint);
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  // No config here: with one, OpenImageIO 2.4 no longer reads through the proxy ("could not
  // open memory.png"). Embedded textures are colour only; their alpha is not read.
  auto in = OIIO::ImageInput::open(proxyName, nullptr, &reader);
  if (!in) throw InputError(name, "", fmt::format("cannot read image: {}", OIIO::geterror()));
  return readOpenedImage(*in, name, 0, 0);
}

}  // namespace

ImageSizeMismatch::ImageSizeMismatch(const std::string& file, long long fileWidth,
                                     long long fileHeight, int expectedWidth, int expectedHeight)
    : InputError(file, "size",
                 fmt::format("{}x{} does not match the dataset's {}x{}", fileWidth, fileHeight,
                             expectedWidth, expectedHeight)),
      width(fileWidth), height(fileHeight) {}

ImageFloat readImageFloat(const std::string& path, int expectedWidth, int expectedHeight) {
  LibraryStderr library;  // libpng prints its own line: fold it into the one error line
  try {
    return readImageFloatUncaught(path, expectedWidth, expectedHeight);
  } catch (const ImageSizeMismatch&) {
    throw;
  } catch (const InputError& e) {
    throw InputError(e.file(), e.where(), withLibraryText(e.whatPart(), library.take()));
  }
}

ImageFloat readImageFloatMemory(std::string_view bytes, const std::string& name,
                                const std::string& formatHint) {
  LibraryStderr library;
  try {
    return readImageFloatMemoryUncaught(bytes, name, formatHint);
  } catch (const InputError& e) {
    throw InputError(e.file(), e.where(), withLibraryText(e.whatPart(), library.take()));
  }
}

float srgbToLinear(double encoded) {
  if (!(encoded > 0.0)) return 0.0f;  // also NaN
  if (encoded >= 1.0) return 1.0f;
  return float(encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4));
}

uint8_t linearToSrgb8(float linear) {
  if (!(linear > 0.0f)) return 0;  // also NaN
  if (linear >= 1.0f) return 255;
  const double c = linear;
  const double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return uint8_t(std::lround(std::clamp(encoded, 0.0, 1.0) * 255.0));
}

void writePngPreview(const std::string& path, const Frame& frame) {
  const size_t n = frame.pixelCount();
  if (frame.depth.size() != n || (!frame.rgb.empty() && frame.rgb.size() != 3 * n)) {
    throw RuntimeFailure("writePngPreview: frame buffers do not match its size");
  }
  std::vector<uint8_t> pixels(3 * n);
  if (!frame.rgb.empty()) {
    std::transform(frame.rgb.begin(), frame.rgb.end(), pixels.begin(), linearToSrgb8);
  } else {
    float nearest = std::numeric_limits<float>::infinity();
    for (float z : frame.depth)
      if (z > 0 && std::isfinite(z)) nearest = std::min(nearest, z);
    for (size_t k = 0; k < n; ++k) {
      const float z = frame.depth[k];
      const bool hit = z > 0 && std::isfinite(z);
      const uint8_t grey = hit ? uint8_t(std::lround(255.0 * double(nearest) / double(z))) : 0;
      pixels[3 * k] = pixels[3 * k + 1] = pixels[3 * k + 2] = grey;
    }
  }
  writeImage8(path, frame.width, frame.height, 3, pixels.data());
}

}  // namespace warpcheck
