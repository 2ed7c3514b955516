#include <warpcheck/raytrace/heightfield_tracer.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <warpcheck/raytrace/heightfield.h>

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
  const double u = std::clamp((x - xLines_[i]) / (xLines_[i + 1] - xLines_[i]), 0.0, 1.0);
  const double v = std::clamp((y - yLines_[j]) / (yLines_[j + 1] - yLines_[j]), 0.0, 1.0);
  const double h0 = heightfield_.at(ix, iy), h1 = heightfield_.at(ix + 1, iy);
  const double h2 = heightfield_.at(ix + 1, iy + 1), h3 = heightfield_.at(ix, iy + 1);
  // The split of intersectCell: (v0 v1 v3) below the diagonal u + v = 1, (v2 v3 v1) above.
  if (u + v <= 1.0) return h0 + u * (h1 - h0) + v * (h3 - h0);
  return h2 + (1.0 - u) * (h3 - h2) + (1.0 - v) * (h1 - h2);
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
  // Above the highest or below the lowest vertex needs no look-up: most sky rays leave the
  // box through its top, and a look-up far from the camera is a cache miss.
  const double margin = 1e-6 * (1.0 + std::abs(p.z));
  if (p.z > double(maxHeight_) + margin) return 1;
  if (p.z < double(minHeight_) - margin) return -1;
  const double above = p.z - surfaceHeight(p.x, p.y);
  // Within rounding of the surface counts as both sides.
  return std::abs(above) <= 1e-9 * (1.0 + std::abs(p.z)) ? 0 : above > 0 ? 1 : -1;
}

bool HeightfieldTracer::sidesDiffer(const glm::dvec3& origin, const glm::dvec3& direction,
                                    Interval span, int startSide) const {
  if (!(span.begin <= span.end)) return false;
  if (!std::isfinite(span.end)) return true;  // no exit to test: let the traversal decide
  const int first = startSide != 2 ? startSide : sideOf(origin + span.begin * direction);
  const int last = sideOf(origin + span.end * direction);
  return first == 0 || last == 0 || first != last;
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

int HeightfieldTracer::sideNearFan(const Fan& fan, const glm::dvec3& d, double t) const {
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

TerrainHit HeightfieldTracer::intersect(const glm::dvec3& origin, const glm::dvec3& direction,
                                        double tNear, double tFar) const {
  return HeightfieldRay(*this, origin, direction, tNear, tFar).trace();
}

}  // namespace warpcheck
