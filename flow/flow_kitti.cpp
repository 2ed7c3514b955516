#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_formats.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/library_stderr.h>

namespace warpcheck {

using namespace flowio;

namespace {
constexpr double kKittiScale = 64.0;  // KITTI devkit: flow = (value − 2^15) / 64
constexpr double kKittiOffset = 32768.0;

uint16_t encodeKittiValue(float flow) {
  const double value = std::nearbyint(double(flow) * kKittiScale + kKittiOffset);
  return uint16_t(std::clamp(value, 0.0, 65535.0));
}
}  // namespace

namespace {

FlowField readKittiPngUncaught(const std::string& path) {
  auto input = OIIO::ImageInput::open(path);
  if (!input) throw InputError(path, "PNG", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  if (std::string(input->format_name()) != "png")
    throw InputError(path, "format",
                     fmt::format("is a '{}' image; KITTI flow is a PNG", input->format_name()));
  checkImageSize(path, "width", spec.width, "height", spec.height);
  if (spec.nchannels != 3)
    throw InputError(
        path, "channels",
        fmt::format("{} channels; a KITTI flow PNG has 3 (u, v, valid)", spec.nchannels));
  if (spec.format != OIIO::TypeDesc::UINT16)
    throw InputError(
        path, "bit depth",
        fmt::format("pixel type {}; a KITTI flow PNG is 16-bit (uint16)", spec.format.c_str()));
  FlowField flow;
  flow.allocate(spec.width, spec.height, WithMask::kNo);
  std::vector<uint16_t> pixels(3 * flow.pixelCount());
  // Row by row: read_image() would allocate a fixed 64 MiB scratch buffer inside OpenImageIO.
  for (int y = 0; y < spec.height; ++y)
    if (!input->read_scanline(spec.y + y, spec.z, OIIO::TypeDesc::UINT16,
                              pixels.data() + 3 * size_t(y) * size_t(spec.width)))
      throw InputError(path, fmt::format("pixels (row {})", y),
                       "cannot decode PNG: " + input->geterror());
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    if (pixels[3 * k + 2] == 0) continue;  // invalid: stays NaN
    flow.u[k] = float((double(pixels[3 * k]) - kKittiOffset) / kKittiScale);
    flow.v[k] = float((double(pixels[3 * k + 1]) - kKittiOffset) / kKittiScale);
  }
  return flow;
}

}  // namespace

FlowField readKittiPng(const std::string& path) {
  fileSizeOf(path);
  LibraryStderr library;  // libpng prints its own line: fold it into the one error line
  try {
    return readKittiPngUncaught(path);
  } catch (const InputError& e) {
    throw InputError(e.file(), e.where(), withLibraryText(e.whatPart(), library.take()));
  }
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

}  // namespace warpcheck
