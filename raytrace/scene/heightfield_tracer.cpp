#include <warpcheck/raytrace/scene/heightfield_tracer.h>

#include <algorithm>
#include <cmath>
#include <limits>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <warpcheck/raytrace/scene/heightfield.h>

namespace warpcheck {

namespace {

// Cells per side of a block of the coarse DDA: small enough that a sky ray near the horizon
// skips whole blocks above the terrain, large enough that the block walk stays short.
constexpr int kBlockCells = 16;
// Blocks per side of a superblock (the top level: 128 cells), so that a ray well above the
// terrain leaves it in a few steps.
constexpr int kSuperBlocks = 8;

constexpr double kInf = std::numeric_limits<double>::infinity();

// a * b - c * d with an exact sign, zero exactly when a * b = c * d: edges and vertices are
// then decided consistently by every triangle sharing them (Woop et al. 2013, §3.3, recompute
// near-zero edge functions in higher precision for the same reason). The plain difference has
// an error below 3 ulps of |a b| + |c d|, so its sign is certain when it is larger than that
// (a static filter, Shewchuk 1997); otherwise Kahan's fma algorithm, whose relative error is at
// most 2 ulps (Jeannerod, Louvet & Muller, Math. Comp. 82, 2013), settles it.
double differenceOfProducts(double a, double b, double c, double d) {
  const double ab = a * b, cd = c * d, plain = ab - cd;
  if (std::abs(plain) > 0x1p-50 * (std::abs(ab) + std::abs(cd))) return plain;
  const double error = std::fma(-c, d, cd);  // cd - c * d, exactly
  return std::fma(a, b, -cd) + error;
}

// Index i of the cell [lines[i], lines[i + 1]) holding `coord`, clamped to [0, cells - 1]; the
// lines are increasing and almost evenly spaced, so the first guess is within one cell, and the
// walks below make the result exact whatever the guess (so `invSpacing` need not be exact).
int cellIndex(const double* lines, int cells, double coord, double invSpacing) {
  // Truncation is the floor for a positive guess; anything else (and NaN) starts at cell 0.
  const double guess = (coord - lines[0]) * invSpacing;
  int i = guess > 0 ? int(std::min(guess, double(cells - 1))) : 0;
  while (i > 0 && coord < lines[i]) --i;
  while (i < cells - 1 && coord >= lines[i + 1]) ++i;
  return i;
}

int cellIndex(const double* lines, int cells, double coord) {
  return cellIndex(lines, cells, coord, 1.0 / (lines[1] - lines[0]));
}

// A 2-D grid: cell (i, j) spans [x[i], x[i + 1]] x [y[j], y[j + 1]].
struct GridLines {
  const double* x;
  int cellsX;
  const double* y;
  int cellsY;
};

}  // namespace

/// One ray against the heightfield: Woop et al.'s ray-space transform (JCGT 2013, §3: the
/// dominant axis kz, the shear Sx, Sy, Sz) and the two-level cell walk.
struct HeightfieldRay {
  const HeightfieldTracer& tracer;
  glm::dvec3 origin, direction;
  double tNear, tFar;
  int kx = 0, ky = 1, kz = 2;
  double sx = 0, sy = 0, sz = 1;
  TerrainHit best;

  HeightfieldRay(const HeightfieldTracer& t, const glm::dvec3& o, const glm::dvec3& d, double near,
                 double far)
      : tracer(t), origin(o), direction(d), tNear(near), tFar(far) {
    const glm::dvec3 a = glm::abs(d);
    kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
    kx = (kz + 1) % 3;
    ky = (kx + 1) % 3;
    if (d[kz] < 0) std::swap(kx, ky);  // keeps the winding (Woop et al., Fig. 2)
    sx = d[kx] / d[kz];
    sy = d[ky] / d[kz];
    sz = 1.0 / d[kz];
  }

  // Vertex in ray space (origin at 0, ray along +z). A pure function of the vertex, so the
  // triangles sharing an edge see exactly the same coordinates: the root of watertightness.
  glm::dvec3 toRaySpace(const glm::dvec3& v) const {
    const glm::dvec3 p = v - origin;
    return {p[kx] - sx * p[kz], p[ky] - sy * p[kz], sz * p[kz]};
  }

  glm::dvec3 vertex(int ix, int iy) const {
    return {tracer.xLines_[size_t(ix)], tracer.yLines_[size_t(iy)],
            double(tracer.heightfield_.at(ix, iy))};
  }

