#include <warpcheck/raytrace/io/input_file.h>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

std::string kindOf(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string capText(std::uintmax_t maxBytes) {
  return maxBytes % (std::uintmax_t(1) << 20) == 0
             ? fmt::format("{} bytes ({} MiB)", maxBytes, maxBytes >> 20)
             : fmt::format("{} bytes", maxBytes);
}

/// The problem with a file whose status is `st`, or nothing.
std::optional<std::string> statusProblem(const struct stat& st, std::uintmax_t maxBytes) {
  if (S_ISDIR(st.st_mode)) return std::string("is a directory, expected a file");
  if (!S_ISREG(st.st_mode)) {
    return fmt::format("is {}, expected a regular file", kindOf(st.st_mode));
  }
  if (std::uintmax_t(st.st_size) > maxBytes) {
    return fmt::format("is {} bytes, above the cap of {}", std::uintmax_t(st.st_size),
                       capText(maxBytes));
  }
  return std::nullopt;
}

struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::optional<std::string> inputFileProblem(const std::string& path, std::uintmax_t maxBytes) {
  if (path.empty()) return std::string("no file name given");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return std::string("does not exist");
    return fmt::format("cannot be checked: {}", std::strerror(errno));
  }
  return statusProblem(st, maxBytes);
}

void checkInputFile(const std::string& path, std::uintmax_t maxBytes, const std::string& where) {
  if (const auto problem = inputFileProblem(path, maxBytes)) {
    throw InputError(path, where, *problem);
  }
}

std::string readInputFile(const std::string& path, std::uintmax_t maxBytes,
                          const std::string& where) {
  checkInputFile(path, maxBytes, where);
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (file.fd < 0) {
    throw InputError(path, where, fmt::format("cannot open file: {}", std::strerror(errno)));
  }
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) {
    throw InputError(path, where, fmt::format("cannot check file: {}", std::strerror(errno)));
  }
  if (const auto problem = statusProblem(st, maxBytes)) throw InputError(path, where, *problem);
  std::string bytes(size_t(st.st_size), '\0');
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(file.fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(path, where, fmt::format("cannot read: {}", std::strerror(errno)));
    if (n == 0) break;  // the file shrank since fstat: read what is there
    done += size_t(n);
  }
  bytes.resize(done);
  return bytes;
}

}  // namespace warpcheck
