#pragma once
/// Forward warp (splatting) of a base image by any flow (docs/design.md §3 "Splatting"): each source
/// pixel lands on the nearest target pixel (the paper's "pixel accuracy"), the nearest surface
/// wins a z-test, and a hole mask records target pixels nothing landed on.
///
/// Determinism in parallel: every target pixel holds a 64-bit key
///   (positive float depth bits << 32) | source index
/// and the lowest key wins. Bands of source rows compete serially, each in a key buffer of its
/// own (no atomics), and the buffers are merged by the same minimum. For positive floats the
/// bit pattern orders like the value, so the nearest depth wins and equal depths go to the
/// lowest source index — the same winner for any band count, thread count or schedule. A
/// second pass copies the winners' colours.
#include <cstdint>
#include <span>
#include <vector>

#include <warpcheck/flow/flow_field.h>

namespace warpcheck {

/// `source` value of a target pixel nothing landed on.
inline constexpr uint32_t kNoSource = 0xFFFFFFFFu;

struct SplatOptions {
  /// Optional z-test depth per SOURCE pixel: the depth of the point in the target view (e.g.
  /// Z_k of the ground truth). Empty: the base depth passed to splat() is used.
  std::span<const float> targetDepth;
  /// Each source also writes the pixels right, below and right-below of the one it lands on
  /// (same key): fills the gaps of a stretch up to 2x, as in forward motion.
  bool footprint2x2 = false;
};

struct SplatResult {
  int width = 0, height = 0;
  std::vector<float> rgb;        ///< 3 per target pixel; 0 in holes (empty if no rgb given)
  std::vector<uint8_t> covered;  ///< 1 where a source landed, 0 in holes
  std::vector<uint32_t> source;  ///< winning source pixel index, kNoSource in holes
  /// Working memory of the z-test (one 64-bit key per target pixel and source band, at most
  /// four bands), kept so a result reused with splatInto() allocates nothing; its contents
  /// are meaningless between calls.
  std::vector<uint64_t> scratchKeys;
  size_t holeCount() const;
};

/// Splats `rgb` (3 floats per pixel, row-major; may be empty to compute only coverage and
/// sources) by `flow` (stored at the source, target − source in px) into a w x h target.
///
/// Source pixel (i, j) lands on target pixel (floor(i + 0.5 + u), floor(j + 0.5 + v)), the
/// pixel containing its moved centre; outside the target it is dropped. Sources with NaN flow,
/// or with a NaN / non-positive depth, are skipped. Sky sources (depth +inf) take the key of
/// +inf's bit pattern, larger than every finite depth's, so any surface wins over sky.
/// `depth` is the base depth, used for the z-test unless options.targetDepth is given.
/// InputError on size mismatches. Bit-identical for any TBB thread count.
SplatResult splat(int w, int h, std::span<const float> rgb, const FlowField& flow,
                  std::span<const float> depth, const SplatOptions& options = {});

/// splat() into an existing result, reusing its buffers (no allocation when the sizes match,
/// e.g. once per frame of a sequence). Same output as splat().
void splatInto(SplatResult& out, int w, int h, std::span<const float> rgb, const FlowField& flow,
               std::span<const float> depth, const SplatOptions& options = {});

}  // namespace warpcheck
