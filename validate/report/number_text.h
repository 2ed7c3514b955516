#pragma once
/// How numbers are printed in result files and reports (internal to validate/report).
#include <fmt/format.h>

#include <cmath>
#include <string>

namespace warpcheck::report {

/// Shortest text that reads back to the same double (fmt's default), so CSVs are bit-faithful;
/// "nan", "inf", "-inf" for the rest.
inline std::string roundTripText(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);
}

/// Pixel errors: three decimals like the paper's Table 3, scientific below 0.001 so that a
/// 1e-7 px error (Tx, Ty: zero up to rounding) does not print as a misleading "0.000".
inline std::string pixelText(double v) {
  if (!std::isfinite(v)) return "n/a";
  if (v != 0 && std::abs(v) < 1e-3) return fmt::format("{:.2e}", v);
  return fmt::format("{:.3f}", v);
}

inline std::string fixedText(double v, int decimals) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : "n/a";
}

/// A computed value a person reads (a colour scale's end, a fraction): four significant digits
/// ("5e-06", not the round-trip "4.9999999999999996e-06"), "n/a" when not finite.
inline std::string readableText(double v) {
  return std::isfinite(v) ? fmt::format("{:.4g}", v) : "n/a";
}

/// A value as given (the paper's numbers, thresholds): shortest form, "n/a" when not finite.
inline std::string shortText(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "n/a"; }

}  // namespace warpcheck::report
