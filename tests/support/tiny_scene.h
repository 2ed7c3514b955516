#pragma once
/// The tiny scene and camera path that dataset and validate tests export: small enough to
/// build and trace in well under a second, rich enough that every pair has occluded,
/// out-of-frame and sky pixels and every model a non-zero error.

namespace warpcheck::test {

/// A small hilly scene with a forest (1 km², 10 m cells).
inline constexpr const char* kTinySceneJson = R"({
  "name": "tiny-hills",
  "terrain": {"type": "procedural", "seed": 7, "size_m": [1000, 1000], "cell_m": 10,
              "amplitude_m": 60, "base_height_m": 100, "wavelength_m": 400, "octaves": 3},
  "forest": {"coverage": 0.6, "mask_wavelength_m": 300, "spacing_m": 10, "density": 0.8,
             "height_m": [8, 20], "max_slope_deg": 40}
})";

/// 64×48, 6 frames: forward flight with a yaw and a roll (so the depth-image warp's
/// small-rotation error and the linearization error are both non-zero), low over the forest,
/// looking slightly above the horizon so some pixels are sky.
inline constexpr const char* kTinyPathJson = R"({
  "name": "tiny-flight", "fps": 30, "frames": 6,
  "camera": {"width": 64, "height": 48, "hfov_deg": 60},
  "start": {"position_m": [500, 500], "altitude_agl_m": 25, "heading_deg": 30,
            "pitch_deg": -3, "roll_deg": 0},
  "ego_velocity": {"tz_kmh": 150, "ry_deg_s": 40, "rz_deg_s": 20}
})";

}  // namespace warpcheck::test
