#pragma once
/// A regular terrain grid z = h(x, y) (docs/design.md §2: x east, y north, z up, metres) with its
/// origin at the south-west corner, and the seeded noise that generates procedural terrain.
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <string>
#include <vector>

#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

/// Heights stored south row first: vertex (ix, iy) sits at x = ix * cell, y = iy * cell.
/// Heights are float because that is what Embree traces.
class Heightfield {
 public:
  Heightfield() = default;
  /// `heights` has cols * rows entries, index iy * cols + ix. Requires cols, rows >= 2.
  Heightfield(int cols, int rows, double cellM, std::vector<float> heights);

  int cols() const { return cols_; }
  int rows() const { return rows_; }
  double cellM() const { return cellM_; }
  double extentXM() const { return (cols_ - 1) * cellM_; }
  double extentYM() const { return (rows_ - 1) * cellM_; }
  size_t vertexCount() const { return heights_.size(); }
  float at(int ix, int iy) const { return heights_[size_t(iy) * cols_ + ix]; }
  std::span<const float> heights() const { return heights_; }
  float minHeight() const { return minHeight_; }
  float maxHeight() const { return maxHeight_; }

  /// Height of the traced surface at (x, y): each cell is split along the diagonal from its
  /// south-east to its north-west vertex, exactly as Embree splits quads and grid cells
  /// (v0 v1 v3 and v2 v3 v1), and interpolated linearly on each triangle. Exact at vertices.
  /// Points outside the grid are clamped to its border.
  double heightAt(double x, double y) const;
  /// Upward unit normal of the triangle containing (x, y).
  glm::dvec3 normalAt(double x, double y) const;

 private:
  int cols_ = 0, rows_ = 0;
  double cellM_ = 1;
  std::vector<float> heights_;
  float minHeight_ = 0, maxHeight_ = 0;
};

/// Seeded 2D value noise in [-1, 1] with unit feature size (integer lattice), C2-smooth
/// (quintic fade). Pure integer hashing and double arithmetic: identical on every platform.
double valueNoise(uint64_t seed, double x, double y);

/// Fractal sum of `octaves` value-noise octaves, normalised to [-1, 1].
double fractalNoise(uint64_t seed, double x, double y, int octaves, double lacunarity, double gain);

/// 64-bit mixing hash (SplitMix64 finaliser) for seeded, per-item random numbers.
uint64_t hashMix(uint64_t x);
/// Uniform double in [0, 1) from a hash value.
inline double unitFromHash(uint64_t h) { return double(h >> 11) * 0x1.0p-53; }

/// Builds the procedural terrain of the default scene (docs/design.md §1) (parallel, deterministic).
Heightfield makeProceduralHeightfield(const ProceduralTerrainDesc& desc);

/// Reads a heightmap with OpenImageIO (first channel; integer formats as their raw integer).
/// Missing, corrupt or oversized images are InputErrors naming `sceneFile` and "/terrain/file".
Heightfield loadHeightmap(const HeightmapTerrainDesc& desc, const std::string& sceneFile);

/// Builds the heightfield a terrain description asks for.
Heightfield makeHeightfield(const TerrainDesc& desc, const std::string& sceneFile);

}  // namespace warpcheck