  // Woop et al. 2013, §3 (Fig. 2): edge functions U, V, W from the 2-D ray-space vertices,
  // inside iff all share a sign (zero counts as inside: an edge or vertex hit belongs to
  // every triangle that shares it), then t = (U Az + V Bz + W Cz) / (U + V + W).
  void intersectTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                         const glm::dvec3& worldA, const glm::dvec3& worldB,
                         const glm::dvec3& worldC) {
    const double u = differenceOfProducts(c.x, b.y, c.y, b.x);
    const double v = differenceOfProducts(a.x, c.y, a.y, c.x);
    const double w = differenceOfProducts(b.x, a.y, b.y, a.x);
    if ((u < 0 || v < 0 || w < 0) && (u > 0 || v > 0 || w > 0)) return;
    const double det = u + v + w;
    if (det == 0) return;  // the ray lies in the triangle's plane
    const double t = (u * a.z + v * b.z + w * c.z) / det;
    if (!(t > tNear && t <= tFar && t < best.t)) return;
    best.t = t;
    best.normal = glm::cross(worldB - worldA, worldC - worldA);
  }

  // The two triangles of cell (ix, iy), split as Embree splits quads and grid cells:
  // (v0 v1 v3) and (v2 v3 v1), v0 south-west, counter-clockwise seen from above.
  bool intersectCell(int ix, int iy, double tEnter, double tExit) {
    const glm::dvec3 w0 = vertex(ix, iy), w1 = vertex(ix + 1, iy);
    const glm::dvec3 w2 = vertex(ix + 1, iy + 1), w3 = vertex(ix, iy + 1);
    const double lo = std::min({w0.z, w1.z, w2.z, w3.z}), hi = std::max({w0.z, w1.z, w2.z, w3.z});
    if (!mayHitHeights(lo, hi, tEnter, tExit)) return false;
    const glm::dvec3 r0 = toRaySpace(w0), r1 = toRaySpace(w1);
    const glm::dvec3 r2 = toRaySpace(w2), r3 = toRaySpace(w3);
    intersectTriangle(r0, r1, r3, w0, w1, w3);
    intersectTriangle(r2, r3, r1, w2, w3, w1);
    return best.hit();
  }

  // Amanatides & Woo (1987): visit the cells the footprint of origin + t direction crosses
  // for t in [t0, t1], in order of t; stops when `visit(i, j, tEnter, tExit)` returns true.
  // Exit parameters come straight from the lines (no accumulated increments). Where the ray
  // passes within rounding of a cell corner the order of the x and y steps is uncertain, so
  // both side cells are visited: no cell the ray touches is skipped.
  template <class Visit>
  bool walk(const GridLines& g, double t0, double t1, Visit&& visit) const {
    const glm::dvec3& o = origin;
    const glm::dvec3& d = direction;
    int i = cellIndex(g.x, g.cellsX, o.x + t0 * d.x);
    int j = cellIndex(g.y, g.cellsY, o.y + t0 * d.y);
    const int stepX = d.x > 0 ? 1 : d.x < 0 ? -1 : 0, stepY = d.y > 0 ? 1 : d.y < 0 ? -1 : 0;
    const double tol = 1e-9 * (std::abs(d.x) + std::abs(d.y));
    double tEnter = t0;
    for (;;) {
      const double cornerX = g.x[i + (stepX > 0)], cornerY = g.y[j + (stepY > 0)];
      const double tx = stepX ? (cornerX - o.x) / d.x : kInf;
      const double ty = stepY ? (cornerY - o.y) / d.y : kInf;
      const double tExit = std::min({tx, ty, t1});
      if (visit(i, j, tEnter, tExit)) return true;
      if (tExit >= t1) return false;
      // Distance of the corner from the footprint line, times |d| (a 2-D cross product).
      const double offCorner = std::abs(d.x * (cornerY - o.y) - d.y * (cornerX - o.x));
      const double scale = std::abs(cornerX) + std::abs(cornerY) + std::abs(o.x) + std::abs(o.y);
      if (stepX && stepY && offCorner <= tol * (scale + 1.0)) {
        const int ni = i + stepX, nj = j + stepY;
        const double lo = std::min(tx, ty), hi = std::max(tx, ty);
        if (ni >= 0 && ni < g.cellsX && visit(ni, j, lo, hi)) return true;
        if (nj >= 0 && nj < g.cellsY && visit(i, nj, lo, hi)) return true;
        i = ni;
        j = nj;
      } else if (tx < ty) {
        i += stepX;
      } else {
        j += stepY;
      }
      if (i < 0 || i >= g.cellsX || j < 0 || j >= g.cellsY) return false;
      tEnter = tExit;
    }
  }

