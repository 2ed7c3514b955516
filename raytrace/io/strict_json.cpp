#include <warpcheck/raytrace/io/strict_json.h>

#include <fmt/format.h>

#include <cmath>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>

namespace warpcheck {

namespace {

/// Rejects nesting deeper than kMaxJsonDepth with one linear scan of the brackets outside
/// strings, before nlohmann (whose dump and comparison recurse per level) sees the text.
void checkJsonDepth(std::string_view text, const std::string& file) {
  int depth = 0;
  bool inString = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (inString) {
      if (c == '\\') {
        ++i;  // the escaped character cannot end the string
      } else if (c == '"') {
        inString = false;
      }
    } else if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        throw InputError(file, fmt::format("byte {}", i + 1),
                         fmt::format("arrays and objects nested deeper than {} levels (the cap "
                                     "of every JSON input)",
                                     kMaxJsonDepth));
      }
    } else if (c == ']' || c == '}') {
      --depth;  // unbalanced text is left to the parser's syntax error
    }
  }
}

/// Parser callback state that rejects a key repeated within one object (nlohmann keeps the
/// last one silently). One frame per open array or object, with its JSON path.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const std::string& file) : file_(file) {}

  bool operator()(int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        frames_.push_back(Frame{childPath(), event == Event::array_start, 0, {}, {}});
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        break;
      case Event::key: {
        Frame& object = frames_.back();
        object.key = parsed.get<std::string>();
        if (!object.keys.insert(object.key).second) {
          throw InputError(
              file_, object.path + "/" + object.key,
              fmt::format("duplicate key \"{}\" (a key may appear once per object)", object.key));
        }
        break;
      }
      case Event::value:
        // A scalar needs no path, only its place in an enclosing array.
        if (!frames_.empty() && frames_.back().isArray) ++frames_.back().next;
        break;
    }
    return true;
  }

 private:
  struct Frame {
    std::string path;
    bool isArray = false;
    size_t next = 0;  ///< arrays: index of the next element
    std::string key;  ///< objects: the key being read
    std::set<std::string, std::less<>> keys;
  };

  /// The path of the value that starts now; in an array it takes the next index.
  std::string childPath() {
    if (frames_.empty()) return "";
    Frame& parent = frames_.back();
    if (parent.isArray) return fmt::format("{}/{}", parent.path, parent.next++);
    return parent.path + "/" + parent.key;
  }

  const std::string& file_;
  std::vector<Frame> frames_;
};

}  // namespace

nlohmann::json parseJsonText(std::string_view text, const std::string& file) {
  checkJsonDepth(text, file);
  try {
    return nlohmann::json::parse(text, DuplicateKeyCheck(file));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file, fmt::format("byte {}", e.byte), "invalid JSON");
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406: a literal such as 1e400 overflows a double (never +inf).
    throw InputError(file, "", fmt::format("invalid JSON: {}", e.what()));
  }
}

nlohmann::json loadJsonFile(const std::string& path) {
  return parseJsonText(readInputFile(path, kMaxJsonFileBytes), path);
}

bool Range::contains(double v) const {
  if (loOpen ? !(v > lo) : !(v >= lo)) return false;
  if (hiOpen ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  auto bound = [](double b) {
    return std::isinf(b) ? std::string(b < 0 ? "-inf" : "inf") : fmt::format("{}", b);
  };
  return fmt::format("{}{}, {}{}", loOpen ? '(' : '[', bound(lo), bound(hi), hiOpen ? ')' : ']');
}

namespace {

constexpr size_t kShortDumpChars = 60;

/// Appends `value` as JSON to `out` until `out` holds more than kShortDumpChars characters.
void appendBounded(const nlohmann::json& value, std::string& out) {
  if (out.size() > kShortDumpChars) return;
  if (value.is_array()) {
    out += '[';
    bool first = true;
    for (const auto& element : value) {
      if (out.size() > kShortDumpChars) return;
      if (!first) out += ',';
      first = false;
      appendBounded(element, out);
    }
    out += ']';
  } else if (value.is_object()) {
    out += '{';
    bool first = true;
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (out.size() > kShortDumpChars) return;
      if (!first) out += ',';
      first = false;
      out += nlohmann::json(it.key()).dump();
      out += ':';
      appendBounded(it.value(), out);
    }
    out += '}';
  } else if (value.is_string() && value.get_ref<const std::string&>().size() > kShortDumpChars) {
    // A cut may split a UTF-8 sequence: replace it rather than throw.
    out += nlohmann::json(value.get_ref<const std::string&>().substr(0, kShortDumpChars))
               .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  } else {
    out += value.dump();  // a scalar: no recursion
  }
}

}  // namespace

std::string shortDump(const nlohmann::json& value) {
  // Bounded by construction: at most kMaxJsonDepth levels (parseJsonText) and it stops
  // after ~60 characters, however large the value.
  std::string text;
  appendBounded(value, text);
  if (text.size() > kShortDumpChars) text = text.substr(0, kShortDumpChars - 3) + "...";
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
  std::string text = v.get<std::string>();
  // Every string key ends up as a name or a path, where a NUL would silently cut the text
  // (open() stops there): refused (issue 25 item 20).
  if (const size_t nul = text.find('\0'); nul != std::string::npos) {
    fail(key, fmt::format("holds a NUL character (\\u0000) at position {}; names and paths "
                          "cannot",
                          nul));
  }
  return text;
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
