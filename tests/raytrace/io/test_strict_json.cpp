// Every rule of the strict JSON reader (docs/design.md §8): unknown keys, wrong types, non-finite
// and out-of-range numbers, integers, seeds, choices and arrays, each an InputError naming the
// file and the JSON path.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>

namespace warpcheck {
namespace {

using nlohmann::json;

constexpr const char* kFile = "test.json";

/// Runs `body`, expects an InputError and returns it for inspection of file/where/what.
template <typename F>
InputError expectInputError(F&& body) {
  try {
    body();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", "", "");
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(StrictJson, UnknownKeyIsReportedWithItsPath) {
  const json j = json::parse(R"({"width": 3, "widht": 4})");
  JsonObject o(j, kFile);
  EXPECT_EQ(o.integer("width", 1, 10), 3);
  const InputError e = expectInputError([&] { o.finish(); });
  EXPECT_EQ(e.file(), kFile);
  EXPECT_EQ(e.where(), "/widht");
  EXPECT_EQ(e.whatPart(), "unknown key");
}

TEST(StrictJson, NestedObjectPaths) {
  const json j = json::parse(R"({"camera": {"width": 3, "extra": true}})");
  JsonObject o(j, kFile);
  JsonObject camera = o.object("camera");
  EXPECT_EQ(camera.pathOf("width"), "/camera/width");
  camera.integer("width", 1, 10);
  EXPECT_EQ(expectInputError([&] { camera.finish(); }).where(), "/camera/extra");
  EXPECT_NO_THROW(o.finish());  // "camera" itself was read
}

TEST(StrictJson, RawMarksTheKeyUsed) {
  const json j = json::parse(R"({"list": [1, {"a": 2}]})");
  JsonObject o(j, kFile);
  EXPECT_TRUE(o.raw("list").is_array());
  EXPECT_NO_THROW(o.finish());
}

TEST(StrictJson, MissingRequiredKey) {
  const json j = json::object();
  JsonObject o(j, kFile, "/terrain");
  const InputError e = expectInputError([&] { o.number("cell_m"); });
  EXPECT_EQ(e.where(), "/terrain/cell_m");
  EXPECT_EQ(e.whatPart(), "missing required key");
  // Optional forms fall back instead.
  EXPECT_EQ(o.number("cell_m", 4.0, Range::positive()), 4.0);
  EXPECT_FALSE(o.optionalNumber("cell_m").has_value());
  EXPECT_EQ(o.integer("n", 7, 0, 10), 7);
  EXPECT_EQ(o.seed("seed", 99), 99u);
  EXPECT_TRUE(o.boolean("flag", true));
  EXPECT_EQ(o.string("name", "x"), "x");
  EXPECT_EQ(o.choice("mode", {"a", "b"}, "b"), "b");
}

TEST(StrictJson, NotAnObject) {
  const json j = json::parse("[1, 2]");
  const InputError e = expectInputError([&] { JsonObject o(j, kFile); });
  EXPECT_EQ(e.where(), "/");
  EXPECT_TRUE(contains(e.whatPart(), "expected an object")) << e.whatPart();
  const json nested = json::parse(R"({"forest": 3})");
  JsonObject o(nested, kFile);
  EXPECT_EQ(expectInputError([&] { o.object("forest"); }).where(), "/forest");
}

TEST(StrictJson, WrongTypesAreRejected) {
  const json j = json::parse(
      R"({"num": "12", "int": 2.5, "boolean": "true", "str": 5, "seed": 1.5, "arr": 3,
          "choice": 1})");
  JsonObject o(j, kFile);
  EXPECT_TRUE(contains(expectInputError([&] { o.number("num"); }).whatPart(),
                       "expected a number, got \"12\""));
  EXPECT_TRUE(contains(expectInputError([&] { o.integer("int", 0, 10); }).whatPart(),
                       "expected an integer, got 2.5"));
  EXPECT_TRUE(contains(expectInputError([&] { o.boolean("boolean", false); }).whatPart(),
                       "expected true or false"));
  EXPECT_TRUE(
      contains(expectInputError([&] { o.string("str"); }).whatPart(), "expected a string, got 5"));
  EXPECT_TRUE(contains(expectInputError([&] { o.seed("seed", 0); }).whatPart(),
                       "non-negative integer seed"));
  EXPECT_TRUE(contains(expectInputError([&] { o.numbers("arr", 2); }).whatPart(),
                       "expected an array of 2 numbers"));
  EXPECT_TRUE(contains(expectInputError([&] { o.choice("choice", {"a"}); }).whatPart(),
                       "expected a string"));
}

TEST(StrictJson, NonFiniteNumbersAreRejected) {
  // JSON has no NaN or inf literal, but values built in code (or overflowing literals, below)
  // can carry them; the reader rejects them whatever the range.
  json j;
  j["inf"] = std::numeric_limits<double>::infinity();
  j["nan"] = std::numeric_limits<double>::quiet_NaN();
  JsonObject o(j, kFile);
  EXPECT_TRUE(contains(expectInputError([&] { o.number("inf"); }).whatPart(), "not finite"));
  EXPECT_TRUE(contains(expectInputError([&] { o.number("nan"); }).whatPart(), "not finite"));
}

class StrictJsonFile : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() / "warpcheck_test_strict_json";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / name).string();
    std::ofstream(path) << text;
    return path;
  }
};

