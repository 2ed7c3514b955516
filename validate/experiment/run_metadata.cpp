#include <fmt/format.h>
#include <sys/utsname.h>
#include <warpcheck/validate/experiment/run_metadata.h>

#include <array>
#include <cstdio>
#include <ctime>

namespace warpcheck {

namespace {

std::string trimmedCommandOutput(const char* command) {
  std::string out;
  if (FILE* pipe = popen(command, "r")) {
    std::array<char, 256> buf{};
    while (fgets(buf.data(), int(buf.size()), pipe)) out += buf.data();
    pclose(pipe);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

RunMetadata collectRunMetadata(const std::string& command) {
  RunMetadata m;
  m.warpcheckVersion = WARPCHECK_VERSION;
  m.command = command;
#ifdef WARPCHECK_SOURCE_SCENES_DIR
  m.gitCommit = trimmedCommandOutput(
      fmt::format("git -C '{}/..' rev-parse --short HEAD 2>/dev/null", WARPCHECK_SOURCE_SCENES_DIR)
          .c_str());
#endif
  utsname u{};
  if (uname(&u) == 0) m.machine = fmt::format("{} {} {}", u.nodename, u.sysname, u.machine);
  const std::time_t now = std::time(nullptr);
  std::array<char, 64> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  m.date = buf.data();
  return m;
}

}  // namespace warpcheck
