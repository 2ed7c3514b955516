#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {
std::string joinMessage(const std::string& file, const std::string& where,
                        const std::string& what) {
  std::string message;
  if (!file.empty()) message += file + ": ";
  if (!where.empty()) message += where + ": ";
  return message + what;
}
}  // namespace

InputError::InputError(std::string file, std::string where, std::string what)
    : std::runtime_error(joinMessage(file, where, what)),
      file_(std::move(file)),
      where_(std::move(where)),
      what_(std::move(what)) {}

}  // namespace warpcheck
