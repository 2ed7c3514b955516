#pragma once
/// The one check every reader makes before it opens an input file (docs/design.md §8,
/// docs/input-checks.md): the path names a regular file (not a directory, FIFO, device or
/// socket, which could block or never end) no larger than the reader's cap.
#include <cstdint>
#include <optional>
#include <string>

namespace warpcheck {

/// Largest JSON input file (scene, camera, camera path, experiment, dataset.json,
/// results.json): far above any real one, it bounds what a reader holds in memory.
inline constexpr std::uintmax_t kMaxJsonFileBytes = std::uintmax_t(64) << 20;
/// Largest image input file (heightmaps): a 8193 x 8193 32-bit float heightmap is 268 MB
/// uncompressed.
inline constexpr std::uintmax_t kMaxImageFileBytes = std::uintmax_t(1) << 30;
/// No size cap (binary readers that check their header sizes before allocating).
inline constexpr std::uintmax_t kNoFileSizeCap = UINTMAX_MAX;

/// What is wrong with `path` as an input file of at most `maxBytes` bytes ("does not exist",
/// "is a directory, expected a file", "is not a regular file (a FIFO)", "is 70000000 bytes,
/// above the cap of 67108864 (64 MiB)"), or nothing. Follows symbolic links; opens nothing.
std::optional<std::string> inputFileProblem(const std::string& path, std::uintmax_t maxBytes);

/// Throws InputError(path, where, problem) if inputFileProblem(path, maxBytes) finds one.
void checkInputFile(const std::string& path, std::uintmax_t maxBytes,
                    const std::string& where = "");

/// checkInputFile, then the whole file as bytes. The file is opened without blocking and checked
/// again on the open descriptor, so a file swapped for a FIFO after the check cannot hang it,
/// and at most `maxBytes` are read even if the file grows meanwhile.
std::string readInputFile(const std::string& path, std::uintmax_t maxBytes,
                          const std::string& where = "");

}  // namespace warpcheck