  // A block or cell can hold a hit only if the ray's height range over its t range meets
  // the range of its vertex heights.
  bool mayHitHeights(double minZ, double maxZ, double tEnter, double tExit) const {
    const double za = origin.z + tEnter * direction.z, zb = origin.z + tExit * direction.z;
    const double lo = std::min(za, zb), hi = std::max(za, zb);
    // The t range comes from rounded divisions: widen by far more than their error.
    const double margin = 1e-6 * (1.0 + std::abs(lo) + std::abs(hi));
    return lo <= maxZ + margin && hi >= minZ - margin;
  }

  bool mayHitBlock(int bx, int by, double tEnter, double tExit) const {
    const size_t b = size_t(by) * size_t(tracer.blocksX_) + size_t(bx);
    return mayHitHeights(tracer.blockMin_[b], tracer.blockMax_[b], tEnter, tExit);
  }

  bool traceSuperblock(int superX, int superY, double tEnter, double tExit) {
    const size_t s = size_t(superY) * size_t(tracer.supersX_) + size_t(superX);
    if (!mayHitHeights(tracer.superMin_[s], tracer.superMax_[s], tEnter, tExit)) return false;
    const int x0 = superX * kSuperBlocks, y0 = superY * kSuperBlocks;
    const GridLines blocks{
        tracer.xBlockLines_.data() + x0, std::min(kSuperBlocks, tracer.blocksX_ - x0),
        tracer.yBlockLines_.data() + y0, std::min(kSuperBlocks, tracer.blocksY_ - y0)};
    const double pad = 1e-9 * (1.0 + std::abs(tEnter) + std::abs(tExit));
    return walk(blocks, tEnter - pad, tExit + pad, [&](int i, int j, double t0, double t1) {
      return traceBlock(x0 + i, y0 + j, t0 - pad, t1 + pad);
    });
  }

  bool traceBlock(int bx, int by, double tEnter, double tExit) {
    if (!mayHitBlock(bx, by, tEnter, tExit)) return false;
    const int cols = tracer.heightfield_.cols(), rows = tracer.heightfield_.rows();
    const int x0 = bx * kBlockCells, y0 = by * kBlockCells;
    const GridLines cells{tracer.xLines_.data() + x0, std::min(kBlockCells, cols - 1 - x0),
                          tracer.yLines_.data() + y0, std::min(kBlockCells, rows - 1 - y0)};
    const double pad = 1e-9 * (1.0 + std::abs(tEnter) + std::abs(tExit));
    return walk(cells, tEnter - pad, tExit + pad, [&](int i, int j, double t0, double t1) {
      return intersectCell(x0 + i, y0 + j, t0 - pad, t1 + pad);
    });
  }

  TerrainHit trace() {
    const auto span = tracer.clipToBounds(origin, direction, tNear, tFar);
    if (!(span.begin <= span.end)) return best;
    const GridLines supers{tracer.xSuperLines_.data(), tracer.supersX_, tracer.ySuperLines_.data(),
                           tracer.supersY_};
    walk(supers, span.begin, span.end, [&](int superX, int superY, double tEnter, double tExit) {
      return traceSuperblock(superX, superY, tEnter, tExit);
    });
    return best;
  }
};

