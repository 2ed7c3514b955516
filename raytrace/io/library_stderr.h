#pragma once
/// Messages image libraries print straight to stderr — libpng's "libpng error: ..." line before
/// OpenImageIO reports the same failure through its error queue — are caught while a reader
/// runs, so that a failure is one error line (docs/design.md §6) with the library's text in it.
#include <string>

namespace warpcheck {

/// While alive, file descriptor 2 goes to a temporary file (one at a time, process-wide: other
/// threads' stderr output is held back meanwhile, not lost). take() restores stderr and returns
/// what was caught; the destructor restores it and writes back anything not taken (a warning of
/// a read that succeeded still reaches the user).
class LibraryStderr {
 public:
  LibraryStderr();
  LibraryStderr(const LibraryStderr&) = delete;
  LibraryStderr& operator=(const LibraryStderr&) = delete;
  ~LibraryStderr();
  std::string take();

 private:
  int saved_ = -1;
  int file_ = -1;
  bool locked_ = false;
};

/// `message` with the caught library text (trimmed, lines joined by "; ") appended, unless the
/// message already holds it.
std::string withLibraryText(const std::string& message, const std::string& caught);

}  // namespace warpcheck
