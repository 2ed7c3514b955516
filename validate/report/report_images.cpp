#include <fmt/format.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/report/report_images.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace warpcheck::report {

namespace {

/// viridis at t = k/8, k = 0..8 (the nine-colour viridis of matplotlib / R's viridisLite).
constexpr std::array<Rgb8, 9> kViridisStops = {{{0x44, 0x01, 0x54},
                                                {0x47, 0x2D, 0x7B},
                                                {0x3B, 0x52, 0x8B},
                                                {0x2C, 0x72, 0x8E},
                                                {0x21, 0x90, 0x8C},
                                                {0x27, 0xAD, 0x81},
                                                {0x5D, 0xC8, 0x63},
                                                {0xAA, 0xDC, 0x32},
                                                {0xFD, 0xE7, 0x25}}};

constexpr Rgb8 kOutsideSet{0x80, 0x80, 0x80};
constexpr Rgb8 kMissing{0x00, 0x00, 0x00};

uint8_t lerp8(uint8_t a, uint8_t b, double f) {
  return uint8_t(std::lround(double(a) + (double(b) - double(a)) * f));
}

/// The 55 colours of the Middlebury wheel, as fractions in [0, 1]. Each segment ramps one
/// primary up or down while another stays at full value (Baker et al. 2011, colour coding).
std::vector<std::array<double, 3>> middleburyWheel() {
  struct Segment {
    int length;
    int fixed, ramp;  ///< channel held at 1, channel ramped
    bool up;          ///< ramp 0 → 1 (else 1 → 0)
  };
  constexpr std::array<Segment, 6> kSegments = {{{15, 0, 1, true},    // red → yellow
                                                 {6, 1, 0, false},    // yellow → green
                                                 {4, 1, 2, true},     // green → cyan
                                                 {11, 2, 1, false},   // cyan → blue
                                                 {13, 2, 0, true},    // blue → magenta
                                                 {6, 0, 2, false}}};  // magenta → red
  std::vector<std::array<double, 3>> wheel;
  for (const Segment& s : kSegments) {
    for (int i = 0; i < s.length; ++i) {
      std::array<double, 3> c{0, 0, 0};
      c[size_t(s.fixed)] = 1;
      const double ramp = std::floor(255.0 * i / s.length) / 255.0;
      c[size_t(s.ramp)] = s.up ? ramp : 1 - ramp;
      wheel.push_back(c);
    }
  }
  return wheel;
}

void put(std::vector<uint8_t>& px, size_t idx, Rgb8 c) {
  px[idx * 3] = c.r;
  px[idx * 3 + 1] = c.g;
  px[idx * 3 + 2] = c.b;
}

bool finite2(float a, float b) { return std::isfinite(a) && std::isfinite(b); }

void readFloatChannels(ExrReader& in,
                       const std::vector<std::pair<std::string, std::vector<float>*>>& wanted) {
  std::vector<ExrChannelIn> channels;
  for (const auto& [name, target] : wanted) {
    if (!in.hasChannel(name)) continue;
    target->assign(in.pixelCount(), NAN);
    channels.push_back({name, target->data(), nullptr, 1});
  }
  if (!channels.empty()) in.read(channels);
}

void readRgb(ExrReader& in, const std::string& prefix, std::vector<float>& rgb) {
  if (!in.hasChannel(prefix + ".R") || !in.hasChannel(prefix + ".G") ||
      !in.hasChannel(prefix + ".B")) {
    return;
  }
  rgb.assign(in.pixelCount() * 3, NAN);
  const std::array<ExrChannelIn, 3> channels = {{{prefix + ".R", rgb.data(), nullptr, 3},
                                                 {prefix + ".G", rgb.data() + 1, nullptr, 3},
                                                 {prefix + ".B", rgb.data() + 2, nullptr, 3}}};
  in.read(channels);
}

/// The contract makes "frame" and "base_frame" string attributes; an int attribute is read
/// too, so the report does not depend on which the writer picked.
std::string frameAttribute(const ExrReader& in, const std::string& name) {
  try {
    return in.findString(name).value_or("");
  } catch (const InputError&) {
    return std::to_string(in.requireInt(name));
  }
}

}  // namespace

