#pragma once
/// Warped images as the judged warp (`warpcheck validate --images CDIR`,
/// docs/validate-your-warp.md "Warped images").
#include <warpcheck/validate/warps/warp.h>

#include <memory>
#include <string>
#include <vector>

namespace warpcheck {

/// Reads a warped image of any format OpenImageIO reads (raytrace/io/image_io.h readImageFloat:
/// regular files only, size caps, header checked before the pixels are allocated) as linear-light
/// RGB or RGBA. Colour: channels R, G, B when the file names them, else the first three; one
/// (or two: grey + alpha) channels are grey. Alpha: the file's alpha channel, if any.
/// Linear light: files whose colour space (OpenImageIO "oiio:ColorSpace") is sRGB — and integer
/// files (8/16-bit PNG, JPEG, TIFF, …) that state none — are decoded with the sRGB transfer
/// function (IEC 61966-2-1: c ≤ 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055)^2.4); a stated
/// gamma ("GammaCorrected", PNG gAMA) decodes as c^gamma; "Linear" files and float files (EXR,
/// float TIFF, HDR) that state none are taken as linear. Alpha is never converted. Another
/// colour space is an InputError naming it. Unreadable or truncated files are InputErrors.
WarpedImage readWarpedImage(const std::string& file);

/// Warped images `dir/BBBBBB-KKKKKK.<ext>` for every extension OpenImageIO reads
/// (case-insensitive), each the base frame's colour warped to the target view (readWarpedImage).
/// A pair without a file is missing; a file that cannot be read is failed; two files for one
/// pair are an InputError (prepare) naming both.
std::unique_ptr<Warp> makeImageDirWarp(const std::string& dir);

/// The file extensions (lower case, with the dot) that OpenImageIO reads here, sorted.
std::vector<std::string> readableImageExtensions();

}  // namespace warpcheck
