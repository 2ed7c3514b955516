#pragma once
/// Runs the built `warpcheck` executable for end-to-end tests (tests/cli).
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "test_files.h"

namespace warpcheck::test {

struct RunResult {
  int exitCode = -1;
  std::string err, out;
};

/// Runs `warpcheck <args>` (arguments already shell-quoted where needed) under `timeout`
/// seconds, in `workDir` when it is not empty, with stdout and stderr caught through files in
/// `scratch` (removed afterwards). A hung run ends with exit code 124 instead of hanging ctest.
inline RunResult runWarpcheck(const std::string& args, const std::filesystem::path& scratch,
                              int timeoutS = 300, const std::filesystem::path& workDir = {}) {
  const std::filesystem::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  std::string cmd = workDir.empty() ? "" : "cd '" + workDir.string() + "' && ";
  cmd += "timeout " + std::to_string(timeoutS) + " '" + WARPCHECK_EXE + "' " + args + " >'" +
         out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = readText(err);
  r.out = readText(out);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

}  // namespace warpcheck::test
