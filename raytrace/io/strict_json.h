#pragma once
/// Strict JSON reading for every input file (scenes, cameras, camera paths, experiments):
/// unknown keys, wrong types, NaN/inf and out-of-range values are InputErrors naming the file,
/// the JSON path, the value and the rule (docs/design.md §8; pbrt-v4's ReportUnused).
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace warpcheck {

/// Deepest nesting of arrays and objects accepted in any JSON input. nlohmann's dump and
/// comparison recurse once per level; the cap is checked before parsing, so no input can
/// overflow the stack (docs/input-checks.md).
inline constexpr int kMaxJsonDepth = 256;

/// Parses JSON text strictly (docs/design.md §8): nesting deeper than kMaxJsonDepth and a key
/// repeated within one object are InputErrors naming `file` and the byte or JSON path; a syntax
/// error is reported with its byte offset.
nlohmann::json parseJsonText(std::string_view text, const std::string& file);

/// Loads and parses a JSON file: a regular file of at most kMaxJsonFileBytes
/// (raytrace/io/input_file.h), then parseJsonText.
nlohmann::json loadJsonFile(const std::string& path);

/// Closed or open numeric interval used in range rules, printed in messages as e.g. "(0, 180)".
/// The unbounded ends are ±infinity: every finite number is inside any(), and a finite cap
/// is always explicit (and printed as the number it is).
struct Range {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo = -kInf, hi = kInf;
  bool loOpen = false, hiOpen = false;
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }
  static Range positive() { return {0.0, kInf, true, true}; }
  static Range nonNegative() { return {0.0, kInf, false, true}; }
  static Range any() { return {-kInf, kInf, true, true}; }
  bool contains(double v) const;
  std::string describe() const;
};

/// A view of one JSON object that records which keys were read. Call finish() after reading
/// every key you know: any key left unread is an "unknown key" error.
class JsonObject {
 public:
  /// Throws InputError if `value` is not an object.
  JsonObject(const nlohmann::json& value, std::string file, std::string path = "");

  bool has(std::string_view key) const;
  /// Path of a key inside this object, e.g. "/camera/width".
  std::string pathOf(std::string_view key) const;
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }

  double number(std::string_view key, Range range = Range::any());
  double number(std::string_view key, double fallback, Range range);
  std::optional<double> optionalNumber(std::string_view key, Range range = Range::any());
  int64_t integer(std::string_view key, int64_t lo, int64_t hi);
  int64_t integer(std::string_view key, int64_t fallback, int64_t lo, int64_t hi);
  /// An unsigned seed (any integer in [0, 2^64)).
  uint64_t seed(std::string_view key, uint64_t fallback);
  bool boolean(std::string_view key, bool fallback);
  std::string string(std::string_view key);
  std::string string(std::string_view key, std::string fallback);
  /// A string that must be one of `choices`.
  std::string choice(std::string_view key, const std::vector<std::string>& choices);
  std::string choice(std::string_view key, const std::vector<std::string>& choices,
                     std::string fallback);
  /// Fixed-length numeric array (count = 0 accepts any non-empty length).
  std::vector<double> numbers(std::string_view key, size_t count, Range range = Range::any());
  /// A nested object (must be an object).
  JsonObject object(std::string_view key);
  /// Raw access for arrays of objects or variant values; marks the key as used.
  const nlohmann::json& raw(std::string_view key);

  /// Throws for the first key that was never read.
  void finish() const;

  /// Throws an InputError at `key` of this object with the given rule text.
  [[noreturn]] void fail(std::string_view key, const std::string& what) const;

 private:
  const nlohmann::json& at(std::string_view key);
  const nlohmann::json* value_;
  std::string file_, path_;
  std::set<std::string, std::less<>> used_;
};

/// Reads a JSON number at `path` of `file`, checking finiteness and range.
double checkedNumber(const nlohmann::json& value, const std::string& file, const std::string& path,
                     Range range);

/// Short printable form of a JSON value for messages (at most ~60 characters); it stops
/// writing once that many are out, so a large value costs no more than a small one.
std::string shortDump(const nlohmann::json& value);

}  // namespace warpcheck
