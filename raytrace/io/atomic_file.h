#pragma once
/// Atomic output files (docs/design.md §8): every output is written under a temporary name in the
/// same directory and renamed onto its final name only when complete, so a killed or failed
/// run never leaves a truncated file under a final name (and sweeps can resume from what is
/// complete). rename(2) within one directory is atomic on POSIX file systems.
#include <string>
#include <string_view>

namespace warpcheck {

/// One output file in progress. Write to tempPath(), then commit(); if the object is destroyed
/// without commit() (an exception unwound past it), the temporary file is removed.
///
/// The temporary name is `<dir>/.wc-tmp-<pid>-<n><ext>`: hidden (so directory scans for
/// `*.exr` skip it), unique per process and object, short whatever the final name's length
/// (within NAME_MAX), and it keeps the final extension (up to 16 bytes) because writers such
/// as OpenImageIO pick the file format from it. The first AtomicOutput in a directory removes
/// the temporaries there whose writing process no longer exists (a killed run's).
class AtomicOutput {
 public:
  /// Throws InputError if the directory of `finalPath` does not exist or is not writable, or if
  /// `finalPath` names a directory (checkOutputPath).
  explicit AtomicOutput(std::string finalPath);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();

  const std::string& finalPath() const { return finalPath_; }
  const std::string& tempPath() const { return tempPath_; }
  /// Renames the temporary file onto the final name (replacing an existing file). Throws
  /// RuntimeFailure if the temporary file is missing or the rename fails.
  void commit();
  bool committed() const { return committed_; }

 private:
  std::string finalPath_, tempPath_;
  bool committed_ = false;
};

/// Writes `bytes` to `path` atomically (temporary file + rename). InputError for a bad output
/// location, RuntimeFailure for a failed write.
void writeFileAtomically(const std::string& path, std::string_view bytes);

/// Checks, before any work starts, that `path` can be written as an output file: its directory
/// exists and is writable and `path` is not a directory. `where` names the option or key that
/// gave the path (e.g. "--out"); throws InputError(path, where, rule) otherwise.
void checkOutputPath(const std::string& path, const std::string& where = "");

}  // namespace warpcheck