std::string hexColour(Rgb8 c) { return fmt::format("#{:02X}{:02X}{:02X}", c.r, c.g, c.b); }

Rgb8 viridis(double t) {
  if (!(t > 0)) return kViridisStops.front();
  if (t >= 1) return kViridisStops.back();
  const double pos = t * double(kViridisStops.size() - 1);
  const size_t k = std::min(size_t(pos), kViridisStops.size() - 2);
  const double f = pos - double(k);
  const Rgb8 a = kViridisStops[k], b = kViridisStops[k + 1];
  return {lerp8(a.r, b.r, f), lerp8(a.g, b.g, f), lerp8(a.b, b.b, f)};
}

Rgb8 middleburyColour(double u, double v, double maxRadius) {
  static const std::vector<std::array<double, 3>> wheel = middleburyWheel();
  if (!std::isfinite(u) || !std::isfinite(v) || !(maxRadius > 0)) return kMissing;
  u /= maxRadius;
  v /= maxRadius;
  const double radius = std::sqrt(u * u + v * v);
  const double n = double(wheel.size());
  // Angle in [-1, 1] of the reversed vector, as in the published coding: rightwards (u > 0)
  // is red, downwards (v > 0) yellow, leftwards cyan, upwards blue-magenta.
  const double a = std::atan2(-v, -u) / std::numbers::pi;
  const double fk = (a + 1) / 2 * (n - 1);
  const size_t k0 = std::min(size_t(fk), wheel.size() - 1);
  const size_t k1 = (k0 + 1) % wheel.size();
  const double f = fk - double(k0);
  std::array<uint8_t, 3> out{};
  for (size_t c = 0; c < 3; ++c) {
    double col = (1 - f) * wheel[k0][c] + f * wheel[k1][c];
    col = radius <= 1 ? 1 - radius * (1 - col) : col * 0.75;
    out[c] = uint8_t(std::clamp(std::floor(255.0 * col), 0.0, 255.0));
  }
  return {out[0], out[1], out[2]};
}

WorstFrame readWorstFrame(const std::string& path) {
  ExrReader in(path);
  WorstFrame w;
  w.width = in.width();
  w.height = in.height();
  w.frame = frameAttribute(in, "frame");
  w.baseFrame = frameAttribute(in, "base_frame");
  readFloatChannels(in, {{"gt.u", &w.gtU},
                         {"gt.v", &w.gtV},
                         {"lf.u", &w.lfU},
                         {"lf.v", &w.lfV},
                         {"di.u", &w.diU},
                         {"di.v", &w.diV},
                         {"covered", &w.covered},
                         {"mask", &w.mask}});
  readRgb(in, "base", w.baseRgb);
  readRgb(in, "frame", w.frameRgb);
  readRgb(in, "splat", w.splatRgb);
  return w;
}

bool inAllSet(float maskValue) {
  return maskValue == float(PixelClass::Visible) || maskValue == float(PixelClass::Occluded) ||
         maskValue == float(PixelClass::OutOfFrame);
}

ErrorImageStats errorStats(const WorstFrame& w) {
  ErrorImageStats s;
  if (!w.hasFlows()) return s;
  std::vector<double> errors;
  double sum = 0;
  for (size_t i = 0; i < w.gtU.size(); ++i) {
    if (!w.mask.empty() && !inAllSet(w.mask[i])) continue;
    if (!finite2(w.gtU[i], w.gtV[i]) || !finite2(w.lfU[i], w.lfV[i])) continue;
    const double du = double(w.lfU[i]) - w.gtU[i], dv = double(w.lfV[i]) - w.gtV[i];
    const double e = std::sqrt(du * du + dv * dv);
    errors.push_back(e);
    sum += e;
  }
  s.pixels = errors.size();
  if (errors.empty()) return s;
  s.meanPx = sum / double(errors.size());
  s.maxPx = *std::max_element(errors.begin(), errors.end());
  // Nearest rank: the ceil(0.99 n)-th smallest (docs/metrics-notes.md).
  const size_t rank = size_t(std::ceil(0.99 * double(errors.size())));
  std::nth_element(errors.begin(), errors.begin() + long(rank - 1), errors.end());
  s.p99Px = errors[rank - 1];
  // A nice round top of scale at or above p99, so a few outliers do not wash the map out; the
  // colour bar says "≥" when pixels are clipped. All-zero errors keep a 1 px scale.
  if (s.p99Px > 0) {
    const double raw = s.p99Px;
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / magnitude;
    const double nice = f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10;
    s.scaleMaxPx = nice * magnitude;
  }
  s.clipped = s.maxPx > s.scaleMaxPx;
  return s;
}