namespace {

// Vertex coordinates as the Embree vertex buffer holds them (scene.cpp: float(ix * cell)).
std::vector<double> vertexLines(int count, double cellM) {
  std::vector<double> lines(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) lines[size_t(i)] = double(float(i * cellM));
  return lines;
}

// Every `step`-th line, and the last one.
std::vector<double> everyNthLine(const std::vector<double>& lines, int step, int blocks) {
  std::vector<double> out(size_t(blocks) + 1);
  for (int b = 0; b <= blocks; ++b)
    out[size_t(b)] = lines[size_t(std::min(b * step, int(lines.size()) - 1))];
  return out;
}

// sidesDiffer's verdict on the sides of a span's ends (sideOf's +1, -1, or 0 for "within
// rounding", which counts as both).
bool sidesDifferBetween(int first, int last) { return first == 0 || last == 0 || first != last; }

// (c - lines[i]) / (lines[i + 1] - lines[i]), the position of c in cell i; by the exact inverse
// when the spacing is an even power of two (evenPowerOfTwoSpacing), with the same bits.
double cellFraction(double c, const std::vector<double>& lines, size_t i, bool powerOfTwoSpacing,
                    double invSpacing) {
  const double offset = c - lines[i];
  return powerOfTwoSpacing ? offset * invSpacing : offset / (lines[i + 1] - lines[i]);
}

// True if every cell of `lines` is exactly as wide as the first and that width is a power of
// two: then (c - lines[i]) / width and (c - lines[i]) * (1 / width) are the same real number,
// both correctly rounded, so the multiplication gives the division's bits at a fraction of its
// latency (whole-metre cells of 1, 2, 4, 8 ... m below 2^24 m are exact floats).
bool evenPowerOfTwoSpacing(const std::vector<double>& lines) {
  if (lines.size() < 2) return false;
  const double width = lines[1] - lines[0];
  int exponent = 0;
  if (!(width > 0) || std::frexp(width, &exponent) != 0.5) return false;
  for (size_t i = 1; i + 1 < lines.size(); ++i)
    if (lines[i + 1] - lines[i] != width) return false;
  return true;
}

// True if the box [lo, hi] holds both ends of origin + t * direction, t in [tNear, tFar],
// by a margin far above the rounding of clipToBounds' slab quotients: every slab's entry then
// lies before tNear and its exit after tFar, so the clip would return [tNear, tFar] exactly
// (its pad only ever widens towards them). Saves the six divisions for the common segment that
// starts and ends over the terrain.
[[gnu::always_inline]] inline bool spanInsideBox(const glm::dvec3& o, const glm::dvec3& d,
                                                 double tNear, double tFar, const glm::dvec3& lo,
                                                 const glm::dvec3& hi) {
  if (!std::isfinite(tFar)) return false;
  for (int a = 0; a < 3; ++a) {
    const double start = o[a] + tNear * d[a], end = o[a] + tFar * d[a];
    const double margin = 1e-9 * (std::abs(lo[a]) + std::abs(hi[a]) + std::abs(o[a]) +
                                  std::abs(tNear * d[a]) + std::abs(tFar * d[a]));
    if (!(std::min(start, end) >= lo[a] + margin && std::max(start, end) <= hi[a] - margin))
      return false;
  }
  return true;
}

}  // namespace

HeightfieldTracer::HeightfieldTracer(const Heightfield& hf)
    : heightfield_(hf),
      xLines_(vertexLines(hf.cols(), hf.cellM())),
      yLines_(vertexLines(hf.rows(), hf.cellM())),
      blocksX_((hf.cols() - 2) / kBlockCells + 1),
      blocksY_((hf.rows() - 2) / kBlockCells + 1),
      minHeight_(hf.minHeight()),
      maxHeight_(hf.maxHeight()) {
  xBlockLines_ = everyNthLine(xLines_, kBlockCells, blocksX_);
  yBlockLines_ = everyNthLine(yLines_, kBlockCells, blocksY_);
  blockMin_.assign(size_t(blocksX_) * size_t(blocksY_), std::numeric_limits<float>::infinity());
  blockMax_.assign(blockMin_.size(), -std::numeric_limits<float>::infinity());
  // A block's range covers its border vertices too (they belong to its cells).
  for (int iy = 0; iy < hf.rows(); ++iy) {
    for (int ix = 0; ix < hf.cols(); ++ix) {
      const float h = hf.at(ix, iy);
      for (int by = std::max(0, (iy - 1) / kBlockCells);
           by <= std::min(blocksY_ - 1, iy / kBlockCells); ++by) {
        for (int bx = std::max(0, (ix - 1) / kBlockCells);
             bx <= std::min(blocksX_ - 1, ix / kBlockCells); ++bx) {
          const size_t b = size_t(by) * size_t(blocksX_) + size_t(bx);
          blockMin_[b] = std::min(blockMin_[b], h);
          blockMax_[b] = std::max(blockMax_[b], h);
        }
      }
    }
  }
  buildSuperblocks();
  xInvSpacing_ = 1.0 / (xLines_[1] - xLines_[0]);
  yInvSpacing_ = 1.0 / (yLines_[1] - yLines_[0]);
  xPowerOfTwoSpacing_ = evenPowerOfTwoSpacing(xLines_);
  yPowerOfTwoSpacing_ = evenPowerOfTwoSpacing(yLines_);
  double slopeX = 0, slopeY = 0;
  for (int iy = 0; iy < hf.rows(); ++iy) {
    for (int ix = 0; ix < hf.cols(); ++ix) {
      const double h = hf.at(ix, iy);
      if (ix + 1 < hf.cols())
        slopeX = std::max(slopeX, std::abs(hf.at(ix + 1, iy) - h) /
                                      (xLines_[size_t(ix) + 1] - xLines_[size_t(ix)]));
      if (iy + 1 < hf.rows())
        slopeY = std::max(slopeY, std::abs(hf.at(ix, iy + 1) - h) /
                                      (yLines_[size_t(iy) + 1] - yLines_[size_t(iy)]));
    }
  }
  // Widened against the rounding of the quotients: it only has to bound from above.
  slopeBound_ = (slopeX + slopeY) * (1.0 + 1e-9);
}

