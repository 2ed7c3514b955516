#include <warpcheck/raytrace/scene/heightfield.h>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>

namespace warpcheck {

Heightfield::Heightfield(int cols, int rows, double cellM, std::vector<float> heights)
    : cols_(cols), rows_(rows), cellM_(cellM), heights_(std::move(heights)) {
  if (cols < 2 || rows < 2 || heights_.size() != size_t(cols) * size_t(rows) || !(cellM > 0)) {
    throw RuntimeFailure(fmt::format("Heightfield: inconsistent grid {} x {}, {} heights, cell {}",
                                     cols, rows, heights_.size(), cellM));
  }
  const auto [lo, hi] = std::minmax_element(heights_.begin(), heights_.end());
  minHeight_ = *lo;
  maxHeight_ = *hi;
}

namespace {

// Cell containing (x, y) and the local coordinates (u, v) in [0, 1] inside it; clamps to the grid.
struct CellPoint {
  int ix, iy;
  double u, v;
};

CellPoint locate(double x, double y, int cols, int rows, double cell) {
  const double fx = std::clamp(x / cell, 0.0, double(cols - 1));
  const double fy = std::clamp(y / cell, 0.0, double(rows - 1));
  const int ix = std::min(int(fx), cols - 2), iy = std::min(int(fy), rows - 2);
  return {ix, iy, fx - ix, fy - iy};
}

}  // namespace

double Heightfield::heightAt(double x, double y) const {
  const CellPoint c = locate(x, y, cols_, rows_, cellM_);
  const double h0 = at(c.ix, c.iy), h1 = at(c.ix + 1, c.iy);
  const double h2 = at(c.ix + 1, c.iy + 1), h3 = at(c.ix, c.iy + 1);
  // Embree's quad split (rtcore_geometry.h, RTC_GEOMETRY_TYPE_QUAD): triangles v0 v1 v3 and
  // v2 v3 v1, i.e. the diagonal u + v = 1.
  if (c.u + c.v <= 1.0) return h0 + c.u * (h1 - h0) + c.v * (h3 - h0);
  return h2 + (1.0 - c.u) * (h3 - h2) + (1.0 - c.v) * (h1 - h2);
}

glm::dvec3 Heightfield::normalAt(double x, double y) const {
  const CellPoint c = locate(x, y, cols_, rows_, cellM_);
  const double h0 = at(c.ix, c.iy), h1 = at(c.ix + 1, c.iy);
  const double h2 = at(c.ix + 1, c.iy + 1), h3 = at(c.ix, c.iy + 1);
  const bool lower = c.u + c.v <= 1.0;
  const double dhdx = (lower ? h1 - h0 : h2 - h3) / cellM_;
  const double dhdy = (lower ? h3 - h0 : h2 - h1) / cellM_;
  return glm::normalize(glm::dvec3(-dhdx, -dhdy, 1.0));
}

uint64_t hashMix(uint64_t x) {
  // SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

namespace {

double latticeValue(uint64_t seed, int64_t ix, int64_t iy) {
  // One SplitMix round over a seeded linear combination of the lattice coordinates is enough
  // for value noise (the seed itself went through hashMix already).
  const uint64_t h =
      hashMix(seed + uint64_t(ix) * 0x632BE59BD9B4E019ull + uint64_t(iy) * 0x8CB92BA72F3D8DD7ull);
  return 2.0 * unitFromHash(h) - 1.0;
}

double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

}  // namespace

double valueNoise(uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = int64_t(fx), iy = int64_t(fy);
  const double u = fade(x - fx), v = fade(y - fy);
  const double a = latticeValue(seed, ix, iy), b = latticeValue(seed, ix + 1, iy);
  const double c = latticeValue(seed, ix, iy + 1), d = latticeValue(seed, ix + 1, iy + 1);
  const double bottom = a + u * (b - a), top = c + u * (d - c);
  return bottom + v * (top - bottom);
}

double fractalNoise(uint64_t seed, double x, double y, int octaves, double lacunarity,
                    double gain) {
  double sum = 0, norm = 0, amplitude = 1;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * valueNoise(hashMix(seed + uint64_t(o)), x, y);
    norm += amplitude;
    amplitude *= gain;
    // Rotate every octave by the exact Pythagorean angle (0.8, 0.6) so the lattice axes of the
    // octaves do not line up (value noise shows its grid otherwise), then scale.
    const double rx = 0.8 * x - 0.6 * y, ry = 0.6 * x + 0.8 * y;
    x = rx * lacunarity + 17.31;
    y = ry * lacunarity - 9.71;
  }
  return sum / norm;
}

Heightfield makeProceduralHeightfield(const ProceduralTerrainDesc& d) {
  const int cols = int(std::ceil(d.sizeXM / d.cellM - 1e-9)) + 1;
  const int rows = int(std::ceil(d.sizeYM / d.cellM - 1e-9)) + 1;
  std::vector<float> heights(size_t(cols) * size_t(rows));
  const uint64_t seed = hashMix(d.seed);
  // Value noise has variance about 1/4 of its range; scaling by 2 makes amplitude_m close to
  // the peak deviation from base_height_m.
  tbb::parallel_for(0, rows, [&](int iy) {
    for (int ix = 0; ix < cols; ++ix) {
      const double n = fractalNoise(seed, ix * d.cellM / d.wavelengthM,
                                    iy * d.cellM / d.wavelengthM, d.octaves, d.lacunarity, d.gain);
      heights[size_t(iy) * cols + ix] = float(d.baseHeightM + 2.0 * d.amplitudeM * n);
    }
  });
  return Heightfield(cols, rows, d.cellM, std::move(heights));
}

namespace {

// Reads channel 0 as the stored type T and returns the raw values as double.
template <typename T>
std::vector<double> readChannel0(OIIO::ImageInput& in, OIIO::TypeDesc type, bool& ok) {
  const OIIO::ImageSpec& spec = in.spec();
  std::vector<T> raw(size_t(spec.width) * size_t(spec.height));
  ok = in.read_image(0, 0, 0, 1, type, raw.data());
  return std::vector<double>(raw.begin(), raw.end());
}

}  // namespace

Heightfield loadHeightmap(const HeightmapTerrainDesc& d, const std::string& sceneFile) {
  const std::string where = "/terrain/file";
  auto fail = [&](const std::string& what) {
    throw InputError(sceneFile, where, fmt::format("heightmap \"{}\": {}", d.file, what));
  };
  // A FIFO or device (/dev/zero) would make OpenImageIO block or read forever.
  if (const auto problem = inputFileProblem(d.resolvedPath, kMaxImageFileBytes)) {
    fail(*problem);
  }
  auto in = OIIO::ImageInput::open(d.resolvedPath);
  if (!in) fail(fmt::format("cannot read image ({})", OIIO::geterror()));
  const OIIO::ImageSpec spec = in->spec();
  // Check the header's size before allocating anything from it (docs/design.md §8).
  if (spec.width < 2 || spec.height < 2 || spec.width > kMaxTerrainSide ||
      spec.height > kMaxTerrainSide || (long long)spec.width * spec.height > kMaxTerrainVertices ||
      spec.depth > 1 || spec.nchannels < 1) {
    fail(fmt::format(
        "{} x {} x {} pixels, {} channels: need 2..{} per side, at most {} pixels, "
        "one depth slice",
        spec.width, spec.height, spec.depth, spec.nchannels, kMaxTerrainSide, kMaxTerrainVertices));
  }
  const double extentM = d.cellM * (std::max(spec.width, spec.height) - 1);
  if (!(extentM <= kMaxCoordinateM)) {
    fail(fmt::format("{} cells of {} m span {} m, above the cap of {:g} m (kMaxCoordinateM)",
                     std::max(spec.width, spec.height) - 1, d.cellM, extentM, kMaxCoordinateM));
  }
  // Integer formats are read as their raw integers (height = offset + scale x stored value).
  bool ok = false;
  std::vector<double> values;
  switch (spec.format.basetype) {
    case OIIO::TypeDesc::UINT8:
      values = readChannel0<uint8_t>(*in, spec.format, ok);
      break;
    case OIIO::TypeDesc::INT8:
      values = readChannel0<int8_t>(*in, spec.format, ok);
      break;
    case OIIO::TypeDesc::UINT16:
      values = readChannel0<uint16_t>(*in, spec.format, ok);
      break;
    case OIIO::TypeDesc::INT16:
      values = readChannel0<int16_t>(*in, spec.format, ok);
      break;
    case OIIO::TypeDesc::UINT32:
      values = readChannel0<uint32_t>(*in, spec.format, ok);
      break;
    case OIIO::TypeDesc::INT32:
      values = readChannel0<int32_t>(*in, spec.format, ok);
      break;
    default:
      values = readChannel0<float>(*in, OIIO::TypeDesc::FLOAT, ok);
      break;
  }
  if (!ok) fail(fmt::format("cannot decode pixels ({})", in->geterror()));
  in->close();

  const int cols = spec.width, rows = spec.height;
  std::vector<float> heights(values.size());
  for (int r = 0; r < rows; ++r) {
    // Image row 0 is the north edge; the grid stores the south row first.
    const int iy = rows - 1 - r;
    for (int c = 0; c < cols; ++c) {
      const double h = d.heightOffsetM + d.heightScaleM * values[size_t(r) * cols + c];
      if (!std::isfinite(h) || std::abs(h) > 1e6) {
        fail(
            fmt::format("pixel (column {}, row {}) gives height {}, not a finite value within "
                        "1e6 m",
                        c, r, h));
      }
      heights[size_t(iy) * cols + c] = float(h);
    }
  }
  return Heightfield(cols, rows, d.cellM, std::move(heights));
}

Heightfield makeHeightfield(const TerrainDesc& desc, const std::string& sceneFile) {
  return desc.type == TerrainDesc::Type::Procedural ? makeProceduralHeightfield(desc.procedural)
                                                    : loadHeightmap(desc.heightmap, sceneFile);
}

}  // namespace warpcheck
