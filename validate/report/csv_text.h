#pragma once
/// CSV rows per RFC 4180, for every CSV warpcheck writes (frames.csv, table3.csv): one quoting
/// rule in one place.
#include <span>
#include <string>
#include <string_view>

namespace warpcheck::report {

/// `field` as one RFC 4180 field: unchanged unless it holds a comma, a double quote, CR or LF;
/// then enclosed in double quotes with each double quote doubled (`a,b"c` → `"a,b""c"`). So
/// valid names and numbers print exactly as before.
std::string csvField(std::string_view field);

/// The fields quoted by csvField, joined by commas, ending in "\n" (RFC 4180 allows CRLF or LF;
/// warpcheck writes LF as it always has).
std::string csvRow(std::span<const std::string> fields);

}  // namespace warpcheck::report
