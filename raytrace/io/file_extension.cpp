#include <warpcheck/raytrace/io/file_extension.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace warpcheck {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace warpcheck
