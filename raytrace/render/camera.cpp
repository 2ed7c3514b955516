#include <warpcheck/raytrace/render/camera.h>

#include <fmt/format.h>

#include <cmath>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace warpcheck {

namespace {

glm::dmat3 rotationAboutAxis(int axis, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  glm::dmat3 m(1.0);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  // glm is column-major: m[col][row].
  m[a][a] = c;
  m[b][a] = -s;
  m[a][b] = s;
  m[b][b] = c;
  return m;
}

}  // namespace

std::optional<std::string> positionProblem(const glm::dvec3& p) {
  for (int axis = 0; axis < 3; ++axis) {
    // !(<=) also catches NaN.
    if (!(std::abs(p[axis]) <= kMaxCoordinateM)) {
      return fmt::format(
          "position [{}, {}, {}]: |{}| = {} is above the cap of {:g} m "
          "(kMaxCoordinateM: what float ray tracing resolves)",
          p.x, p.y, p.z, "xyz"[axis], std::abs(p[axis]), kMaxCoordinateM);
    }
  }
  return std::nullopt;
}

double minFocalPx(int width) { return 0.5 * width / std::tan(0.5 * glm::radians(kMaxHfovDeg)); }

bool imageSizeWithinCaps(long long width, long long height) {
  return width >= 1 && height >= 1 && width <= kMaxImageSide && height <= kMaxImageSide &&
         width * height <= kMaxImagePixels;
}

void checkImageSize(const std::string& file, std::string_view widthWhere, long long width,
                    std::string_view heightWhere, long long height) {
  const auto checkSide = [&](std::string_view where, long long side) {
    if (side < 1 || side > kMaxImageSide) {
      throw InputError(
          file, std::string(where),
          fmt::format("value {} is outside [1, {}] (kMaxImageSide)", side, kMaxImageSide));
    }
  };
  checkSide(widthWhere, width);
  checkSide(heightWhere, height);
  // Both sides are at most kMaxImageSide here, so the product cannot overflow.
  if (width * height > kMaxImagePixels) {
    throw InputError(file, "width*height",
                     fmt::format("{}x{} = {} pixels exceeds the cap of {} (kMaxImagePixels)", width,
                                 height, width * height, kMaxImagePixels));
  }
}

Intrinsics Intrinsics::fromHfov(int width, int height, double hfovDeg) {
  checkImageSize("", "width", width, "height", height);
  const double f = 0.5 * width / std::tan(0.5 * glm::radians(hfovDeg));
  return fromFocal(width, height, f);
}

Intrinsics Intrinsics::fromFocal(int width, int height, double focalPx) {
  checkImageSize("", "width", width, "height", height);
  return Intrinsics{width, height, focalPx, focalPx, 0.5 * width, 0.5 * height};
}

