#include <warpcheck/flow/flow_formats.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>

namespace warpcheck::flowio {

void checkBodySize(const std::string& name, uint64_t headerBytes, uint64_t expectedBody,
                   uint64_t totalBytes, const std::string& what) {
  if (totalBytes == headerBytes + expectedBody) return;
  const uint64_t actualBody = totalBytes > headerBytes ? totalBytes - headerBytes : 0;
  throw InputError(
      name, "body",
      fmt::format("{}: expected {} bytes of pixel data after the {}-byte header ({} bytes in "
                  "total), found {} ({}; the file has {} bytes)",
                  what, expectedBody, headerBytes, headerBytes + expectedBody, actualBody,
                  totalBytes < headerBytes + expectedBody ? "truncated" : "trailing bytes",
                  totalBytes));
}

void checkWritable(const FlowField& flow, const std::string& path) {
  if (!imageSizeWithinCaps(flow.width, flow.height))
    throw std::invalid_argument(
        fmt::format("{}: cannot write a {}x{} flow field", path, flow.width, flow.height));
  if (flow.u.size() != flow.pixelCount() || flow.v.size() != flow.pixelCount() ||
      (!flow.mask.empty() && flow.mask.size() != flow.pixelCount()))
    throw std::invalid_argument(fmt::format("{}: flow field buffers do not match its size {}x{}",
                                            path, flow.width, flow.height));
}

uint64_t fileSizeOf(const std::string& path) {
  checkInputFile(path, kNoFileSizeCap);  // the rule every reader shares
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path, "", "cannot read file size: " + ec.message());
  return size;
}

std::vector<uint8_t> readBytes(const std::string& path, uint64_t count) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file)
    throw InputError(path, "", std::string("cannot open for reading: ") + std::strerror(errno));
  std::vector<uint8_t> bytes(count);
  if (count > 0 && std::fread(bytes.data(), 1, count, file.get()) != count)
    throw InputError(path, "",
                     fmt::format("could not read {} bytes (file changed or I/O error)", count));
  return bytes;
}

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  writeFileAtomically(path,
                      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace warpcheck::flowio