TEST_F(StrictJsonFile, OverflowingLiteralIsAnInputErrorNotInfinity) {
  // 1e400 overflows a double; nlohmann rejects it (out_of_range 406) and the reader must turn
  // that into an InputError naming the file rather than a crash or an infinite value.
  const std::string path = write("overflow.json", R"({"hfov_deg": 1e400})");
  const InputError e = expectInputError([&] { loadJsonFile(path); });
  EXPECT_EQ(e.file(), path);
}

TEST_F(StrictJsonFile, SyntaxErrorNamesTheByte) {
  const std::string path = write("syntax.json", "{\"a\": 1,, }");
  const InputError e = expectInputError([&] { loadJsonFile(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_TRUE(contains(e.where(), "byte")) << e.where();
  EXPECT_EQ(expectInputError([&] { loadJsonFile(path + ".missing"); }).whatPart(),
            "does not exist");
}

TEST(StrictJson, RangesOpenAndClosed) {
  const json j = json::parse(R"({"zero": 0, "one_eighty": 180, "mid": 90, "neg": -1e-9})");
  JsonObject o(j, kFile);
  const Range fov = Range::open(0.0, 180.0);
  EXPECT_EQ(fov.describe(), "(0, 180)");
  EXPECT_TRUE(contains(expectInputError([&] { o.number("zero", fov); }).whatPart(),
                       "0 is outside (0, 180)"));
  EXPECT_TRUE(contains(expectInputError([&] { o.number("one_eighty", fov); }).whatPart(),
                       "180 is outside (0, 180)"));
  EXPECT_EQ(o.number("mid", fov), 90.0);
  const Range closed = Range::closed(0.0, 180.0);
  EXPECT_EQ(closed.describe(), "[0, 180]");
  EXPECT_EQ(o.number("zero", closed), 0.0);
  EXPECT_EQ(o.number("one_eighty", closed), 180.0);
  EXPECT_THROW(o.number("neg", Range::nonNegative()), InputError);
  EXPECT_THROW(o.number("zero", Range::positive()), InputError);
  EXPECT_EQ(o.number("zero", Range::nonNegative()), 0.0);
  EXPECT_EQ(Range::positive().describe(), "(0, inf)");
  // Half-open ranges.
  const Range halfOpen{0.0, 1.0, false, true};
  EXPECT_TRUE(halfOpen.contains(0.0));
  EXPECT_FALSE(halfOpen.contains(1.0));
  EXPECT_FALSE(halfOpen.contains(std::nan("")));
}

TEST(StrictJson, IntegersAndTheirBounds) {
  const json j = json::parse(
      R"({"ok": 16384, "big": 16385, "neg": -1, "huge": 18446744073709551615, "float1": 1.0})");
  JsonObject o(j, kFile);
  EXPECT_EQ(o.integer("ok", 1, 16384), 16384);
  EXPECT_TRUE(contains(expectInputError([&] { o.integer("big", 1, 16384); }).whatPart(),
                       "16385 is outside [1, 16384]"));
  EXPECT_THROW(o.integer("neg", 0, 10), InputError);
  EXPECT_THROW(o.integer("huge", 0, INT64_MAX), InputError);  // above int64 range
  // 1.0 is a JSON float: integers must be written as integers.
  EXPECT_THROW(o.integer("float1", 0, 10), InputError);
}

TEST(StrictJson, SeedsKeepAll64Bits) {
  const json j = json::parse(R"({"max": 18446744073709551615, "zero": 0, "neg": -1})");
  JsonObject o(j, kFile);
  EXPECT_EQ(o.seed("max", 0), std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(o.seed("zero", 5), 0u);
  const InputError e = expectInputError([&] { o.seed("neg", 0); });
  EXPECT_EQ(e.where(), "/neg");
}

TEST(StrictJson, ChoicesListTheAllowedValues) {
  const json j = json::parse(R"({"type": "procedural", "bad": "fractal"})");
  JsonObject o(j, kFile);
  EXPECT_EQ(o.choice("type", {"procedural", "heightmap"}), "procedural");
  const InputError e = expectInputError([&] { o.choice("bad", {"procedural", "heightmap"}); });
  EXPECT_EQ(e.where(), "/bad");
  EXPECT_TRUE(contains(e.whatPart(), "\"fractal\" is not one of: procedural, heightmap"))
      << e.whatPart();
}

TEST(StrictJson, NumericArrays) {
  const json j = json::parse(
      R"({"pp": [160, 120], "three": [1, 2, 3], "empty": [], "mixed": [1, "x"], "neg": [1, -2],
          "any": [1, 2, 3, 4, 5]})");
  JsonObject o(j, kFile);
  EXPECT_EQ(o.numbers("pp", 2), (std::vector<double>{160, 120}));
  EXPECT_THROW(o.numbers("three", 2), InputError);
  EXPECT_THROW(o.numbers("empty", 0), InputError);
  EXPECT_EQ(o.numbers("any", 0).size(), 5u);
  EXPECT_EQ(expectInputError([&] { o.numbers("mixed", 2); }).where(), "/mixed/1");
  const InputError e = expectInputError([&] { o.numbers("neg", 2, Range::positive()); });
  EXPECT_EQ(e.where(), "/neg/1");
  EXPECT_TRUE(contains(e.whatPart(), "-2 is outside (0, inf)")) << e.whatPart();
}

TEST(StrictJson, MessageJoinsFileWhereWhat) {
  const InputError e("scene.json", "/terrain/cell_m", "-1 is outside (0, inf]");
  EXPECT_STREQ(e.what(), "scene.json: /terrain/cell_m: -1 is outside (0, inf]");
  EXPECT_STREQ(InputError("", "--out", "x").what(), "--out: x");
}

TEST(StrictJson, ShortDumpTruncatesLongValues) {
  const json big = json(std::string(200, 'a'));
  EXPECT_LE(shortDump(big).size(), 60u);
  EXPECT_EQ(shortDump(json(5)), "5");
}

}  // namespace
}  // namespace warpcheck

namespace warpcheck {
namespace {

TEST(StrictJson, UnboundedRangesAcceptEveryFiniteNumberAndPrintExplicitCaps) {
  // docs/input-checks.md: "1e+308 is outside [-inf, inf]" was a message that named no problem.
  const json j = json::parse(R"({"big": 1e308, "small": -1e308})");
  JsonObject o(j, kFile);
  EXPECT_EQ(o.number("big"), 1e308);
  EXPECT_EQ(o.number("small", Range::any()), -1e308);
  EXPECT_EQ(o.number("big", Range::positive()), 1e308);
  const InputError e = expectInputError([&] { o.number("big", Range{0.0, 1e4, true, false}); });
  EXPECT_EQ(e.whatPart(), "1e+308 is outside (0, 10000]");
}

TEST(StrictJson, NestingDeeperThanTheCapIsRejectedBeforeParsing) {
  const std::string ok = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
  EXPECT_NO_THROW(parseJsonText(ok, kFile));
  // 100 000 levels overflowed the stack in nlohmann's dump and parse (issue 11, item 1).
  const std::string deep(100000, '[');
  const InputError e = expectInputError([&] { parseJsonText(deep, kFile); });
  EXPECT_EQ(e.file(), kFile);
  EXPECT_EQ(e.where(), fmt::format("byte {}", kMaxJsonDepth + 1));
  EXPECT_TRUE(contains(e.whatPart(), "deeper than 256 levels")) << e.whatPart();
  // Brackets inside strings (escaped quotes included) do not count.
  const std::string inString = "[\"\\\"" + std::string(1000, '[') + "\"]";
  EXPECT_NO_THROW(parseJsonText(inString, kFile)) << inString;
  const std::string objects = std::string(300, '{');
  EXPECT_THROW(parseJsonText(objects, kFile), InputError);
}

TEST(StrictJson, DuplicateKeysAreRejectedNamingTheKeyAndItsPath) {
  EXPECT_EQ(expectInputError([&] { parseJsonText(R"({"a": 1, "a": 2})", kFile); }).where(), "/a");
  const InputError nested = expectInputError(
      [&] { parseJsonText(R"({"s": [{"x": 1}, {"y": [0, {"k": 1, "k": 1}]}]})", kFile); });
  EXPECT_EQ(nested.where(), "/s/1/y/1/k");
  EXPECT_EQ(nested.whatPart(), "duplicate key \"k\" (a key may appear once per object)");
  // The same key in sibling objects is fine.
  EXPECT_NO_THROW(parseJsonText(R"([{"a": 1}, {"a": 2}, {"b": {"a": 3}}])", kFile));
}

TEST(StrictJson, ShortDumpIsBoundedForLargeValues) {
  json big = json::array();
  for (int i = 0; i < 1000000; ++i) big.push_back(i);
  const std::string text = shortDump(big);
  EXPECT_LE(text.size(), 60u);
  EXPECT_EQ(text.substr(0, 6), "[0,1,2");
  EXPECT_EQ(shortDump(json::parse(R"({"a": [1, 2]})")), R"({"a":[1,2]})");
  EXPECT_LE(shortDump(json(std::string(1000, 'x'))).size(), 60u);
}

}  // namespace
}  // namespace warpcheck