void HeightfieldTracer::buildSuperblocks() {
  supersX_ = (blocksX_ - 1) / kSuperBlocks + 1;
  supersY_ = (blocksY_ - 1) / kSuperBlocks + 1;
  xSuperLines_ = everyNthLine(xBlockLines_, kSuperBlocks, supersX_);
  ySuperLines_ = everyNthLine(yBlockLines_, kSuperBlocks, supersY_);
  superMin_.assign(size_t(supersX_) * size_t(supersY_), std::numeric_limits<float>::infinity());
  superMax_.assign(superMin_.size(), -std::numeric_limits<float>::infinity());
  for (int by = 0; by < blocksY_; ++by) {
    for (int bx = 0; bx < blocksX_; ++bx) {
      const size_t b = size_t(by) * size_t(blocksX_) + size_t(bx);
      const size_t s = size_t(by / kSuperBlocks) * size_t(supersX_) + size_t(bx / kSuperBlocks);
      superMin_[s] = std::min(superMin_[s], blockMin_[b]);
      superMax_[s] = std::max(superMax_[s], blockMax_[b]);
    }
  }
}

HeightfieldTracer::Interval HeightfieldTracer::clipToBounds(const glm::dvec3& o,
                                                            const glm::dvec3& d, double tNear,
                                                            double tFar) const {
  // Slab test (Kay & Kajiya 1986) against the terrain's bounding box.
  const glm::dvec3 lo(xLines_.front(), yLines_.front(), double(minHeight_));
  const glm::dvec3 hi(xLines_.back(), yLines_.back(), double(maxHeight_));
  if (spanInsideBox(o, d, tNear, tFar, lo, hi)) return {tNear, tFar};
  double begin = tNear, end = tFar;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return {kInf, -kInf};
      continue;
    }
    const double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    begin = std::max(begin, std::min(t0, t1));
    end = std::min(end, std::max(t0, t1));
  }
  // Widen by far more than the divisions' rounding: the walk only needs a superset.
  const double pad = 1e-9 * (1.0 + std::abs(begin) + (std::isfinite(end) ? std::abs(end) : 0.0));
  return {std::max(tNear, begin - pad), std::min(tFar, end + pad)};
}

bool HeightfieldTracer::mayHit(const glm::dvec3& origin, const glm::dvec3& direction, double tNear,
                               double tFar) const {
  const Interval span = clipToBounds(origin, direction, tNear, tFar);
  return span.begin <= span.end;
}

