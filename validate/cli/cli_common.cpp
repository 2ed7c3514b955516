#include "cli_common.h"

#include <fmt/format.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/file_extension.h>
#include <warpcheck/raytrace/io/input_error.h>

#include <cstdio>
#include <filesystem>

namespace warpcheck::cli {

void requireExtension(const std::string& path, std::string_view extension, const char* flag) {
  if (lowerExtension(path) != extension) {
    throw InputError(path, flag, fmt::format("expected a file name ending in {}", extension));
  }
}

void checkOutput(const std::string& path, std::string_view extension, const char* flag) {
  requireExtension(path, extension, flag);
  checkOutputPath(path, flag);
}

void requireDistinctOutputs(const std::string& a, const char* flagA, const std::string& b,
                            const char* flagB) {
  std::error_code ec;
  const auto ca = std::filesystem::weakly_canonical(a, ec);
  const auto cb = std::filesystem::weakly_canonical(b, ec);
  if (ca == cb) throw InputError(b, flagB, fmt::format("is the same file as {}", flagA));
}

void reportOutput(const std::string& path) {
  fmt::print("wrote {}\n", foreignText(path));  // a path may hold any bytes
  std::fflush(stdout);
}

}  // namespace warpcheck::cli