void writeErrorHeatmap(const std::string& path, const WorstFrame& w, const ErrorImageStats& stats) {
  const size_t n = size_t(w.width) * size_t(w.height);
  std::vector<uint8_t> px(n * 3);
  for (size_t i = 0; i < n; ++i) {
    if (!w.mask.empty() && !inAllSet(w.mask[i])) {
      put(px, i, kOutsideSet);
    } else if (!finite2(w.gtU[i], w.gtV[i]) || !finite2(w.lfU[i], w.lfV[i])) {
      put(px, i, kMissing);
    } else {
      const double du = double(w.lfU[i]) - w.gtU[i], dv = double(w.lfV[i]) - w.gtV[i];
      put(px, i, viridis(std::sqrt(du * du + dv * dv) / stats.scaleMaxPx));
    }
  }
  writeImage8(path, w.width, w.height, 3, px.data());
}

std::vector<std::string> viridisStrip(int count) {
  std::vector<std::string> out;
  for (int i = 0; i < count; ++i) out.push_back(hexColour(viridis((i + 0.5) / count)));
  return out;
}

double flowMaxRadius(const WorstFrame& w) {
  double r = 0;
  auto scan = [&](const std::vector<float>& u, const std::vector<float>& v) {
    for (size_t i = 0; i < u.size() && i < v.size(); ++i) {
      if (!w.mask.empty() && w.mask[i] == float(PixelClass::Behind)) continue;
      if (finite2(u[i], v[i])) r = std::max(r, std::hypot(double(u[i]), double(v[i])));
    }
  };
  scan(w.gtU, w.gtV);
  scan(w.lfU, w.lfV);
  return r > 0 ? r : 1;
}

void writeFlowImage(const std::string& path, int width, int height, const std::vector<float>& u,
                    const std::vector<float>& v, double maxRadius) {
  const size_t n = size_t(width) * size_t(height);
  std::vector<uint8_t> px(n * 3);
  for (size_t i = 0; i < n; ++i) put(px, i, middleburyColour(u[i], v[i], maxRadius));
  writeImage8(path, width, height, 3, px.data());
}

void writeColourWheel(const std::string& path, int size) {
  std::vector<uint8_t> px(size_t(size) * size_t(size) * 4, 0);
  const double c = size / 2.0, radius = size / 2.0 - 1;
  for (int j = 0; j < size; ++j) {
    for (int i = 0; i < size; ++i) {
      const double u = (i + 0.5 - c) / radius, v = (j + 0.5 - c) / radius;
      const size_t idx = (size_t(j) * size_t(size) + size_t(i)) * 4;
      if (u * u + v * v > 1) continue;  // transparent outside the rim
      const Rgb8 col = middleburyColour(u, v, 1.0);
      px[idx] = col.r;
      px[idx + 1] = col.g;
      px[idx + 2] = col.b;
      px[idx + 3] = 255;
    }
  }
  writeImage8(path, size, size, 4, px.data());
}

void writeLinearRgb(const std::string& path, int width, int height, const std::vector<float>& rgb) {
  std::vector<uint8_t> px(rgb.size());
  std::transform(rgb.begin(), rgb.end(), px.begin(), linearToSrgb8);
  writeImage8(path, width, height, 3, px.data());
}

double writeHoleMask(const std::string& path, int width, int height,
                     const std::vector<float>& covered) {
  const size_t n = size_t(width) * size_t(height);
  std::vector<uint8_t> px(n);
  size_t holes = 0;
  for (size_t i = 0; i < n; ++i) {
    const bool hole = !(covered[i] > 0.5f);
    px[i] = hole ? 255 : 0;
    holes += hole;
  }
  writeImage8(path, width, height, 1, px.data());
  return n ? double(holes) / double(n) : NAN;
}

}  // namespace warpcheck::report
