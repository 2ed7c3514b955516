#pragma once
/// Helpers shared by the `warpcheck` subcommands (validate/cli/cli_<name>.{h,cpp}, docs/design.md
/// §6).
///
/// Adding a subcommand: write validate/cli/cli_<name>.{h,cpp} exposing
/// `void add<Name>Command(CLI::App& app)` that creates the subcommand, binds its options into a
/// shared options struct and sets a callback calling the libraries; then add one line to
/// validate/cli/main.cpp. Callbacks throw InputError / RuntimeFailure; main.cpp maps them to exit
/// codes 2 / 3 and prints `warpcheck: error: <file>: <where>: <what>`.
#include <string>
#include <string_view>

namespace warpcheck::cli {

/// Throws InputError(path, flag, ...) unless `path` ends with `extension` (e.g. ".exr"),
/// compared case-insensitively. Output formats are chosen by extension, so a wrong one is a
/// usage error caught before any work starts.
void requireExtension(const std::string& path, std::string_view extension, const char* flag);

/// Output check before work starts (docs/design.md §8): right extension and a writable directory.
void checkOutput(const std::string& path, std::string_view extension, const char* flag);

/// Throws InputError if two output options name the same file.
void requireDistinctOutputs(const std::string& a, const char* flagA, const std::string& b,
                            const char* flagB);

/// Thrown by a subcommand that has done its work but ends with a non-error exit code (1: a
/// validation fell short of a gate, docs/design.md §6); main.cpp returns the code.
struct ExitWithStatus {
  int code = 0;
};

/// Prints one line per written output on stdout ("wrote <path>"), so scripts can collect them.
void reportOutput(const std::string& path);

}  // namespace warpcheck::cli
