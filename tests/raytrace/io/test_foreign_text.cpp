// Foreign text made safe for JSON and the terminal (raytrace/io/foreign_text.h; issue 25 item 4).
#include <gtest/gtest.h>
#include <warpcheck/raytrace/io/foreign_text.h>

#include <nlohmann/json.hpp>
#include <string>

namespace warpcheck {
namespace {

const std::string kFffd = "\xEF\xBF\xBD";

TEST(ForeignText, ValidUtf8IsKeptAndEveryInvalidByteBecomesOneReplacement) {
  const std::string valid = "a é € 𝄞 z";
  EXPECT_EQ(validUtf8(valid), valid);
  EXPECT_EQ(validUtf8("caf\xe9"), "caf" + kFffd);
  EXPECT_EQ(validUtf8("\xc0\xaf"), kFffd + kFffd);                          // overlong '/'
  EXPECT_EQ(validUtf8("\xed\xa0\x80"), kFffd + kFffd + kFffd);              // a surrogate
  EXPECT_EQ(validUtf8("\xf4\x90\x80\x80"), kFffd + kFffd + kFffd + kFffd);  // above U+10FFFF
  EXPECT_EQ(validUtf8("\xe2\x82"), kFffd + kFffd);                          // truncated €
  for (const std::string s : {"caf\xe9", "\xff\xfe", "x\xe2\x82"}) {
    EXPECT_NO_THROW(nlohmann::json(validUtf8(s)).dump()) << s;
  }
}

TEST(ForeignText, ControlCharactersAreDroppedButNewlinesAndTabsKept) {
  EXPECT_EQ(foreignText(std::string("a\0b\rc\x1b[2Jd\x7f\te\nf", 16)), "abc[2Jd\te\nf");
  EXPECT_EQ(foreignText("x\xc2\x9b"
                        "31m"),
            "x31m");                               // 8-bit CSI (U+009B)
  EXPECT_EQ(foreignText("\xc2\xa0"), "\xc2\xa0");  // U+00A0 is not a control
}

TEST(ForeignText, CutsNeverSplitACharacter) {
  const std::string s = std::string(399, 'a') + "é" + "tail";
  EXPECT_EQ(utf8Prefix(s, 400), 399u);
  EXPECT_EQ(utf8Prefix(s, 401), 401u);
  EXPECT_EQ(utf8Prefix(s, 399), 399u);
  EXPECT_EQ(utf8Prefix("ab", 400), 2u);
  const std::string clef = "𝄞𝄞";  // 4 bytes each
  for (size_t n = 0; n <= clef.size(); ++n) EXPECT_EQ(utf8Prefix(clef, n), n / 4 * 4) << n;
}

}  // namespace
}  // namespace warpcheck
