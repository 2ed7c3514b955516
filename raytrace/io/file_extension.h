#pragma once
/// File-name extensions, compared case-insensitively wherever a format is chosen by extension.
#include <string>

namespace warpcheck {

/// The extension of `path` with its dot, ASCII-lower-cased ("a/B.EXR" → ".exr"); empty if none.
std::string lowerExtension(const std::string& path);

}  // namespace warpcheck
