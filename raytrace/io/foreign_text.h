#pragma once
/// Text that comes from outside warpcheck — a program's stderr, a plugin's name and error
/// strings, file and directory names, a Python exception's message — may hold any bytes. JSON
/// (results.json, summary.json) must be UTF-8 and a terminal must not receive escape sequences,
/// so such text passes here before it is stored or printed (docs/validate-your-warp.md
/// "Foreign text"; issue 25 item 4).
#include <cstddef>
#include <string>
#include <string_view>

namespace warpcheck {

/// `text` as valid UTF-8: each byte that does not start a well-formed sequence (RFC 3629: no
/// overlong forms, no surrogates, nothing above U+10FFFF) becomes U+FFFD; valid text is
/// returned unchanged.
std::string validUtf8(std::string_view text);

/// validUtf8(text) without control characters: NUL, CR, ESC, the other C0 controls except
/// '\n' and '\t', DEL and the C1 controls U+0080…U+009F (8-bit CSI) are dropped.
std::string foreignText(std::string_view text);

/// The length of the longest prefix of `text` of at most `maxBytes` bytes that does not end
/// inside a UTF-8 sequence (a cut there would leave half a character).
size_t utf8Prefix(std::string_view text, size_t maxBytes);

}  // namespace warpcheck