glm::dvec3 Camera::directionAt(double u, double v) const {
  return {(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, 1.0};
}

glm::dvec3 Camera::unproject(glm::dvec2 uv, double depthZ) const {
  return directionAt(uv.x, uv.y) * depthZ;
}

glm::dvec2 Camera::project(const glm::dvec3& p) const {
  return {intrinsics.fx * p.x / p.z + intrinsics.cx, intrinsics.fy * p.y / p.z + intrinsics.cy};
}

glm::dmat4 poseFromHeadingPitchRoll(const glm::dvec3& positionM, double headingDeg, double pitchDeg,
                                    double rollDeg) {
  // Level camera looking north: camera x = east, camera y (down) = -z, camera z = north.
  const glm::dmat3 level(glm::dvec3(1, 0, 0), glm::dvec3(0, 0, -1), glm::dvec3(0, 1, 0));
  // Clockwise heading seen from above is a negative rotation about world +z. Pitching the nose
  // up is a positive rotation about camera x (z moves towards -y = up); rolling the right side
  // down is a positive rotation about camera z (x moves towards +y = down).
  const glm::dmat3 r = rotationAboutAxis(2, -glm::radians(headingDeg)) * level *
                       rotationAboutAxis(0, glm::radians(pitchDeg)) *
                       rotationAboutAxis(2, glm::radians(rollDeg));
  glm::dmat4 pose(r);
  pose[3] = glm::dvec4(positionM, 1.0);
  return pose;
}

Intrinsics parseIntrinsics(JsonObject& o) {
  const int width = int(o.integer("width", 1, kMaxImageSide));
  const int height = int(o.integer("height", 1, kMaxImageSide));
  if ((long long)width * height > kMaxImagePixels) {
    o.fail("height",
           fmt::format("{}x{} is above the cap of {} pixels", width, height, kMaxImagePixels));
  }
  const bool hasFov = o.has("hfov_deg"), hasFocal = o.has("focal_px");
  if (hasFov == hasFocal) o.fail("hfov_deg", "give exactly one of \"hfov_deg\" or \"focal_px\"");
  Intrinsics in =
      hasFov ? Intrinsics::fromHfov(width, height,
                                    o.number("hfov_deg", Range{0.0, kMaxHfovDeg, true, false}))
             : Intrinsics::fromFocal(width, height, o.number("focal_px", Range::positive()));
  // A field of view inside (0°, 179°] can still round to a zero half-angle (hfov_deg 1e-320):
  // tan gives 0 and the focal length would be infinite.
  if (!std::isfinite(in.fx) || !(in.fx > 0)) {
    o.fail(hasFov ? "hfov_deg" : "focal_px",
           fmt::format("gives a focal length of {} px; it must be finite and > 0", in.fx));
  }
  if (!hasFov && in.fx < minFocalPx(width)) {
    o.fail("focal_px",
           fmt::format("{} px over {} pixels is a horizontal field of view of {}°, outside (0°, "
                       "{}°]: focal_px must be at least {} px",
                       in.fx, width, 2 * glm::degrees(std::atan(0.5 * width / in.fx)), kMaxHfovDeg,
                       minFocalPx(width)));
  }
  if (o.has("principal_point_px")) {
    const auto pp = o.numbers("principal_point_px", 2, Range::any());
    if (pp[0] < 0 || pp[0] > width || pp[1] < 0 || pp[1] > height) {
      o.fail("principal_point_px", fmt::format("[{}, {}] lies outside the image [0, {}] x [0, {}]",
                                               pp[0], pp[1], width, height));
    }
    in.cx = pp[0];
    in.cy = pp[1];
  }
  return in;
}

glm::dmat4 parseRigidRows(JsonObject& o, const char* key) {
  const nlohmann::json& rows = o.raw(key);
  if (!rows.is_array() || rows.size() != 4) o.fail(key, "expected 4 rows of 4 numbers");
  glm::dmat4 m(1.0);
  for (int r = 0; r < 4; ++r) {
    const std::string rowPath = fmt::format("{}/{}", o.pathOf(key), r);
    if (!rows[r].is_array() || rows[r].size() != 4) {
      throw InputError(o.file(), rowPath, "expected a row of 4 numbers");
    }
    for (int c = 0; c < 4; ++c) {
      m[c][r] = checkedNumber(rows[r][c], o.file(), fmt::format("{}/{}", rowPath, c), Range::any());
    }
  }
  if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1) {
    o.fail(key, "last row must be [0, 0, 0, 1]");
  }
  const glm::dmat3 r(m);
  const glm::dmat3 e = glm::transpose(r) * r - glm::dmat3(1.0);
  double worst = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(e[c][k]));
  if (worst > 1e-6 || glm::determinant(r) < 0) {
    o.fail(key, "upper 3x3 block must be a rotation (orthonormal to 1e-6, determinant +1)");
  }
  return m;
}

Camera parseCamera(JsonObject& o) {
  Camera cam;
  cam.intrinsics = parseIntrinsics(o);
  if (o.has("world_from_camera")) {
    cam.worldFromCamera = parseRigidRows(o, "world_from_camera");
    if (const auto problem = positionProblem(cam.position())) o.fail("world_from_camera", *problem);
  } else {
    const auto p = o.numbers("position_m", 3);
    if (const auto problem = positionProblem({p[0], p[1], p[2]})) o.fail("position_m", *problem);
    cam.worldFromCamera = poseFromHeadingPitchRoll(
        {p[0], p[1], p[2]}, o.number("heading_deg", 0.0, Range::closed(-360, 360)),
        o.number("pitch_deg", 0.0, Range::closed(-90, 90)),
        o.number("roll_deg", 0.0, Range::closed(-180, 180)));
  }
  o.finish();
  return cam;
}

Camera loadCamera(const std::string& path) {
  const nlohmann::json j = loadJsonFile(path);
  JsonObject o(j, path);
  return parseCamera(o);
}

}  // namespace warpcheck
