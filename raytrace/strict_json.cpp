#include <warpcheck/raytrace/strict_json.h>

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <warpcheck/raytrace/input_error.h>

namespace warpcheck {

nlohmann::json loadJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open file");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, fmt::format("byte {}", e.byte), "invalid JSON");
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406: a literal such as 1e400 overflows a double (never +inf).
    throw InputError(path, "", fmt::format("invalid JSON: {}", e.what()));
  }
}

bool Range::contains(double v) const {
  if (loOpen ? !(v > lo) : !(v >= lo)) return false;
  if (hiOpen ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  auto bound = [](double b) {
    return std::abs(b) >= 1e300 ? std::string(b < 0 ? "-inf" : "inf") : fmt::format("{}", b);
  };
  return fmt::format("{}{}, {}{}", loOpen ? '(' : '[', bound(lo), bound(hi), hiOpen ? ')' : ']');
}

std::string shortDump(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

double checkedNumber(const nlohmann::json& value, const std::string& file, const std::string& path,
                     Range range) {
  if (!value.is_number()) {
    throw InputError(file, path, fmt::format("expected a number, got {}", shortDump(value)));
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw InputError(file, path, fmt::format("{} is not finite", v));
  if (!range.contains(v)) {
    throw InputError(file, path, fmt::format("{} is outside {}", v, range.describe()));
  }
  return v;
}

JsonObject::JsonObject(const nlohmann::json& value, std::string file, std::string path)
    : value_(&value), file_(std::move(file)), path_(std::move(path)) {
  if (!value.is_object()) {
    throw InputError(file_, path_.empty() ? "/" : path_,
                     fmt::format("expected an object, got {}", shortDump(value)));
  }
}

bool JsonObject::has(std::string_view key) const { return value_->contains(key); }

std::string JsonObject::pathOf(std::string_view key) const {
  return fmt::format("{}/{}", path_, key);
}

void JsonObject::fail(std::string_view key, const std::string& what) const {
  throw InputError(file_, pathOf(key), what);
}

const nlohmann::json& JsonObject::at(std::string_view key) {
  auto it = value_->find(key);
  if (it == value_->end()) fail(key, "missing required key");
  used_.emplace(key);
  return *it;
}

double JsonObject::number(std::string_view key, Range range) {
  return checkedNumber(at(key), file_, pathOf(key), range);
}

double JsonObject::number(std::string_view key, double fallback, Range range) {
  return has(key) ? number(key, range) : fallback;
}

std::optional<double> JsonObject::optionalNumber(std::string_view key, Range range) {
  if (!has(key)) return std::nullopt;
  return number(key, range);
}

int64_t JsonObject::integer(std::string_view key, int64_t lo, int64_t hi) {
  const nlohmann::json& v = at(key);
  if (!v.is_number_integer()) {
    fail(key, fmt::format("expected an integer, got {}", shortDump(v)));
  }
  if (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)) {
    fail(key, fmt::format("{} is outside [{}, {}]", shortDump(v), lo, hi));
  }
  const int64_t i = v.get<int64_t>();
  if (i < lo || i > hi) fail(key, fmt::format("{} is outside [{}, {}]", i, lo, hi));
  return i;
}

int64_t JsonObject::integer(std::string_view key, int64_t fallback, int64_t lo, int64_t hi) {
  return has(key) ? integer(key, lo, hi) : fallback;
}

uint64_t JsonObject::seed(std::string_view key, uint64_t fallback) {
  if (!has(key)) return fallback;
  const nlohmann::json& v = at(key);
  if (!v.is_number_integer() ||
      (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0)) {
    fail(key, fmt::format("expected a non-negative integer seed, got {}", shortDump(v)));
  }
  return v.get<uint64_t>();
}

bool JsonObject::boolean(std::string_view key, bool fallback) {
  if (!has(key)) return fallback;
  const nlohmann::json& v = at(key);
  if (!v.is_boolean()) fail(key, fmt::format("expected true or false, got {}", shortDump(v)));
  return v.get<bool>();
}

std::string JsonObject::string(std::string_view key) {
  const nlohmann::json& v = at(key);
  if (!v.is_string()) fail(key, fmt::format("expected a string, got {}", shortDump(v)));
  return v.get<std::string>();
}

std::string JsonObject::string(std::string_view key, std::string fallback) {
  return has(key) ? string(key) : fallback;
}

std::string JsonObject::choice(std::string_view key, const std::vector<std::string>& choices) {
  std::string s = string(key);
  for (const auto& c : choices) {
    if (c == s) return s;
  }
  fail(key, fmt::format("\"{}\" is not one of: {}", s, fmt::join(choices, ", ")));
}

std::string JsonObject::choice(std::string_view key, const std::vector<std::string>& choices,
                               std::string fallback) {
  return has(key) ? choice(key, choices) : fallback;
}

std::vector<double> JsonObject::numbers(std::string_view key, size_t count, Range range) {
  const nlohmann::json& v = at(key);
  if (!v.is_array() || v.empty() || (count != 0 && v.size() != count)) {
    fail(key, count ? fmt::format("expected an array of {} numbers, got {}", count, shortDump(v))
                    : fmt::format("expected a non-empty array of numbers, got {}", shortDump(v)));
  }
  std::vector<double> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    out.push_back(checkedNumber(v[i], file_, fmt::format("{}/{}", pathOf(key), i), range));
  }
  return out;
}

JsonObject JsonObject::object(std::string_view key) {
  return JsonObject(at(key), file_, pathOf(key));
}

const nlohmann::json& JsonObject::raw(std::string_view key) { return at(key); }

void JsonObject::finish() const {
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    if (!used_.contains(it.key())) fail(it.key(), "unknown key");
  }
}

}  // namespace warpcheck
