#pragma once
/// Flow file I/O (docs/design.md §5): the warpcheck flow EXR contract and the interop formats
/// Middlebury `.flo`, KITTI 16-bit PNG, numpy `.npy` and `.pfm`.
///
/// In memory every format maps to a FlowField (flow_field.h, docs/design.md §2: target − source in
/// pixels at the source pixel, u then v, row 0 at the top). "Unknown" flow is NaN in both u and v.
///
/// Reliability (docs/design.md §8): every header is checked before anything is allocated — width and
/// height in [1, kMaxImageSide], width·height ≤ kMaxImagePixels (raytrace/render/camera.h), and the
/// body size must equal the file size exactly. Every rejection is an InputError naming the file,
/// the header field and the bad value. Every writer goes through AtomicOutput (temporary name +
/// rename, raytrace/io/atomic_file.h), so no truncated file is left under a final name.
///
/// The byte-level parsers take a memory buffer so the fuzz targets (tests/fuzz) need no files.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <warpcheck/flow/flow_field.h>

namespace warpcheck {

// ---------------------------------------------------------------------------------------------
// warpcheck flow EXR (contract, docs/design.md §5)
// ---------------------------------------------------------------------------------------------

/// Channel names of the flow EXR. Per-model channels are `flow.<model>.u` / `flow.<model>.v`.
inline constexpr const char* kFlowChannelU = "flow.u";
inline constexpr const char* kFlowChannelV = "flow.v";
inline constexpr const char* kMaskChannel = "mask";
/// `object` (UINT): the base pixel's object, as the frame EXR's (raytrace/io/exr_io.h).
inline constexpr const char* kFlowObjectChannel = "object";
inline constexpr const char* kSceneFlowChannels[3] = {"scene_flow.x", "scene_flow.y", "scene_flow.z"};
inline constexpr const char* kBackwardU = "backward.u";
inline constexpr const char* kBackwardV = "backward.v";
inline constexpr const char* kBackwardMask = "backward.mask";

/// Header attribute names of the flow EXR (same style as the frame EXR, raytrace/io/exr_io.h).
/// p and p0 are the six motion parameters in docs/design.md §3 order (Tx, Ty, Tz, Ωx, Ωy, Ωz);
/// OpenEXR has no double-vector attribute, so each is stored as two V3d (three doubles)
/// attributes: `<name>.T` = (Tx, Ty, Tz) and `<name>.Omega` = (Ωx, Ωy, Ωz).
inline constexpr const char* kAttrBaseFrame = "baseFrame";       ///< int
inline constexpr const char* kAttrTargetFrame = "targetFrame";   ///< int
inline constexpr const char* kAttrPT = "p.T";                    ///< V3d
inline constexpr const char* kAttrPOmega = "p.Omega";            ///< V3d
inline constexpr const char* kAttrP0T = "p0.T";                  ///< V3d
inline constexpr const char* kAttrP0Omega = "p0.Omega";          ///< V3d
inline constexpr const char* kAttrConventions = "conventions";   ///< string, conventionsText()
inline constexpr const char* kAttrVersion = "warpcheckVersion";  ///< string, WARPCHECK_VERSION

/// Everything a flow EXR holds.
struct FlowExrContent {
  FlowField gt;  ///< ground truth `flow.u`, `flow.v` and `mask` (mask channel only if non-empty)
  /// `object`: the base pixel's object (Frame::object of the base frame: object index + 1, 0
  /// terrain and trees, 0xFFFFFFFF sky), gt's size. writeFlowExr always writes it, from the
  /// mask (Sky → 0xFFFFFFFF, else 0) when empty; readFlowExr fills it the same way when the
  /// file has no such channel.
  std::vector<uint32_t> object;
  /// `scene_flow.x/.y/.z` (FLOAT, metres, base-camera axes): X' − X of each base pixel's
  /// surface point (0 on the static world, NaN for sky). Written when set (datasets always set
  /// it); read when present.
  std::vector<float> sceneFlowX, sceneFlowY, sceneFlowZ;
  /// `backward.u/.v` (FLOAT, px) and `backward.mask` (UINT, PixelClass): the pair's backward
  /// flow, defined at target pixels, target → base, with the same class rules swapped. Written
  /// when set (gt's size); read when present.
  FlowField backward;
  /// Extra models, e.g. {"di", ...}, {"lf-incremental", ...}: channels `flow.<name>.u/.v`.
  /// Names are [A-Za-z0-9_-]+; each field has gt's size (its mask is not stored).
  std::vector<std::pair<std::string, FlowField>> models;
  int base = 0, target = 0;    ///< frame indices
  std::array<double, 6> p{};   ///< motion parameters base → target (docs/design.md §3 order)
  std::array<double, 6> p0{};  ///< linearization point (docs/design.md §3, paper §4.1)
  /// Filled by readFlowExr from the file (empty if absent); writeFlowExr always writes
  /// conventionsText() and WARPCHECK_VERSION, ignoring these.
  std::string conventions, version;
};

/// Writes a flow EXR (ZIP-compressed scanlines, FLOAT flow channels, UINT mask).
void writeFlowExr(const std::string& path, const FlowExrContent& content);

/// Reads a flow EXR written by writeFlowExr. Requires `flow.u`, `flow.v` and the frame and
/// motion attributes; reads `mask` if present (values must be PixelClass 0..4) and every
/// `flow.<model>.u/.v` pair (sorted by name). `flow.*` channels may be HALF or FLOAT.
FlowExrContent readFlowExr(const std::string& path);

// ---------------------------------------------------------------------------------------------
// Any format, chosen by the (case-insensitive) extension
// ---------------------------------------------------------------------------------------------

/// Reads `.exr`, `.flo`, `.png` (KITTI), `.npy` or `.pfm`. For `.exr` reads `flow.u/.v` and `mask`
/// if present, or with a non-empty `exrModel` the channels `flow.<exrModel>.u/.v` (no mask);
/// the frame/motion attributes are not required. Other formats give an empty mask.
FlowField readFlowFile(const std::string& path, const std::string& exrModel = "");

/// Writes `flow` in the format of `path`'s extension. `.exr` gets the gt channels plus the
/// conventions and version attributes but no frame/motion attributes (use writeFlowExr).
void writeFlowFile(const std::string& path, const FlowField& flow);

// ---------------------------------------------------------------------------------------------
// Middlebury .flo: "PIEH" (float 202021.25 little-endian), int32 width, int32 height, then
// interleaved float32 u, v row-major. A pixel is unknown if |u| > 1e9 or |v| > 1e9 (or either is
// NaN); it reads as NaN in both and NaN/inf in either component is written as 1e10 in both.
// ---------------------------------------------------------------------------------------------

inline constexpr float kFloMagic = 202021.25f;
inline constexpr float kFloUnknownThreshold = 1e9f;
inline constexpr float kFloUnknownValue = 1e10f;

/// Parses a whole `.flo` file held in memory; `name` is the file name used in messages.
FlowField parseFlo(std::span<const uint8_t> bytes, const std::string& name);
std::vector<uint8_t> encodeFlo(const FlowField& flow);
FlowField readFlo(const std::string& path);
void writeFlo(const std::string& path, const FlowField& flow);

// ---------------------------------------------------------------------------------------------
// KITTI 16-bit PNG (KITTI flow devkit): 3 channels uint16, R = u, G = v, B = valid (non-zero =
// valid, as the devkit reads it); flow = (value − 2^15) / 64. Writing rounds flow·64 + 2^15 to
// the nearest integer and clamps to [0, 65535], so the representable range is
// [−512, 511.984375] px with 1/64 px steps (error ≤ 1/128 px inside it); NaN/inf pixels are
// written as value 2^15 with valid = 0 and read back as NaN.
// ---------------------------------------------------------------------------------------------

FlowField readKittiPng(const std::string& path);
void writeKittiPng(const std::string& path, const FlowField& flow);

// ---------------------------------------------------------------------------------------------
// numpy .npy: format version 1.0 or 2.0, header dict exactly {'descr': '<f4', 'fortran_order':
// False, 'shape': (H, W, 2)} (any key order, trailing comma allowed, header ≤ 64 KiB), C order
// float32 little-endian; [..., 0] = u, [..., 1] = v. Written as version 1.0.
// ---------------------------------------------------------------------------------------------

inline constexpr uint32_t kNpyMaxHeaderBytes = 65536;

FlowField parseNpy(std::span<const uint8_t> bytes, const std::string& name);
std::vector<uint8_t> encodeNpy(const FlowField& flow);
FlowField readNpy(const std::string& path);
void writeNpy(const std::string& path, const FlowField& flow);

// ---------------------------------------------------------------------------------------------
// PFM: "PF" (3 channels) or "Pf" (1 channel), whitespace, width, height, scale (negative =
// little-endian, positive = big-endian), one whitespace byte, then float32 rows stored
// BOTTOM-TO-TOP. Flow uses channels 0 (u) and 1 (v) of a "PF" file; "Pf" is rejected. Written
// as "PF" little-endian (scale −1) with channel 2 = 0.
// ---------------------------------------------------------------------------------------------

FlowField parsePfm(std::span<const uint8_t> bytes, const std::string& name);
std::vector<uint8_t> encodePfm(const FlowField& flow);
FlowField readPfm(const std::string& path);
void writePfm(const std::string& path, const FlowField& flow);

}  // namespace warpcheck
