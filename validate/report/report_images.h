#pragma once
/// The report's raster images: the per-pixel error heatmap of a sequence's worst
/// frame, Middlebury colour-wheel flow images and their legend, the base / splatted / ray-traced
/// images and the hole mask. Read from DIR/sequences/<name>/worst_frame.exr, written as 8-bit
/// PNGs through OpenImageIO (image_io.h), atomically (docs/design.md §8).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace warpcheck::report {

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
};
std::string hexColour(Rgb8 c);

/// Sequential colour map for magnitudes: matplotlib's viridis (van der Walt & Smith, 2015;
/// perceptually uniform and colour-blind safe) through its nine published stops at
/// t = 0, 1/8, …, 1, linearly interpolated in sRGB. t is clamped to [0, 1]; NaN gives stop 0.
Rgb8 viridis(double t);

/// Middlebury flow colour coding (Baker et al., "A Database and Evaluation Methodology for
/// Optical Flow", IJCV 2011): hue from the direction of (u, v) on a 55-colour wheel
/// (red–yellow 15, yellow–green 6, green–cyan 4, cyan–blue 11, blue–magenta 13, magenta–red 6),
/// saturation from |(u, v)| / maxRadius; vectors longer than maxRadius are darkened to 75 %.
/// Non-finite vectors (unknown flow) are black. +u points right and +v down (docs/design.md §2).
Rgb8 middleburyColour(double u, double v, double maxRadius);

/// The worst frame of a sequence as the engine writes it (float channels; docs/design.md §5 mask
/// classes in `mask`). Absent channels leave their vector empty; every present one has
/// width × height samples (RGB: interleaved, 3 per pixel).
struct WorstFrame {
  int width = 0, height = 0;
  std::string frame, baseFrame;  ///< the "frame" and "base_frame" attributes, empty if absent
  std::vector<float> gtU, gtV, lfU, lfV, diU, diV, covered, mask;
  std::vector<float> baseRgb, frameRgb, splatRgb;
  bool hasFlows() const { return !gtU.empty() && !gtV.empty() && !lfU.empty() && !lfV.empty(); }
};

/// Reads worst_frame.exr (exr_io.h's checked reader: size caps, corrupt or truncated files are
/// InputErrors naming the file). RGB triples are read only when all three channels exist.
WorstFrame readWorstFrame(const std::string& path);

/// Pixels of the `all` set (docs/metrics-notes.md): mask Visible, Occluded or OutOfFrame; the
/// worst-frame EXR carries no depth, and sky (the only infinite-depth class) is excluded by
/// its mask class.
bool inAllSet(float maskValue);

/// What the heatmap shows, for its caption and colour bar.
struct ErrorImageStats {
  size_t pixels = 0;    ///< pixels of the `all` set with finite truth and estimate
  double meanPx = NAN;  ///< their mean endpoint error — equals total_all_mean_px of that frame
  double maxPx = NAN;
  double p99Px = NAN;     ///< nearest-rank 99th percentile
  double scaleMaxPx = 1;  ///< top of the colour scale: p99 rounded up to a nice value
  bool clipped = false;   ///< some pixels exceed scaleMaxPx and show in the top colour
};

/// Endpoint errors |lf − gt| of the `all` set: mean, max, p99 and the colour scale.
ErrorImageStats errorStats(const WorstFrame& w);

/// Heatmap PNG of |lf − gt| per base pixel in viridis over [0, stats.scaleMaxPx]; grey where
/// the pixel is outside the `all` set, black where the estimate is missing.
void writeErrorHeatmap(const std::string& path, const WorstFrame& w, const ErrorImageStats& stats);

/// Colours of the heatmap's colour bar, low to high (`count` samples of viridis).
std::vector<std::string> viridisStrip(int count);

/// One normalisation for the sequence's flow images: the largest finite |(u, v)| of gt and lf
/// over pixels in front of the camera (mask ≠ Behind). 1 when there is none.
double flowMaxRadius(const WorstFrame& w);

/// Middlebury colour image of one flow field normalised by `maxRadius`.
void writeFlowImage(const std::string& path, int width, int height, const std::vector<float>& u,
                    const std::vector<float>& v, double maxRadius);

/// The colour-wheel legend: a disc of side `size` px whose rim is |(u, v)| = maxRadius, RGBA
/// with transparent corners.
void writeColourWheel(const std::string& path, int size);

/// Linear RGB (interleaved) to an 8-bit sRGB PNG (image_io.h's linearToSrgb8).
void writeLinearRgb(const std::string& path, int width, int height, const std::vector<float>& rgb);

/// Hole mask PNG: white where nothing was splatted (covered == 0), black where covered.
/// Returns the share of hole pixels.
double writeHoleMask(const std::string& path, int width, int height,
                     const std::vector<float>& covered);

}  // namespace warpcheck::report
