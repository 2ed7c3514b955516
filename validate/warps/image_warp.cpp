#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/warps/image_warp.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

namespace warpcheck {

namespace fs = std::filesystem;

namespace {

std::string lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

enum class Transfer { kLinear, kSrgb, kRec709, kGamma };

/// How the file's samples become linear light (see readWarpedImage).
Transfer transferOf(const ImageFloat& image, const std::string& file) {
  const std::string space = lowercase(image.colorSpace);
  if (space.empty()) return image.integerMax > 0 ? Transfer::kSrgb : Transfer::kLinear;
  if (space == "srgb" || space == "srgb_texture" || space == "srgb_rec709_scene") {
    return Transfer::kSrgb;
  }
  if (space == "rec709") return Transfer::kRec709;  // OpenImageIO's name for Netpbm's curve
  if (space.find("linear") != std::string::npos || space.rfind("lin_", 0) == 0) {
    return Transfer::kLinear;
  }
  if ((space == "gammacorrected" || space.rfind("gamma", 0) == 0) && image.gamma > 0 &&
      std::isfinite(image.gamma)) {
    return Transfer::kGamma;
  }
  throw InputError(file, "oiio:ColorSpace",
                   fmt::format("colour space '{}' (gamma {}) is not one warpcheck converts to "
                               "linear light (sRGB, Rec709, linear, or a positive gamma)",
                               image.colorSpace, image.gamma));
}

/// sRGB decoding, IEC 61966-2-1:1999 §5.2 (the inverse of linearToSrgb8 in image_io.h).
float srgbToLinear(double v) {
  return float(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

/// ITU-R BT.709-6 §1.2 inverse OETF: V < 4.5 × 0.018 ? V / 4.5 : ((V + 0.099) / 1.099)^(1/0.45).
float rec709ToLinear(double v) {
  return float(v < 0.081 ? v / 4.5 : std::pow((v + 0.099) / 1.099, 1.0 / 0.45));
}

/// Which source channel feeds each of R, G, B: named R, G, B first, else the first three
/// non-alpha channels, grey replicated.
std::array<int, 3> colourChannels(const ImageFloat& image) {
  std::array<int, 3> rgb{-1, -1, -1};
  const char* names[] = {"R", "G", "B"};
  for (int c = 0; c < 3; ++c) {
    const auto& n = image.channelNames;
    const auto it = std::find(n.begin(), n.end(), names[c]);
    if (it != n.end()) rgb[size_t(c)] = int(it - n.begin());
  }
  if (rgb[0] >= 0 && rgb[1] >= 0 && rgb[2] >= 0) return rgb;
  std::vector<int> colour;
  for (int c = 0; c < image.channels; ++c) {
    if (c != image.alphaChannel) colour.push_back(c);
  }
  if (colour.size() >= 3) return {colour[0], colour[1], colour[2]};
  const int grey = colour.empty() ? 0 : colour[0];
  return {grey, grey, grey};
}

/// The linear value of an encoded one (see readWarpedImage).
float decode(double v, Transfer transfer, double gamma) {
  return transfer == Transfer::kSrgb     ? srgbToLinear(v)
         : transfer == Transfer::kRec709 ? rec709ToLinear(v)
         : transfer == Transfer::kGamma  ? float(std::pow(v, gamma))
                                         : float(v);
}

/// For files of 8- or 16-bit codes (signed or not), the linear value of every code, from the
/// lowest (0, or −(max + 1) when signed) up: a table lookup instead of a pow per sample
/// (decoding a PNG costs about as much as reading it otherwise); empty for others.
struct DecodeTable {
  std::vector<float> values;
  long lowest = 0;
};
DecodeTable decodeTable(const ImageFloat& image, Transfer transfer) {
  DecodeTable table;
  if (!(image.integerMax > 0 && image.integerMax <= 65535)) return table;
  table.lowest = image.integerSigned ? -long(image.integerMax) - 1 : 0;
  table.values.resize(size_t(long(image.integerMax) - table.lowest + 1));
  for (size_t k = 0; k < table.values.size(); ++k) {
    const double code = double(long(k) + table.lowest);
    table.values[k] = decode(code / image.integerMax, transfer, double(image.gamma));
  }
  return table;
}

}  // namespace

WarpedImage readWarpedImage(const std::string& file, int expectedWidth, int expectedHeight) {
  const ImageFloat image = readImageFloat(file, expectedWidth, expectedHeight);
  const Transfer transfer = transferOf(image, file);
  const DecodeTable table = decodeTable(image, transfer);
  const long highest = table.lowest + long(table.values.size()) - 1;
  const std::array<int, 3> rgb = colourChannels(image);
  const bool alpha = image.alphaChannel >= 0 && image.alphaChannel < image.channels;
  WarpedImage out;
  out.width = image.width;
  out.height = image.height;
  out.channels = alpha ? 4 : 3;
  const size_t n = size_t(image.width) * size_t(image.height);
  out.pixels.resize(n * size_t(out.channels));
  for (size_t k = 0; k < n; ++k) {
    const float* src = &image.pixels[k * size_t(image.channels)];
    float* dst = &out.pixels[k * size_t(out.channels)];
    for (size_t c = 0; c < 3; ++c) {
      const float v = src[rgb[c]];
      // Integer codes exactly (the normalised float can be an ulp off code / max).
      dst[c] = table.values.empty()
                   ? decode(double(v), transfer, double(image.gamma))
                   : table.values[size_t(std::clamp(std::lround(double(v) * image.integerMax),
                                                    table.lowest, highest) -
                                         table.lowest)];
    }
    if (alpha) dst[3] = src[image.alphaChannel];
  }
  return out;
}

std::vector<std::string> readableImageExtensions() {
  // "tiff:tif,tiff;jpeg:jpg,jpe,jpeg;…" (OpenImageIO's global "extension_list" attribute).
  std::vector<std::string> exts;
  std::stringstream formats(OIIO::get_string_attribute("extension_list"));
  std::string format;
  while (std::getline(formats, format, ';')) {
    const size_t colon = format.find(':');
    std::stringstream list(colon == std::string::npos ? "" : format.substr(colon + 1));
    std::string ext;
    while (std::getline(list, ext, ',')) {
      if (!ext.empty()) exts.push_back("." + lowercase(ext));
    }
  }
  std::sort(exts.begin(), exts.end());
  exts.erase(std::unique(exts.begin(), exts.end()), exts.end());
  return exts;
}

namespace {

class ImageDirWarp : public Warp {
 public:
  explicit ImageDirWarp(std::string dir) : dir_(std::move(dir)) {
    while (dir_.size() > 1 && dir_.back() == '/') dir_.pop_back();
    std::error_code ec;
    if (!fs::is_directory(dir_, ec)) throw InputError(dir_, "--images", "is not a directory");
  }

  std::string name() const override {
    const std::string n = fs::path(dir_).filename().string();
    return n.empty() || n == "." || n == ".." ? "images" : n;
  }
  std::string description() const override { return fmt::format("warped images from {}", dir_); }
  WarpProduct product() const override { return WarpProduct::kImage; }

  /// One scan of the directory: for every stem the one file with an image extension; a second
  /// one is an InputError naming both (as the flow candidate directory).
  void prepare(const DatasetIndex& dataset) override {
    (void)dataset;
    files_ = pairFilesInDirectory(dir_, readableImageExtensions(), "--images", "warped images");
  }

  WarpOutput warp(const WarpInput& input) const override {
    WarpOutput out;
    const std::string stem = fmt::format("{:06d}-{:06d}", input.base, input.target);
    const auto it = files_.find(stem);
    if (it == files_.end()) {
      out.status = WarpStatus::kMissing;
      out.message = fmt::format("no {}/{}.<image extension>", dir_, stem);
      return out;
    }
    out.file = dir_ + "/" + it->second;
    try {
      out.image = readWarpedImage(out.file, input.intrinsics.width, input.intrinsics.height);
    } catch (const ImageSizeMismatch&) {
      throw;  // a file of another size is bad input: exit 2 (docs/validate-your-warp.md)
    } catch (const InputError& e) {
      out.status = WarpStatus::kFailed;
      out.message = e.what();
      return out;
    }
    out.status = WarpStatus::kOk;
    return out;
  }

 private:
  std::string dir_;
  std::map<std::string, std::string> files_;  ///< stem → file name
};

}  // namespace

std::unique_ptr<Warp> makeImageDirWarp(const std::string& dir) {
  return std::make_unique<ImageDirWarp>(dir);
}

}  // namespace warpcheck
