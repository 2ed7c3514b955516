#pragma once
/// Warped images as the judged warp (`warpcheck validate --images CDIR`,
/// docs/validate-your-warp.md "Warped images").
#include <warpcheck/validate/warps/warp.h>

#include <memory>
#include <string>
#include <vector>

namespace warpcheck {

/// The one reader of warped images, for every form that judges images (`--images`, `--command
/// --out-kind image`, docs/validate-your-warp.md "Warped images"): any format OpenImageIO reads
/// (raytrace/io/image_io.h readImageFloat: regular files only, size caps, header checked before
/// the pixels are allocated), as linear-light RGB or RGBA.
/// Size: with `expectedWidth` > 0, a header of another size is ImageSizeMismatch (an InputError),
/// before any pixel is decoded.
/// Colour: channels R, G, B when the file names them, else the first three non-alpha ones; one
/// (or two: grey + alpha) channels are grey. Colours are as stored (an unassociated alpha is not
/// multiplied in). Alpha: the file's alpha channel, if any, copied as read (never converted);
/// the metrics take alpha < 0.5 as a hole and nothing else from it.
/// Linear light, by what the file says (OpenImageIO "oiio:ColorSpace"):
///  - "sRGB", and integer files (8/16-bit unsigned or signed, PNG, JPEG, TIFF, …) that say
///    nothing: the sRGB transfer function (IEC 61966-2-1: c ≤ 0.04045 ? c / 12.92 :
///    ((c + 0.055) / 1.055)^2.4) of c = code / max (max 255, 65535; 32767 for int16, so negative
///    codes decode below 0 and are clamped by the metrics);
///  - "Rec709" (OpenImageIO's tag for Netpbm PPM/PGM): the BT.709 inverse OETF;
///  - a stated gamma ("GammaCorrected", PNG gAMA): c^gamma;
///  - "Linear" (or lin_*) files and float files (EXR, float TIFF, HDR) that say nothing: as
///    stored.
/// The decode is computed in double and rounded once to float32 (WarpedImage holds floats).
/// Another colour space is an InputError naming it. Unreadable or truncated files are
/// InputErrors.
WarpedImage readWarpedImage(const std::string& file, int expectedWidth = 0,
                            int expectedHeight = 0);

/// Warped images `dir/BBBBBB-KKKKKK.<ext>` for every extension OpenImageIO reads
/// (case-insensitive), each the base frame's colour warped to the target view (readWarpedImage).
/// A pair without a file is missing; a file that cannot be read is failed; two files for one
/// pair are an InputError (prepare) naming both.
std::unique_ptr<Warp> makeImageDirWarp(const std::string& dir);

/// The file extensions (lower case, with the dot) that OpenImageIO reads here, sorted.
std::vector<std::string> readableImageExtensions();

}  // namespace warpcheck
