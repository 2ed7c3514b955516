#pragma once
/// Runs the built `warpcheck` executable for end-to-end tests (tests/cli).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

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

/// Starts `warpcheck <args>` (one argument per element, no shell) in the background with stdout
/// and stderr on /dev/null, for tests that signal it; returns its pid (the caller waits for it),
/// or -1 if it could not be started.
inline pid_t spawnWarpcheck(const std::vector<std::string>& args) {
  std::vector<std::string> words = {WARPCHECK_EXE};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int spawned = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return spawned == 0 ? pid : -1;
}

}  // namespace warpcheck::test
