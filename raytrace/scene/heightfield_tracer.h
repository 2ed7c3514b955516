#pragma once
/// Exact double-precision ray casting of a Heightfield's traced surface: the terrain's
/// fallback when Embree reports a miss, and the independent reference tracer of the tests.
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

namespace warpcheck {

class Heightfield;

/// A hit of HeightfieldTracer::intersect.
struct TerrainHit {
  double t = INFINITY;     ///< hit point = origin + t * direction; +inf for no hit
  glm::dvec3 normal{0.0};  ///< geometric normal of the hit triangle (unnormalised, z >= 0)
  bool hit() const { return t != INFINITY; }
};

/// Traces the same triangles Embree traces for the terrain: vertex (ix, iy) at
/// (float(ix * cell), float(iy * cell), height), each cell split along its south-east to
/// north-west diagonal into (v0 v1 v3) and (v2 v3 v1) (Heightfield::heightAt). Cells are
/// walked in ray order by a 2-D DDA (Amanatides & Woo 1987) under coarser DDAs over blocks
/// and superblocks of cells that skip the ones the ray passes above or below; each cell's two
/// triangles get Woop, Benthin & Wald's watertight test (JCGT 2(1), 2013) with sign-exact edge
/// functions, so a ray through an edge, a vertex or a diagonal hits at least one of the triangles
/// that share it. Thread-safe and deterministic; keeps a reference to the heightfield.
class HeightfieldTracer {
 public:
  explicit HeightfieldTracer(const Heightfield& heightfield);

  /// The first hit of origin + t * direction with t in (tNear, tFar], or no hit.
  TerrainHit intersect(const glm::dvec3& origin, const glm::dvec3& direction, double tNear,
                       double tFar) const;

  /// True if the ray's part with t in (tNear, tFar] enters the terrain's bounding box (its 2-D
  /// footprint crosses the extent between the lowest and highest vertex): only such rays can
  /// hit, and only they are re-traced when Embree reports a miss.
  bool mayHit(const glm::dvec3& origin, const glm::dvec3& direction, double tNear,
              double tFar) const;

  /// True if that part of the ray starts and ends on different sides of the surface, or
  /// within rounding of it: it crosses the surface an odd number of times, so it must hit,
  /// and an Embree miss of it is a leak. (A ray ending on the side it started crosses an even
  /// number of times — none for every ray that truly misses.)
  bool mayChangeSide(const glm::dvec3& origin, const glm::dvec3& direction, double tNear,
                     double tFar) const;

  /// A fan of segments from one origin (the occlusion test's target camera): the origin's
  /// height above the surface, looked up once for all of them.
  struct Fan {
    glm::dvec3 origin{0.0};
    double above = 0;  ///< origin.z - surfaceHeight(origin.x, origin.y)
  };
  Fan fanFrom(const glm::dvec3& origin) const;

  /// mayChangeSide(fan.origin, direction, tNear, tFar), decision for decision, without the
  /// start's height look-up where the surface's slope bound already fixes the start's side
  /// (a start within tNear of an origin well above or below the surface).
  bool mayChangeSide(const Fan& fan, const glm::dvec3& direction, double tNear, double tFar) const;

  /// A packet of segments from a fan's origin (Embree's ray-packet layout): lane k runs along
  /// (dirX[k], dirY[k], dirZ[k]) over t in (tNear[k], tFar], for the lanes set in `mask`.
  static constexpr int kLanes = 16;
  struct SegmentLanes {
    const float* dirX;
    const float* dirY;
    const float* dirZ;
    const float* tNear;
    double tFar;
    uint32_t mask;
  };
  /// mayChangeSide(fan, direction k, tNear[k], tFar) of every lane in `lanes.mask`, as a bit
  /// mask, decision for decision; the end points' surface look-ups go as one batch.
  uint32_t mayChangeSideLanes(const Fan& fan, const SegmentLanes& lanes) const;

  /// Height of the traced surface at (x, y) on the float vertex grid; clamps to the border.
  double surfaceHeight(double x, double y) const;

  /// surfaceHeight(x[k], y[k]) for k < kLanes, the same bits: eight points per instruction
  /// where the CPU has AVX-512, which hides the height loads' cache misses behind each other.
  void surfaceHeights(const double x[kLanes], const double y[kLanes], double out[kLanes]) const;

 private:
  struct Interval {
    double begin, end;
  };
  /// True if the ray starts inside the box at t = 0 and leaves it through its top face.
  bool risesOutThroughTop(const glm::dvec3& origin, const glm::dvec3& direction, double tNear,
                          double tFar) const;
  Interval clipToBounds(const glm::dvec3& origin, const glm::dvec3& direction, double tNear,
                        double tFar) const;
  /// +1 above the surface, -1 below, 0 within rounding of it (mayChangeSide's side test).
  int sideOf(const glm::dvec3& p) const;
  /// sideOf's answer where the box alone decides it (above or below every vertex), else 2.
  int sideWithoutLookUp(const glm::dvec3& p) const;
  /// sideOf's answer for p over a surface at height `surface` (= surfaceHeight(p.x, p.y)).
  static int sideAbove(const glm::dvec3& p, double surface);
  /// surfaceHeights for eight points in AVX-512 (only called where the CPU has it).
  void surfaceHeights8(const double* x, const double* y, double* out) const;
  /// The side of origin + t * direction if `fan` proves it, else 2 (unknown).
  int sideNearFan(const Fan& fan, const glm::dvec3& direction, double t) const;
  /// mayChangeSide on the clipped span with the start's side given (or 2: look it up).
  bool sidesDiffer(const glm::dvec3& origin, const glm::dvec3& direction, Interval span,
                   int startSide) const;

  void buildSuperblocks();

  const Heightfield& heightfield_;
  std::vector<double> xLines_, yLines_;            ///< vertex coordinates, as Embree has them
  std::vector<double> xBlockLines_, yBlockLines_;  ///< block borders (every kBlockCells)
  std::vector<float> blockMin_, blockMax_;         ///< height range of each block's vertices
  int blocksX_ = 0, blocksY_ = 0;
  std::vector<double> xSuperLines_, ySuperLines_;  ///< superblock borders (every kSuperBlocks)
  std::vector<float> superMin_, superMax_;         ///< height range of each superblock
  int supersX_ = 0, supersY_ = 0;
  float minHeight_ = 0, maxHeight_ = 0;
  double xInvSpacing_ = 1, yInvSpacing_ = 1;  ///< first-guess factors of the cell look-up
  /// Every cell equally wide, a power of two: the inverse spacing is exact (surfaceHeight).
  bool xPowerOfTwoSpacing_ = false, yPowerOfTwoSpacing_ = false;
  /// Bounds |h(a) - h(b)| / |a - b| over the surface: the largest x-edge slope plus the
  /// largest y-edge slope (a triangle's gradient is one of each).
  double slopeBound_ = 0;

  friend struct HeightfieldRay;
};

}  // namespace warpcheck