double HeightfieldTracer::surfaceHeight(double x, double y) const {
  const int ix = cellIndex(xLines_.data(), heightfield_.cols() - 1, x, xInvSpacing_);
  const int iy = cellIndex(yLines_.data(), heightfield_.rows() - 1, y, yInvSpacing_);
  const size_t i = size_t(ix), j = size_t(iy);
  const double u =
      std::clamp(cellFraction(x, xLines_, i, xPowerOfTwoSpacing_, xInvSpacing_), 0.0, 1.0);
  const double v =
      std::clamp(cellFraction(y, yLines_, j, yPowerOfTwoSpacing_, yInvSpacing_), 0.0, 1.0);
  const double h0 = heightfield_.at(ix, iy), h1 = heightfield_.at(ix + 1, iy);
  const double h2 = heightfield_.at(ix + 1, iy + 1), h3 = heightfield_.at(ix, iy + 1);
  // The split of intersectCell: (v0 v1 v3) below the diagonal u + v = 1, (v2 v3 v1) above.
  if (u + v <= 1.0) return h0 + u * (h1 - h0) + v * (h3 - h0);
  return h2 + (1.0 - u) * (h3 - h2) + (1.0 - v) * (h1 - h2);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define WARPCHECK_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl")))
// GCC 12's AVX-512 headers start masked intrinsics from an undefined register (harmless).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
namespace {

// cellIndex's first walk, `while (i > 0 && coord < lines[i]) --i`: the lanes that would step.
WARPCHECK_AVX512 inline __mmask8 walksDown(const double* lines, __m512d coord, __m256i i) {
  return __mmask8(_mm256_cmpgt_epi32_mask(i, _mm256_setzero_si256()) &
                  _mm512_cmp_pd_mask(coord, _mm512_i32gather_pd(i, lines, 8), _CMP_LT_OQ));
}

// Its second walk, `while (i < cells - 1 && coord >= lines[i + 1]) ++i`: likewise.
WARPCHECK_AVX512 inline __mmask8 walksUp(const double* lines, int cells, __m512d coord, __m256i i) {
  const __m256i next = _mm256_add_epi32(i, _mm256_set1_epi32(1));
  return __mmask8(_mm256_cmplt_epi32_mask(i, _mm256_set1_epi32(cells - 1)) &
                  _mm512_cmp_pd_mask(coord, _mm512_i32gather_pd(next, lines, 8), _CMP_GE_OQ));
}

// Eight of cellIndex at once: its first guess, then one step of each walk; the mask is false
// for the lanes that would walk further (surfaceHeights then asks cellIndex itself).
WARPCHECK_AVX512 inline __mmask8 cellIndex8(const double* lines, int cells, __m512d coord,
                                            double invSpacing, __m256i& index) {
  const __m512d guess =
      _mm512_mul_pd(_mm512_sub_pd(coord, _mm512_set1_pd(lines[0])), _mm512_set1_pd(invSpacing));
  const __mmask8 positive = _mm512_cmp_pd_mask(guess, _mm512_setzero_pd(), _CMP_GT_OQ);
  const __m512d capped = _mm512_min_pd(guess, _mm512_set1_pd(double(cells - 1)));
  __m256i i = _mm256_maskz_mov_epi32(positive, _mm512_cvttpd_epi32(capped));
  const __m256i one = _mm256_set1_epi32(1);
  i = _mm256_mask_sub_epi32(i, walksDown(lines, coord, i), i, one);
  __mmask8 settled = __mmask8(~walksDown(lines, coord, i));
  i = _mm256_mask_add_epi32(i, walksUp(lines, cells, coord, i), i, one);
  settled &= __mmask8(~walksUp(lines, cells, coord, i));
  index = i;
  return settled;
}

// std::clamp(v, 0.0, 1.0) lane by lane, NaN kept.
WARPCHECK_AVX512 inline __m512d clamp01(__m512d v) {
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  v = _mm512_mask_mov_pd(v, _mm512_cmp_pd_mask(v, zero, _CMP_LT_OQ), zero);
  return _mm512_mask_mov_pd(v, _mm512_cmp_pd_mask(one, v, _CMP_LT_OQ), one);
}

// cellFraction, clamped to [0, 1] as surfaceHeight clamps it.
WARPCHECK_AVX512 inline __m512d cellFraction8(__m512d c, const double* lines, __m256i i,
                                              bool powerOfTwoSpacing, double invSpacing) {
  const __m512d start = _mm512_i32gather_pd(i, lines, 8);
  const __m512d offset = _mm512_sub_pd(c, start);
  if (powerOfTwoSpacing) return clamp01(_mm512_mul_pd(offset, _mm512_set1_pd(invSpacing)));
  const __m256i next = _mm256_add_epi32(i, _mm256_set1_epi32(1));
  const __m512d width = _mm512_sub_pd(_mm512_i32gather_pd(next, lines, 8), start);
  return clamp01(_mm512_div_pd(offset, width));
}

WARPCHECK_AVX512 inline __m512d gatherHeights(const float* heights, __m256i at) {
  return _mm512_cvtps_pd(_mm256_i32gather_ps(heights, at, 4));
}

}  // namespace

// surfaceHeight's arithmetic, operation for operation (the project builds with
// -ffp-contract=off, so nothing is fused), on eight points.
WARPCHECK_AVX512 void HeightfieldTracer::surfaceHeights8(const double* xs, const double* ys,
                                                         double* out) const {
  const __m512d x = _mm512_loadu_pd(xs), y = _mm512_loadu_pd(ys);
  __m256i ix, iy;
  const __mmask8 settled =
      cellIndex8(xLines_.data(), heightfield_.cols() - 1, x, xInvSpacing_, ix) &
      cellIndex8(yLines_.data(), heightfield_.rows() - 1, y, yInvSpacing_, iy);
  const __m512d u = cellFraction8(x, xLines_.data(), ix, xPowerOfTwoSpacing_, xInvSpacing_);
  const __m512d v = cellFraction8(y, yLines_.data(), iy, yPowerOfTwoSpacing_, yInvSpacing_);
  const float* heights = heightfield_.heights().data();
  const __m256i one = _mm256_set1_epi32(1), cols = _mm256_set1_epi32(heightfield_.cols());
  const __m256i v0 = _mm256_add_epi32(_mm256_mullo_epi32(iy, cols), ix);  // vertex (ix, iy)
  const __m256i v3 = _mm256_add_epi32(v0, cols);                          // (ix, iy + 1)
  const __m512d h0 = gatherHeights(heights, v0);
  const __m512d h1 = gatherHeights(heights, _mm256_add_epi32(v0, one));
  const __m512d h2 = gatherHeights(heights, _mm256_add_epi32(v3, one));
  const __m512d h3 = gatherHeights(heights, v3);
  const __m512d oneD = _mm512_set1_pd(1.0);
  // h0 + u (h1 - h0) + v (h3 - h0) below the diagonal, h2 + (1 - u)(h3 - h2) + (1 - v)(h1 - h2)
  // above it, summed left to right as there.
  const __m512d lower = _mm512_add_pd(_mm512_add_pd(h0, _mm512_mul_pd(u, _mm512_sub_pd(h1, h0))),
                                      _mm512_mul_pd(v, _mm512_sub_pd(h3, h0)));
  const __m512d upper =
      _mm512_add_pd(_mm512_add_pd(h2, _mm512_mul_pd(_mm512_sub_pd(oneD, u), _mm512_sub_pd(h3, h2))),
                    _mm512_mul_pd(_mm512_sub_pd(oneD, v), _mm512_sub_pd(h1, h2)));
  const __mmask8 belowDiagonal = _mm512_cmp_pd_mask(_mm512_add_pd(u, v), oneD, _CMP_LE_OQ);
  _mm512_storeu_pd(out, _mm512_mask_mov_pd(upper, belowDiagonal, lower));
  for (int k = 0; k < 8; ++k)
    if (!((settled >> k) & 1u)) out[k] = surfaceHeight(xs[k], ys[k]);
}
#pragma GCC diagnostic pop
#endif

void HeightfieldTracer::surfaceHeights(const double x[kLanes], const double y[kLanes],
                                       double out[kLanes]) const {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const bool avx512 = __builtin_cpu_supports("avx512f") &&
                             __builtin_cpu_supports("avx512dq") &&
                             __builtin_cpu_supports("avx512vl");
  if (avx512) {
    for (int k = 0; k < kLanes; k += 8) surfaceHeights8(x + k, y + k, out + k);
    return;
  }
#endif
  for (int k = 0; k < kLanes; ++k) out[k] = surfaceHeight(x[k], y[k]);
}

bool HeightfieldTracer::risesOutThroughTop(const glm::dvec3& o, const glm::dvec3& d, double tNear,
                                           double tFar) const {
  const double x0 = xLines_.front(), x1 = xLines_.back(), y0 = yLines_.front(), y1 = yLines_.back();
  const bool inside = o.x >= x0 && o.x <= x1 && o.y >= y0 && o.y <= y1 &&
                      o.z >= double(minHeight_) && o.z <= double(maxHeight_);
  if (!(d.z > 0) || !inside || tNear != 0) return false;
  const double tTop = (double(maxHeight_) - o.z) / d.z;
  if (!(tTop <= tFar)) return false;
  const double x = o.x + tTop * d.x, y = o.y + tTop * d.y;
  return x > x0 && x < x1 && y > y0 && y < y1;
}

int HeightfieldTracer::sideOf(const glm::dvec3& p) const {
  const int side = sideWithoutLookUp(p);
  return side != 2 ? side : sideAbove(p, surfaceHeight(p.x, p.y));
}

[[gnu::always_inline]] inline int HeightfieldTracer::sideWithoutLookUp(const glm::dvec3& p) const {
  // Above the highest or below the lowest vertex needs no look-up: most sky rays leave the
  // box through its top, and a look-up far from the camera is a cache miss.
  const double margin = 1e-6 * (1.0 + std::abs(p.z));
  if (p.z > double(maxHeight_) + margin) return 1;
  if (p.z < double(minHeight_) - margin) return -1;
  return 2;
}

[[gnu::always_inline]] inline int HeightfieldTracer::sideAbove(const glm::dvec3& p,
                                                               double surface) {
  const double above = p.z - surface;
  // Within rounding of the surface counts as both sides.
  return std::abs(above) <= 1e-9 * (1.0 + std::abs(p.z)) ? 0 : above > 0 ? 1 : -1;
}

bool HeightfieldTracer::sidesDiffer(const glm::dvec3& origin, const glm::dvec3& direction,
                                    Interval span, int startSide) const {
  if (!(span.begin <= span.end)) return false;
  if (!std::isfinite(span.end)) return true;  // no exit to test: let the traversal decide
  const int first = startSide != 2 ? startSide : sideOf(origin + span.begin * direction);
  return sidesDifferBetween(first, sideOf(origin + span.end * direction));
}

bool HeightfieldTracer::mayChangeSide(const glm::dvec3& origin, const glm::dvec3& direction,
                                      double tNear, double tFar) const {
  // The common sky ray, cheaply: from inside the box up through its top, above everything
  // there, so it changed side only if it started below the surface.
  if (risesOutThroughTop(origin, direction, tNear, tFar)) {
    const double above = origin.z - surfaceHeight(origin.x, origin.y);
    return !(above > 1e-9 * (1.0 + std::abs(origin.z)));
  }
  return sidesDiffer(origin, direction, clipToBounds(origin, direction, tNear, tFar), 2);
}

HeightfieldTracer::Fan HeightfieldTracer::fanFrom(const glm::dvec3& origin) const {
  return {origin, origin.z - surfaceHeight(origin.x, origin.y)};
}

[[gnu::always_inline]] inline int HeightfieldTracer::sideNearFan(const Fan& fan,
                                                                 const glm::dvec3& d,
                                                                 double t) const {
  // Between the origin and p = origin + t d the surface rises or falls by at most
  // slopeBound_ |t d_xy|, and p by |t d_z|: if the origin clears the surface by more than that
  // plus twice sideOf's rounding band, sideOf(p) would return the origin's side. (|x| + |y|
  // bounds the horizontal length from above, at a fraction of hypot's cost.)
  const double drift =
      std::abs(t) * (std::abs(d.z) + slopeBound_ * (std::abs(d.x) + std::abs(d.y)));
  const double pz = fan.origin.z + t * d.z;
  const double band = 2e-9 * (1.0 + std::abs(pz)) + 1e-12 * (1.0 + std::abs(fan.origin.z));
  if (fan.above - drift > band) return 1;
  if (fan.above + drift < -band) return -1;
  return 2;
}

bool HeightfieldTracer::mayChangeSide(const Fan& fan, const glm::dvec3& direction, double tNear,
                                      double tFar) const {
  if (risesOutThroughTop(fan.origin, direction, tNear, tFar))
    return !(fan.above > 1e-9 * (1.0 + std::abs(fan.origin.z)));  // as mayChangeSide's
  const Interval span = clipToBounds(fan.origin, direction, tNear, tFar);
  if (!(span.begin <= span.end)) return false;
  return sidesDiffer(fan.origin, direction, span, sideNearFan(fan, direction, span.begin));
}

uint32_t HeightfieldTracer::mayChangeSideLanes(const Fan& fan, const SegmentLanes& lanes) const {
  // mayChangeSide(fan, ...) unrolled for the common segment: it lies inside the box (so it
  // cannot rise out through the top, and the clip is [tNear, tFar]) and the fan proves its
  // start's side. Its end's side is then all that is left, and those look-ups go as one batch. Any
  // other lane takes mayChangeSide itself, so every decision is the same.
  const glm::dvec3 lo(xLines_.front(), yLines_.front(), double(minHeight_));
  const glm::dvec3 hi(xLines_.back(), yLines_.back(), double(maxHeight_));
  const double tFar = lanes.tFar;
  uint32_t result = 0, lookUps = 0;
  alignas(64) double endX[kLanes], endY[kLanes], endZ[kLanes], surface[kLanes];
  int startSide[kLanes];
  for (int k = 0; k < kLanes; ++k) {
    endX[k] = endY[k] = 0.0;
    if (!((lanes.mask >> k) & 1u)) continue;
    const glm::dvec3 d(lanes.dirX[k], lanes.dirY[k], lanes.dirZ[k]);
    const double tNear = lanes.tNear[k];
    // A span inside the box ends below its top, so it cannot rise out through it either. (An
    // empty span, tNear > tFar, is mayChangeSide's "false"; left to it.)
    const bool common = spanInsideBox(fan.origin, d, tNear, tFar, lo, hi) && tNear <= tFar;
    startSide[k] = common ? sideNearFan(fan, d, tNear) : 2;
    if (startSide[k] == 2) {
      result |= uint32_t(mayChangeSide(fan, d, tNear, tFar)) << k;
      continue;
    }
    const glm::dvec3 end = fan.origin + tFar * d;  // sidesDiffer's end point, the same bits
    const int side = sideWithoutLookUp(end);
    if (side != 2) {
      result |= uint32_t(sidesDifferBetween(startSide[k], side)) << k;
      continue;
    }
    endX[k] = end.x, endY[k] = end.y, endZ[k] = end.z;
    lookUps |= 1u << k;
  }
  if (!lookUps) return result;
  surfaceHeights(endX, endY, surface);
  for (int k = 0; k < kLanes; ++k) {
    if (!((lookUps >> k) & 1u)) continue;
    const int side = sideAbove({endX[k], endY[k], endZ[k]}, surface[k]);
    result |= uint32_t(sidesDifferBetween(startSide[k], side)) << k;
  }
  return result;
}

TerrainHit HeightfieldTracer::intersect(const glm::dvec3& origin, const glm::dvec3& direction,
                                        double tNear, double tFar) const {
  return HeightfieldRay(*this, origin, direction, tNear, tFar).trace();
}

}  // namespace warpcheck
