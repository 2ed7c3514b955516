#pragma once
/// Non-EXR images through OpenImageIO: the 8-bit PNG preview of a frame and generic writers
/// (reports' heatmaps, KITTI 16-bit flow PNGs) and a reader, all with the project's rules:
/// outputs are atomic (atomic_file.h, docs/design.md §8), inputs are size-checked, and failures are
/// InputError (bad input or output location) or RuntimeFailure (a failed write). The file
/// format follows the path's extension (.png, .tif, .exr, .jpg, ...).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/frame.h>

namespace warpcheck {

/// Interleaved, row-major, top row first: pixel (i, j) channel c at (j * width + i) * channels + c.
void writeImage8(const std::string& path, int width, int height, int channels,
                 const uint8_t* pixels);
void writeImage16(const std::string& path, int width, int height, int channels,
                  const uint16_t* pixels);

/// An image read as float samples (integer formats are normalised: unsigned codes to [0, 1] as
/// value / 255 or value / 65535, signed ones as value / 32767, exactly invertible with a round to
/// nearest). Colours are as stored: an unassociated alpha channel (PNG, TIFF ExtraSamples = 2) is
/// not multiplied into them (OpenImageIO's "oiio:UnassociatedAlpha" read hint).
struct ImageFloat {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  ///< interleaved as above
  /// What the file says about its samples (for readers that convert to linear light):
  /// OpenImageIO's "oiio:ColorSpace" ("sRGB", "Linear", "GammaCorrected", …; "" when the file
  /// says nothing) and "oiio:Gamma" (0 when absent), the channel names, the alpha channel
  /// (-1 when none) and, for files of integer samples (normalised as above), the largest code
  /// (255, 65535, 32767 for int16; 0 for float files) and whether codes are signed, so that a
  /// reader can recover code / max exactly (OpenImageIO's float multiply can be one ulp off it).
  std::string colorSpace;
  float gamma = 0;
  std::vector<std::string> channelNames;
  int alphaChannel = -1;
  double integerMax = 0;
  bool integerSigned = false;
};

/// Thrown by readImageFloat when the header's size differs from the expected one: checked from
/// the header, before any pixel is decoded (a 8192² PNG of zeros costs nothing to refuse).
class ImageSizeMismatch : public InputError {
 public:
  ImageSizeMismatch(const std::string& file, long long fileWidth, long long fileHeight,
                    int expectedWidth, int expectedHeight);
  long long width, height;
};

/// Reads the first subimage of any OpenImageIO format. Unreadable, truncated or corrupt files
/// and sizes above kMaxImageSide / kMaxImagePixels (or more than kMaxImageChannels channels)
/// are InputErrors naming the file. With `expectedWidth` > 0 the header's size must be
/// expectedWidth × expectedHeight, else ImageSizeMismatch (before the caps and any decoding).
ImageFloat readImageFloat(const std::string& path, int expectedWidth = 0, int expectedHeight = 0);
inline constexpr int kMaxImageChannels = 16;

/// readImageFloat for an image held in memory (a texture embedded in a mesh file): `bytes` of
/// at most kMaxImageFileBytes in any format OpenImageIO reads from memory (PNG, JPEG, …;
/// `formatHint` is a file extension such as "png", "jpg", or empty), `name` names it in
/// messages.
ImageFloat readImageFloatMemory(std::string_view bytes, const std::string& name,
                                const std::string& formatHint);

/// sRGB decoding (the EOTF of IEC 61966-2-1) of an encoded value in [0, 1] to linear light:
/// c / 12.92 up to 0.04045, ((c + 0.055) / 1.055)^2.4 above; clamped to [0, 1], NaN maps to 0.
float srgbToLinear(double encoded);

/// sRGB transfer function (IEC 61966-2-1) of a linear value, clamped to [0, 1], as 8 bits
/// rounded to nearest; NaN maps to 0.
uint8_t linearToSrgb8(float linear);

/// 8-bit sRGB RGB preview of a frame. Frames with RGB show it (linearToSrgb8); depth-only
/// frames show inverse depth nearest/Z in grey (1 at the nearest hit, towards 0 far away,
/// 0 for sky), so the preview needs no scene-dependent range.
void writePngPreview(const std::string& path, const Frame& frame);

}  // namespace warpcheck
