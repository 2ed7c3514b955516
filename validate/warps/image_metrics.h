#pragma once
/// Image-space metrics of `warpcheck validate --images` (docs/validate-your-warp.md "Warped
/// images"): a warped image against the ray-traced target frame, over all pixels and split into
/// covisible pixels (the target's surface point is visible from the base camera, so a correct
/// forward warp can get them right) and disoccluded ones (no source exists: any warp must fill
/// them).
///
/// Conventions (the same as psnrCovered in metrics.h, docs/metrics-notes.md):
/// - Colours are linear-light RGB, each sample clamped to [0, 1] (+inf clamps to 1).
/// - A hole is a candidate pixel with alpha < 0.5 (4 channels) or a non-finite colour sample.
///   Holes are excluded from PSNR and SSIM (they have no colour to compare) and counted in the
///   hole fraction of their set.
/// - PSNR = 10 log10(1 / MSE) dB (peak 1), MSE over the set's non-hole pixels × 3 channels;
///   +inf when MSE = 0, NaN when the set has no non-hole pixel.
/// - SSIM: Z. Wang, A. C. Bovik, H. R. Sheikh, E. P. Simoncelli, "Image quality assessment: from
///   error visibility to structural similarity", IEEE Trans. Image Processing 13(4):600–612,
///   2004, eq. (13) with the Gaussian-weighted statistics of §III-C: an 11×11 circular-symmetric
///   Gaussian window, σ = 1.5 px, normalised to unit sum; K1 = 0.01, K2 = 0.03, L = 1
///   (C1 = (K1 L)², C2 = (K2 L)²); weighted mean and (co)variances with weights summing to one
///   (no N − 1). Computed on linear-light luminance Y = 0.2126 R + 0.7152 G + 0.0722 B (ITU-R
///   BT.709 weights) of the clamped colours. Border: valid windows only (as the paper's reference
///   code, `filter2(..., 'valid')`): a pixel's SSIM is that of the window centred on it, and only
///   pixels whose whole window lies inside the image have one. Holes: the window's weights of
///   hole pixels are set to zero and the rest renormalised to unit sum (with no hole this is
///   exactly the paper's SSIM); a hole pixel itself has no SSIM. A set's SSIM is the mean over its
///   non-hole pixels that have one; NaN when there is none (e.g. an image narrower than 11 px).
///   Covisible and disoccluded SSIM are weighted by the set: the window of a pixel of the set
///   keeps only the set's (non-hole) pixels, renormalised like holes, so a window near the
///   covisible/disoccluded boundary never mixes the two (a warp exact on the covisible pixels
///   has covisible SSIM 1 whatever it puts in the disoccluded ones). The all-pixels SSIM uses
///   every non-hole pixel of the window, so it is not a mix of the two split values.
#include <warpcheck/validate/warps/warp.h>

#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace warpcheck {

/// Wang et al. 2004's constants (see above).
inline constexpr int kSsimWindow = 11;
inline constexpr double kSsimSigma = 1.5;
inline constexpr double kSsimK1 = 0.01, kSsimK2 = 0.03, kSsimL = 1.0;
/// Alpha below this marks a hole (WarpedImage).
inline constexpr float kHoleAlpha = 0.5f;

/// The metrics of one pixel set.
struct ImageSetStats {
  double psnrDb = NAN, ssim = NAN, holeFrac = NAN;
  double mse = NAN;       ///< the MSE behind psnrDb (finite where psnrDb is +inf)
  size_t pixels = 0;      ///< pixels of the set
  size_t holes = 0;       ///< of which holes
  size_t ssimPixels = 0;  ///< non-hole pixels of the set with a full window inside the image
  /// Covisible set only: its pixels that no base pixel centre lands on (reachedByBaseCentres,
  /// covisibility.h); 0 for the other sets.
  size_t unreached = 0;
};

/// The pixel sets, in column order.
inline constexpr std::string_view kImageSetNames[] = {"all", "covisible", "disoccluded"};

struct ImageMetrics {
  ImageSetStats all, covisible, disoccluded;
  const ImageSetStats& set(int s) const { return s == 0 ? all : s == 1 ? covisible : disoccluded; }
};

/// 1 where `image` has a hole (alpha < 0.5 or a non-finite colour sample), else 0.
std::vector<uint8_t> imageHoles(const WarpedImage& image);

/// BT.709 luminance of linear RGB `rgb` (`channels` ≥ 3 floats per pixel), each sample clamped
/// to [0, 1] first; non-finite samples give 0 (they are holes, excluded by the caller).
std::vector<double> clampedLuminance(std::span<const float> rgb, int channels);

/// Sum and count of the SSIM map of luminances `a`, `b` (width × height) over the pixels that
/// are not holes (`holes` 1 = hole, empty = none) and have a full window inside the image,
/// .first = Σ SSIM, .second = count; [0] over every such pixel with windows of all non-hole
/// pixels, then, when `sets` is given (per pixel the index of its set among `setCount`), [1 + s]
/// over set s's pixels with windows of set s's non-hole pixels only (weighted by the set, see
/// above). Deterministic for any thread count.
std::vector<std::pair<double, size_t>> ssimSums(std::span<const double> a,
                                                std::span<const double> b, int width, int height,
                                                std::span<const uint8_t> holes,
                                                std::span<const uint8_t> sets, int setCount);

/// Mean SSIM of `a` against `b` over every pixel that has one (no holes): the paper's MSSIM.
double meanSsim(std::span<const double> a, std::span<const double> b, int width, int height);

/// The metrics of `candidate` against `targetRgb` (linear RGB, 3 floats per pixel, the same
/// size). `covisible` has 1 for covisible target pixels, 0 for disoccluded ones; when empty,
/// only `all` is computed. InputError when sizes disagree.
ImageMetrics compareImages(const WarpedImage& candidate, std::span<const float> targetRgb,
                           std::span<const uint8_t> covisible);

}  // namespace warpcheck
