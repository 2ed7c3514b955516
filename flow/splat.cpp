#include <warpcheck/flow/splat.h>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

constexpr uint64_t kEmptyKey = ~uint64_t(0);
constexpr int kRowGrain = 8;  // rows per TBB task (see ground_truth.cpp for the reasoning)
/// At most this many source bands, each with its own key buffer (8 bytes per target pixel).
constexpr size_t kMaxSplatBands = 4;

void checkSizes(int w, int h, std::span<const float> rgb, const FlowField& flow,
                std::span<const float> depth, const SplatOptions& options) {
  checkImageSize("", "splat target width", w, "splat target height", h);
  const size_t n = flow.pixelCount();
  if (flow.u.size() != n || flow.v.size() != n || n == 0) {
    throw InputError("", "splat flow",
                     fmt::format("flow {}x{} has {} u and {} v values", flow.width, flow.height,
                                 flow.u.size(), flow.v.size()));
  }
  if (!rgb.empty() && rgb.size() != 3 * n) {
    throw InputError("", "splat rgb",
                     fmt::format("{} values for a {}x{} flow (need 3 per pixel or none)",
                                 rgb.size(), flow.width, flow.height));
  }
  if (depth.size() != n) {
    throw InputError(
        "", "splat depth",
        fmt::format("{} depth values for a {}x{} flow", depth.size(), flow.width, flow.height));
  }
  if (!options.targetDepth.empty() && options.targetDepth.size() != n) {
    throw InputError("", "splat targetDepth",
                     fmt::format("{} target depth values for a {}x{} flow",
                                 options.targetDepth.size(), flow.width, flow.height));
  }
}


/// Target pixel index of one coordinate, or -1 if the moved centre leaves [0, size).
/// Compared in double before the int conversion, so huge or infinite flows are safe; for
/// p >= 0 truncation is floor (and avoids a libm call on baseline x86-64).
int targetCoordinate(double centre, float flow, int size) {
  const double p = centre + double(flow);
  if (!(p >= 0.0 && p < double(size))) return -1;
  return int(p);
}

/// Source rows [j0, j1) compete for the targets in `keys` (one key per target pixel, lowest
/// wins): their (depth, index) keys, over the 1x1 or 2x2 footprint at the moved centre.
struct SourceCompetition {
  const FlowField& flow;
  std::span<const float> zTest;
  int w, h, reach;

  void run(int j0, int j1, uint64_t* keys) const {
    for (int j = j0; j < j1; ++j) {
      for (int i = 0; i < flow.width; ++i) {
        const size_t s = size_t(j) * size_t(flow.width) + size_t(i);
        const float z = zTest[s];
        if (!(z > 0.0f)) continue;  // NaN, zero or negative: no valid point to splat
        const int ti = targetCoordinate(i + 0.5, flow.u[s], w);
        const int tj = targetCoordinate(j + 0.5, flow.v[s], h);
        if (ti < 0 || tj < 0) continue;  // NaN flow or outside the target
        // +inf's bits (0x7F800000) exceed every finite positive float's: sky loses.
        const uint64_t key = (uint64_t(std::bit_cast<uint32_t>(z)) << 32) | uint64_t(s);
        for (int dj = 0; dj < reach && tj + dj < h; ++dj) {
          uint64_t* row = keys + size_t(tj + dj) * size_t(w);
          for (int di = 0; di < reach && ti + di < w; ++di)
            row[ti + di] = std::min(row[ti + di], key);
        }
      }
    }
  }
};

}  // namespace

size_t SplatResult::holeCount() const {
  return size_t(std::count(covered.begin(), covered.end(), uint8_t(0)));
}

SplatResult splat(int w, int h, std::span<const float> rgb, const FlowField& flow,
                  std::span<const float> depth, const SplatOptions& options) {
  SplatResult out;
  splatInto(out, w, h, rgb, flow, depth, options);
  out.scratchKeys = {};
  return out;
}

void splatInto(SplatResult& out, int w, int h, std::span<const float> rgb, const FlowField& flow,
               std::span<const float> depth, const SplatOptions& options) {
  checkSizes(w, h, rgb, flow, depth, options);
  const std::span<const float> zTest = options.targetDepth.empty() ? depth : options.targetDepth;
  const size_t targetCount = size_t(w) * size_t(h);
  // Pass 1: every source competes for its target pixel(s) with its (depth, index) key. Each
  // band of source rows competes serially in a key buffer of its own, and the bands' buffers
  // are merged by the same minimum: no atomic per source (a locked compare-exchange cost 20 ns
  // a source, most of the splat), and since a minimum does not depend on the order the keys
  // arrive in, the result is the same for any number of bands or threads.
  const size_t bands = std::clamp<size_t>(size_t(tbb::this_task_arena::max_concurrency()), 1,
                                          std::min<size_t>(kMaxSplatBands, size_t(flow.height)));
  std::vector<uint64_t>& keys = out.scratchKeys;
  keys.resize(bands * targetCount);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, keys.size(), size_t(w) * kRowGrain),
                    [&](const tbb::blocked_range<size_t>& r) {
                      std::fill(keys.begin() + ptrdiff_t(r.begin()),
                                keys.begin() + ptrdiff_t(r.end()), kEmptyKey);
                    });
  const SourceCompetition competition{flow, zTest, w, h, options.footprint2x2 ? 2 : 1};
  tbb::parallel_for(size_t(0), bands, [&](size_t b) {
    competition.run(int(b * size_t(flow.height) / bands),
                    int((b + 1) * size_t(flow.height) / bands), keys.data() + b * targetCount);
  });
  if (bands > 1) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, targetCount, size_t(w) * kRowGrain),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t b = 1; b < bands; ++b) {
                          const uint64_t* band = keys.data() + b * targetCount;
                          for (size_t t = r.begin(); t != r.end(); ++t)
                            keys[t] = std::min(keys[t], band[t]);
                        }
                      });
  }

  // Pass 2: resolve the winners; every output element is written, so buffers are reused as is.
  out.width = w;
  out.height = h;
  out.covered.resize(targetCount);
  out.source.resize(targetCount);
  out.rgb.resize(rgb.empty() ? 0 : 3 * targetCount);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, targetCount, size_t(w) * kRowGrain),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t t = r.begin(); t != r.end(); ++t) {
                        const uint64_t key = keys[t];
                        const bool hit = key != kEmptyKey;
                        const uint32_t s = hit ? uint32_t(key & 0xFFFFFFFFu) : kNoSource;
                        out.covered[t] = uint8_t(hit);
                        out.source[t] = s;
                        if (!rgb.empty()) {
                          for (size_t c = 0; c < 3; ++c) {
                            out.rgb[3 * t + c] = hit ? rgb[3 * size_t(s) + c] : 0.0f;
                          }
                        }
                      }
                    });
}

}  // namespace warpcheck
