#pragma once
/// Errors in user input (files, JSON, images): one message naming the file, the place in it
/// (JSON path, header field, line) and what is wrong with which value. The CLI prints
/// `warpcheck: error: <file>: <where>: <what>` and exits with code 2 (docs/design.md §6, §8).
#include <stdexcept>
#include <string>

namespace warpcheck {

class InputError : public std::runtime_error {
 public:
  /// `file` may be empty for command-line input; `where` is a JSON path like `/camera/width`,
  /// a header field or a flag name.
  InputError(std::string file, std::string where, std::string what);

  const std::string& file() const { return file_; }
  const std::string& where() const { return where_; }
  const std::string& whatPart() const { return what_; }

 private:
  std::string file_, where_, what_;
};

/// Runtime failures that are not the user's fault (exit code 3).
class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace warpcheck
