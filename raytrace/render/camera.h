#pragma once
/// Pinhole camera with OpenCV axes (x right, y down, z forward) and a `worldFromCamera` pose
/// (docs/design.md §2). Pixel (i, j) has its centre at u = i + 0.5, v = j + 0.5.
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace warpcheck {

class JsonObject;

/// Largest accepted image side and pixel count (docs/design.md §8).
inline constexpr int kMaxImageSide = 16384;
inline constexpr long long kMaxImagePixels = 1LL << 26;

/// Largest |coordinate| in metres of a camera position or pose translation (camera files,
/// camera paths, integrated ego-motion; docs/input-checks.md). Embree traces in float: at
/// 1e7 m a float is 1 m coarse, and far beyond it ray origins overflow Embree's bounds.
inline constexpr double kMaxCoordinateM = 1e7;
/// Widest accepted horizontal field of view in degrees: the range is (0°, kMaxHfovDeg].
inline constexpr double kMaxHfovDeg = 179.0;

/// What is wrong with a camera position (a coordinate beyond kMaxCoordinateM, naming it and
/// the cap), or nothing.
std::optional<std::string> positionProblem(const glm::dvec3& positionM);

/// The smallest focal length in pixels whose horizontal field of view over `width` pixels is
/// within (0°, kMaxHfovDeg].
double minFocalPx(int width);

/// True if width and height are each in [1, kMaxImageSide] and width·height ≤ kMaxImagePixels.
bool imageSizeWithinCaps(long long width, long long height);

/// The one image-size rule for every image, frame and flow header (docs/design.md §8): throws an
/// InputError naming `file`, the field (`widthWhere`, `heightWhere`, or "width*height" for the
/// pixel count), the value and the cap unless imageSizeWithinCaps(width, height). Call it before
/// anything is allocated from the sizes.
void checkImageSize(const std::string& file, std::string_view widthWhere, long long width,
                    std::string_view heightWhere, long long height);

struct Intrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0;  ///< focal lengths in pixels (fx = fy for cameras built here)
  double cx = 0, cy = 0;  ///< principal point in pixels, default (W/2, H/2)

  /// Focal length from a horizontal field of view in degrees, fov in (0, 180).
  static Intrinsics fromHfov(int width, int height, double hfovDeg);
  static Intrinsics fromFocal(int width, int height, double focalPx);
  long long pixelCount() const { return (long long)width * height; }
};

struct Camera {
  Intrinsics intrinsics;
  glm::dmat4 worldFromCamera{1.0};

  glm::dvec3 position() const { return glm::dvec3(worldFromCamera[3]); }
  /// Camera-space direction through image point (u, v) with z = 1.
  glm::dvec3 directionAt(double u, double v) const;
  /// Camera-space point at pixel position (u, v) with camera-space depth Z.
  glm::dvec3 unproject(glm::dvec2 uv, double depthZ) const;
  /// Pixel position (u, v) of a camera-space point with z > 0.
  glm::dvec2 project(const glm::dvec3& pointCamera) const;
};

/// world_from_camera from position and heading (0 = north = +y, clockwise positive seen from
/// above), pitch (nose up positive) and roll (right side down positive), all in degrees.
/// Applied as intrinsic yaw, then pitch about the camera x axis, then roll about its z axis.
glm::dmat4 poseFromHeadingPitchRoll(const glm::dvec3& positionM, double headingDeg, double pitchDeg,
                                    double rollDeg);

/// Parses the intrinsics keys of a camera JSON object: "width", "height", one of "hfov_deg" or
/// "focal_px" (either giving a horizontal field of view in (0°, kMaxHfovDeg]), optional
/// "principal_point_px". Marks only those keys as used.
Intrinsics parseIntrinsics(JsonObject& object);

/// Parses a whole camera object (intrinsics and pose: "world_from_camera" as 4x4 rows, or
/// "position_m" with "heading_deg", "pitch_deg", "roll_deg") and rejects unknown keys and
/// positions beyond kMaxCoordinateM.
Camera parseCamera(JsonObject& object);

/// Loads a camera JSON file (strictly validated).
Camera loadCamera(const std::string& path);

/// Parses a 4x4 rigid matrix given as rows; checks finiteness, last row (0,0,0,1) and that
/// the 3x3 block is a rotation (orthonormal to 1e-6, det +1).
glm::dmat4 parseRigidRows(JsonObject& object, const char* key);

}  // namespace warpcheck
