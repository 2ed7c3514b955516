#pragma once
/// OpenEXR I/O: frame EXRs (docs/design.md §5) and a small generic channel writer/reader that the
/// flow EXR format and other tools reuse, so every EXR gets the same size caps, corrupt-file
/// handling and atomic writes (docs/design.md §8).
///
/// Frame EXR contract (scanline, ZIP compression, data window origin (0, 0)):
///   channels   R, G, B  HALF   linear RGB (absent for depth-only frames)
///              Z        FLOAT  camera-space z of the first hit in metres, +inf for sky
///              N.X, N.Y, N.Z  FLOAT  world-space unit normal, 0 for sky (absent without shading)
///              id       UINT   Embree geometry id of the hit, 0xFFFFFFFF for sky
///              object   UINT   the hit's object: index + 1 in scene-file order, 0 terrain and
///                              trees, 0xFFFFFFFF sky (always written)
///   attributes intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy  double, pixels
///                (width and height are the data window's)
///              worldFromCamera   m44d, camera-to-world pose. Stored in Imath's row-vector
///                layout: element [c][r] equals glm's column-major [c][r], so the translation
///                is in [3][0..2] and Imath's `p * M` maps camera points to world points. This
///                is the transpose of the "world_from_camera" rows of camera JSON files.
///              conventions       string, conventionsText() (docs/design.md §2)
///              sceneName         string
///              sceneSeed         string, decimal (keeps all 64 bits)
///              warpcheckVersion  string, WARPCHECK_VERSION of the writer
///              frameIndex        int, -1 when the frame is not part of a sequence
///              timeS             double, seconds
#include <cstdint>
#include <glm/glm.hpp>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <warpcheck/raytrace/render/frame.h>

namespace warpcheck {

/// Writes a frame EXR atomically (temporary file + rename). The frame's buffers must match its
/// size and the camera's intrinsics (RuntimeFailure otherwise: a programming error); an
/// unwritable output location is an InputError.
void writeFrameExr(const std::string& path, const Frame& frame, const FrameMetadata& meta);

/// Name of the frame and flow EXRs' object channel.
inline constexpr const char* kObjectChannel = "object";
/// Frame EXR `mv.u`, `mv.v` (FLOAT): Frame::mvU/mvV, the backward flow to the previous frame.
inline constexpr const char* kMotionVectorU = "mv.u";
inline constexpr const char* kMotionVectorV = "mv.v";

/// The object channel of a scene without objects: 0 where the depth is finite, 0xFFFFFFFF
/// (sky) where it is +inf. Files written before the channel existed read as this.
std::vector<uint32_t> objectFromDepth(std::span<const float> depth);

/// Reads a frame EXR. Z is required; R,G,B (all three), N.X,N.Y,N.Z (all three), id and
/// object are optional: absent RGB/normals leave those buffers empty, an absent id fills
/// kNoGeometry, an absent object is objectFromDepth.
/// With `meta`, the intrinsics and worldFromCamera attributes are required and checked (positive
/// finite focal, rigid pose); the others default when absent. Corrupt, truncated or oversized
/// files and missing or mistyped channels/attributes are InputErrors naming the file and the
/// channel or attribute.
Frame readFrameExr(const std::string& path, FrameMetadata* meta = nullptr);

// ---- generic channel I/O -----------------------------------------------------------------

enum class ExrSampleType { Half, Float, Uint };

/// One channel to write: its name, its type in the file, and a strided view of the source
/// samples (pixel k is at floats[k * stride] or uints[k * stride], row-major, top row first).
/// Half and Float channels read from `floats`, Uint channels from `uints`.
struct ExrChannelOut {
  std::string name;
  ExrSampleType fileType = ExrSampleType::Float;
  const float* floats = nullptr;
  const uint32_t* uints = nullptr;
  size_t stride = 1;
};

/// Header attributes written besides the required ones; keys are attribute names.
struct ExrAttributes {
  std::map<std::string, double> doubles;
  std::map<std::string, int> ints;
  std::map<std::string, std::string> strings;
  std::map<std::string, glm::dmat4> matrices;  ///< m44d, layout as for worldFromCamera above
  std::map<std::string, glm::dvec3> vectors;   ///< v3d (three doubles)
};

/// Writes a scanline EXR (ZIP, lossless) with the given channels and attributes atomically.
/// InputError for an unwritable output location, RuntimeFailure for a failed write.
void writeExrChannels(const std::string& path, int width, int height,
                      const ExrAttributes& attributes, std::span<const ExrChannelOut> channels);

/// One channel to read into caller-owned memory (width * height * stride samples): `floats`
/// for HALF or FLOAT channels (converted to float), `uints` for UINT channels.
struct ExrChannelIn {
  std::string name;
  float* floats = nullptr;
  uint32_t* uints = nullptr;
  size_t stride = 1;
};

/// A channel as the file stores it.
struct ExrChannelInfo {
  ExrSampleType type = ExrSampleType::Float;
  bool subsampled = false;  ///< x or y sampling other than 1 (ExrReader::read rejects these)
};

/// What an ExrReader accepts beyond the size caps, which always apply. The defaults are the
/// frame EXR contract; interop readers (flow EXRs written by other tools) relax them.
struct ExrReadRules {
  /// Accept a data window whose origin is not (0, 0); pixels are read relative to the origin.
  bool anyOrigin = false;
  /// Accept tiled files (OpenEXR reads them as scanlines; tile sizes are capped as well).
  bool tiled = false;
};

/// A validated, open EXR file. The constructor checks the header before anything is allocated
/// from it: size within kMaxImageSide per side and kMaxImagePixels (checkImageSize,
/// raytrace/render/camera.h), and by default data window origin (0, 0) and a scanline (not tiled/deep)
/// image. Every EXR warpcheck reads goes through this class, so every EXR gets the same caps.
class ExrReader {
 public:
  explicit ExrReader(const std::string& path, ExrReadRules rules = {});
  ExrReader(ExrReader&&) noexcept;
  ExrReader& operator=(ExrReader&&) noexcept;
  ~ExrReader();

  const std::string& path() const;
  int width() const;
  int height() const;
  size_t pixelCount() const { return size_t(width()) * size_t(height()); }

  bool hasChannel(std::string_view name) const;
  /// The channel's type and sampling, nullopt when absent.
  std::optional<ExrChannelInfo> findChannel(std::string_view name) const;
  /// Every channel name, sorted (OpenEXR's channel list order).
  std::vector<std::string> channelNames() const;
  /// Reads all listed channels in one pass. A missing channel, a UINT channel read as float or
  /// a HALF/FLOAT channel read as uint, or corrupt/truncated pixel data is an InputError.
  void read(std::span<const ExrChannelIn> channels);

  /// Attribute look-ups: nullopt when absent, InputError when present with another type.
  std::optional<double> findDouble(const std::string& name) const;
  std::optional<int> findInt(const std::string& name) const;
  std::optional<std::string> findString(const std::string& name) const;
  std::optional<glm::dmat4> findMatrix(const std::string& name) const;
  std::optional<glm::dvec3> findVector(const std::string& name) const;  ///< v3d
  /// As above but absent is an InputError naming the attribute.
  double requireDouble(const std::string& name) const;
  int requireInt(const std::string& name) const;
  std::string requireString(const std::string& name) const;
  glm::dmat4 requireMatrix(const std::string& name) const;
  glm::dvec3 requireVector(const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace warpcheck
