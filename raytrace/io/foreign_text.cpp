#include <warpcheck/raytrace/io/foreign_text.h>

namespace warpcheck {

namespace {

constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD

bool isContinuation(unsigned char c) { return (c & 0xC0) == 0x80; }

/// The length of the well-formed UTF-8 sequence at text[i], or 0 if there is none
/// (RFC 3629 §4, Unicode Table 3-7).
size_t sequenceAt(std::string_view text, size_t i) {
  const auto at = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = at(i);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;  // no overlong forms
    if (c == 0xED) hi = 0x9F;  // no surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;  // nothing above U+10FFFF
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  if (at(i + 1) < lo || at(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k) {
    if (!isContinuation(at(i + k))) return 0;
  }
  return n;
}

template <typename Keep>
std::string rewrite(std::string_view text, Keep keep) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const size_t n = sequenceAt(text, i);
    if (n == 0) {
      out += kReplacement;
      ++i;
      continue;
    }
    if (keep(text.substr(i, n))) out.append(text, i, n);
    i += n;
  }
  return out;
}

}  // namespace

std::string validUtf8(std::string_view text) {
  return rewrite(text, [](std::string_view) { return true; });
}

std::string foreignText(std::string_view text) {
  return rewrite(text, [](std::string_view s) {
    const auto c = static_cast<unsigned char>(s[0]);
    if (s.size() == 1) return c == '\n' || c == '\t' || (c >= 0x20 && c != 0x7F);
    // U+0080…U+009F are C2 80 … C2 9F.
    return !(c == 0xC2 && static_cast<unsigned char>(s[1]) <= 0x9F);
  });
}

size_t utf8Prefix(std::string_view text, size_t maxBytes) {
  if (text.size() <= maxBytes) return text.size();
  // Step back over continuation bytes (at most three) to the start of the cut character.
  size_t cut = maxBytes;
  for (int k = 0; k < 3 && cut > 0 && isContinuation(static_cast<unsigned char>(text[cut])); ++k)
    --cut;
  // text[cut] starts the character that would be split (or is a stray byte): if a whole sequence
  // does not fit before maxBytes, cut before it.
  const size_t n = sequenceAt(text, cut);
  return (n != 0 && cut + n <= maxBytes) ? cut + n : (cut == maxBytes ? maxBytes : cut);
}

}  // namespace warpcheck
