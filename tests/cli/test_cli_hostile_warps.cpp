// Hostile plugins, programs and outputs (issue 25 items 3-5, 7-11, 14, 16, 20): every case gives
// its documented status or exit code with one clear message, and leaves nothing behind. Each
// test fails on the code before issue 25.
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdio.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "test_files.h"
#include "tiny_scene.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;
using test::RunResult;

constexpr int kPairs = 5;  // the tiny path with refresh 3

std::vector<std::string> statuses(const nlohmann::json& results) {
  std::vector<std::string> out;
  for (const nlohmann::json& p : results.at("pairs")) out.push_back(p.at("status"));
  return out;
}

/// Ends `pid` (SIGKILL after `seconds`) and reaps it; its wait status.
int waitOrKill(pid_t pid, double seconds) {
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    ::usleep(20000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

bool waitForFile(const std::string& file, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!fs::exists(file) && std::chrono::steady_clock::now() < deadline) ::usleep(20000);
  return fs::exists(file);
}

/// The names in `dir` starting with `prefix`.
std::vector<std::string> entriesStartingWith(const fs::path& dir, const std::string& prefix) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0) out.push_back(name);
  }
  return out;
}

class CliHostileWarpsTest : public test::ScratchDirTest {
 protected:
  CliHostileWarpsTest() : ScratchDirTest("test_cli_hostile_warps") {}

  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("warpcheck_test_cli_hostile_warps_ds_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    test::writeText(*root_ / "scene.json", test::kTinySceneJson);
    test::writeText(*root_ / "path.json", test::kTinyPathJson);
    const Scene scene = Scene::load((*root_ / "scene.json").string());
    const CameraPath path =
        loadCameraPath((*root_ / "path.json").string(),
                       [&](double x, double y) { return scene.terrainHeight(x, y); });
    DatasetOptions options;
    options.refresh = 3;
    exportDataset(scene, path, options, datasetDir(), "scene.json", "path.json");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static std::string datasetDir() { return (*root_ / "ds").string(); }

  RunResult validate(const std::string& args, const std::string& out) const {
    return test::runWarpcheck("validate '" + datasetDir() + "' " + args + " --out '" + out + "'",
                              dir_, 120);
  }
  RunResult plugin(const std::string& config, const std::string& out) const {
    return validate(
        fmt::format("--plugin '{}' --plugin-config '{}'", WARPCHECK_HOSTILE_PLUGIN, config), out);
  }
  static nlohmann::json results(const std::string& out) {
    return nlohmann::json::parse(test::readText(out + "/results.json"));
  }

  static fs::path* root_;
};

fs::path* CliHostileWarpsTest::root_ = nullptr;

// Item 3: a plugin pointing output->data at its own buffer had its flow silently ignored
// (pairs "ok" with density 0).
TEST_F(CliHostileWarpsTest, APluginReplacingTheOutputBufferFailsItsPairsNamingTheRule) {
  const RunResult r = plugin("replace-data", path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = results(path("out"));
  EXPECT_EQ(statuses(j), std::vector<std::string>(kPairs, "failed"));
  const std::string message = j.at("pairs").at(0).at("message");
  EXPECT_NE(message.find("replaced warpcheck_output.data with its own buffer"), std::string::npos)
      << message;
  EXPECT_NE(message.find("on pair 000000-000001"), std::string::npos) << message;
  EXPECT_NE(message.find(WARPCHECK_HOSTILE_PLUGIN), std::string::npos) << message;
}

// Item 5: sizes the plugin wrote were used to size and copy its output (bad_alloc, exit 3,
// or a read past the buffer for 65x48).
TEST_F(CliHostileWarpsTest, PluginWrittenSizesAreCheckedBeforeUseAndFailThePair) {
  for (const char* size : {"1000000,1000000", "-5,-5", "65,48"}) {
    const std::string out = path(std::string("out-") + size);
    const RunResult r = plugin(std::string("size=") + size, out);
    ASSERT_EQ(r.exitCode, 0) << size << ": " << r.err;
    const nlohmann::json j = results(out);
    EXPECT_EQ(statuses(j), std::vector<std::string>(kPairs, "failed")) << size;
    const std::string message = j.at("pairs").at(3).at("message");
    std::string shown = size;
    shown.replace(shown.find(','), 1, "x");
    EXPECT_NE(
        message.find("set warpcheck_output to " + shown + " but the dataset's frames are 64x48"),
        std::string::npos)
        << message;
    EXPECT_NE(message.find("on pair 000003-000004"), std::string::npos) << message;
  }
}

// Item 4: a plugin's name and error string with Latin-1 bytes, ESC sequences and a CR ended the
// run with exit 3 (JSON type_error 316) and wrote nothing.
TEST_F(CliHostileWarpsTest, PluginStringsThatAreNotUtf8AreStoredAsCleanUtf8) {
  const RunResult r = plugin("latin1", path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string text = test::readText(path("out/results.json"));
  EXPECT_EQ(validUtf8(text), text);
  EXPECT_EQ(text.find('\x1b'), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(statuses(j), std::vector<std::string>(kPairs, "failed"));
  EXPECT_EQ(j.at("pairs").at(0).at("message"),
            "plugin returned 1: caf\xEF\xBF\xBD [31mred[0m \xEF\xBF\xBD end");
  const std::string description = j.at("candidate").at("description");
  EXPECT_NE(description.find("\"caf\xEF\xBF\xBD [2J\""), std::string::npos) << description;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
}

// Item 7: a FIFO given as --plugin hung in dlopen.
TEST_F(CliHostileWarpsTest, AFifoAsPluginIsRefusedLikeEveryInput) {
  const std::string fifo = path("f.so");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const auto start = std::chrono::steady_clock::now();
  const RunResult r = test::runWarpcheck(
      "validate '" + datasetDir() + "' --plugin '" + fifo + "' --out '" + path("out") + "'", dir_,
      20);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 15);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find(fifo + ": --plugin: is a FIFO"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
}

// Item 4: the 400-byte cut of a stderr line split "é" after 399 bytes, and a program's
// non-UTF-8 or control bytes ended the whole run.
TEST_F(CliHostileWarpsTest, ProgramStderrIsCutOnCharacterBoundariesAndCleaned) {
  const std::string script = write("noisy.sh",
                                   "printf '%0399d\\303\\251tail\\n' 0 | tr 0 a >&2\n"
                                   "printf 'caf\\351 \\033[2J\\rline\\000end\\n' >&2\nexit 1\n");
  const RunResult r = validate("--command 'sh " + script + "'", path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string text = test::readText(path("out/results.json"));
  EXPECT_EQ(validUtf8(text), text);
  const nlohmann::json j = nlohmann::json::parse(text);
  const std::string message = j.at("pairs").at(0).at("message");
  EXPECT_NE(message.find("\n" + std::string(399, 'a') + "…\n"), std::string::npos) << message;
  EXPECT_NE(message.find("\ncaf\xEF\xBF\xBD [2Jlineend"), std::string::npos) << message;
}

// Item 10: the random temporary directory reached results.json through {target_json} (only
// {out} was replaced), so two runs of the same program differed.
TEST_F(CliHostileWarpsTest, TemporaryPathsNeverReachStoredMessages) {
  const std::string script =
      write("paths.sh",
            "echo \"json $1\" >&2; echo \"dir $(dirname \"$1\")\" >&2; echo \"out $2\" >&2; "
            "exit 3\n");
  const std::string command = "--command 'sh " + script + " {target_json} {out}'";
  ASSERT_EQ(validate(command, path("a")).exitCode, 0);
  ASSERT_EQ(validate(command, path("b")).exitCode, 0);
  EXPECT_EQ(test::readText(path("a/results.json")), test::readText(path("b/results.json")));
  const std::string message = results(path("a")).at("pairs").at(0).at("message");
  EXPECT_NE(message.find("json {target_json}\ndir {tmp}/000000-000001\nout {out}"),
            std::string::npos)
      << message;
}

// Item 11: --threads 1 with --jobs 3 printed TBB's "workers limited to 0" warning.
TEST_F(CliHostileWarpsTest, JobsAboveAnExplicitThreadsLimitAreSilent) {
  const RunResult r =
      test::runWarpcheck("--threads 1 validate '" + datasetDir() +
                             "' --command 'true {out}' --jobs 3 --out '" + path("out") + "'",
                         dir_, 120);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.err.find("TBB"), std::string::npos) << r.err;
  EXPECT_EQ(r.err, "");
}

// Item 8: {target_json} was written without a check, so a full $TMPDIR blamed the program.
// RLIMIT_FSIZE 0 (with SIGXFSZ ignored) makes every file write fail as a full disk would; the
// output goes through a pipe, which the limit does not cover.
TEST_F(CliHostileWarpsTest, AFailedWriteOfTargetJsonIsExitThreeNamingTheFile) {
  const std::string command = fmt::format(
      "trap '' XFSZ; ulimit -f 0; timeout 60 '{}' validate '{}' --command 'cat {{target_json}}' "
      "--out '{}' 2>&1; echo \"rc=$?\"",
      WARPCHECK_EXE, datasetDir(), path("out"));
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  ::pclose(pipe);
  EXPECT_NE(output.find("rc=3"), std::string::npos) << output;
  EXPECT_NE(output.find("target.json: File too large"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(path("out")));
}

// Item 9: SIGTERM and SIGINT killed the programs but left $TMPDIR/warpcheck-command-XXXXXX
// and the .wc-stage-* directory beside OUT.
TEST_F(CliHostileWarpsTest, ATerminationSignalLeavesNoTemporaryOrStagingDirectory) {
  const fs::path tmp = dir_ / "tmp";
  fs::create_directories(tmp);
  const std::string started = path("started");
  const std::string script = write("stuck.sh", "touch " + started + "; sleep 60\n");
  for (const int sig : {SIGTERM, SIGINT}) {
    fs::remove(started);
    const std::string old = std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "";
    ::setenv("TMPDIR", tmp.c_str(), 1);
    const pid_t pid = test::spawnWarpcheck({"validate", datasetDir(), "--command", "sh " + script,
                                            "--jobs", "1", "--out", path("out")});
    if (old.empty()) {
      ::unsetenv("TMPDIR");
    } else {
      ::setenv("TMPDIR", old.c_str(), 1);
    }
    ASSERT_GT(pid, 0);
    ASSERT_TRUE(waitForFile(started, 60)) << "the program never started";
    ASSERT_FALSE(entriesStartingWith(tmp, "warpcheck-command-").empty());
    ASSERT_EQ(entriesStartingWith(dir_, ".wc-stage-").size(), 1u);
    ::kill(pid, sig);
    const int status = waitOrKill(pid, 20);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << sig << ": status " << status;
    EXPECT_EQ(entriesStartingWith(tmp, "").size(), 0u) << sig;
    EXPECT_EQ(entriesStartingWith(dir_, ".wc-").size(), 0u) << sig;
    EXPECT_FALSE(fs::exists(path("out"))) << sig;
  }
}

// Item 12: a daemon a program started in a new session (setsid) outlived warpcheck. warpcheck
// is a subreaper now: the daemon re-parents to it and is killed when the run ends.
TEST_F(CliHostileWarpsTest, ADaemonAProgramStartsInANewSessionEndsWithTheRun) {
  const std::string pidFile = path("daemon.pid");
  const std::string script =
      write("daemon.sh", "if [ $1 = 000000-000001 ]; then setsid sh -c 'echo $$ > " + pidFile +
                             "; exec sleep 60' </dev/null >/dev/null 2>&1 &\n"
                             "  while [ ! -s " +
                             pidFile + " ]; do sleep 0.05; done; fi\nexit 1\n");
  const RunResult r = validate("--command 'sh " + script + " {pair}' --jobs 1", path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  ASSERT_TRUE(fs::exists(pidFile));
  const pid_t daemon = std::stoi(test::readText(pidFile));
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    gone = ::kill(daemon, 0) != 0;
    if (!gone) ::usleep(20000);
  }
  if (!gone) ::kill(daemon, SIGKILL);  // leave nothing behind either way
  EXPECT_TRUE(gone) << "the daemon " << daemon << " outlived warpcheck";
}

// Item 14: a second run into the same OUT removed the first one's staging directory.
TEST_F(CliHostileWarpsTest, ASecondRunIntoTheSameOutIsExitThreeNamingTheFirst) {
  const std::string started = path("started");
  const std::string script = write("slow.sh", "touch " + started + "; sleep 60\n");
  const pid_t first = test::spawnWarpcheck(
      {"validate", datasetDir(), "--command", "sh " + script, "--jobs", "1", "--out", path("out")});
  ASSERT_GT(first, 0);
  ASSERT_TRUE(waitForFile(started, 60)) << "the first run's program never started";
  const RunResult second = validate("--model di", path("out"));
  EXPECT_EQ(second.exitCode, 3) << second.err;
  EXPECT_NE(second.err.find(fmt::format("is in use by another warpcheck (pid {})", first)),
            std::string::npos)
      << second.err;
  EXPECT_EQ(entriesStartingWith(dir_, ".wc-stage-").size(), 1u) << "the first run's staging";
  ::kill(first, SIGTERM);
  waitOrKill(first, 20);
  // Once the first has ended, the same OUT is free again.
  const RunResult third = validate("--model di", path("out"));
  EXPECT_EQ(third.exitCode, 0) << third.err;
  EXPECT_EQ(entriesStartingWith(dir_, ".wc-").size(), 0u);
}

// Item 16: one rule for an OUT that is a symbolic link, and the default OUT stays inside the
// dataset.
TEST_F(CliHostileWarpsTest, AnOutThatIsASymbolicLinkIsExitTwoForEveryCommand) {
  fs::create_directories(dir_ / "real");
  fs::create_directory_symlink(dir_ / "real", dir_ / "link");
  fs::create_symlink(dir_ / "nowhere", dir_ / "dangling");
  const std::string sweep = std::string(WARPCHECK_SOURCE_DIR) + "/tests/sweep/data/tiny_sweep.json";
  for (const char* out : {"link", "dangling"}) {
    for (const std::string& args :
         {"validate '" + datasetDir() + "' --model di --out '" + path(out) + "'",
          "sweep '" + sweep + "' --out '" + path(out) + "'"}) {
      const RunResult r = test::runWarpcheck(args, dir_, 120);
      EXPECT_EQ(r.exitCode, 2) << args << ": " << r.err;
      EXPECT_NE(r.err.find(path(out) + ": --out: is a symbolic link"), std::string::npos)
          << args << ": " << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
  }
  EXPECT_TRUE(fs::is_empty(dir_ / "real"));
  const RunResult proc = test::runWarpcheck("sweep '" + sweep + "' --out /proc/x", dir_, 120);
  EXPECT_EQ(proc.exitCode, 2) << proc.err;
  EXPECT_EQ(proc.err.find("filesystem error"), std::string::npos) << proc.err;
  EXPECT_NE(proc.err.find("/proc/x: --out:"), std::string::npos) << proc.err;

  // A dataset whose validation/ links elsewhere: the default OUT is refused.
  fs::copy(datasetDir(), dir_ / "ds", fs::copy_options::recursive);
  fs::create_directory_symlink(dir_ / "real", dir_ / "ds/validation");
  const RunResult d = test::runWarpcheck("validate '" + path("ds") + "' --model di", dir_, 120);
  EXPECT_EQ(d.exitCode, 2) << d.err;
  EXPECT_NE(d.err.find("ds/validation: --out: is a symbolic link"), std::string::npos) << d.err;
  EXPECT_TRUE(fs::is_empty(dir_ / "real"));
}

// Item 20: a file name with an embedded NUL was cut at the NUL when opened, and a dataset of no
// pairs passed --require-all and every gate.
TEST_F(CliHostileWarpsTest, ADatasetWithANulInAFileNameOrWithoutPairsIsExitTwo) {
  fs::copy(datasetDir(), dir_ / "nul", fs::copy_options::recursive);
  nlohmann::json j = nlohmann::json::parse(test::readText(dir_ / "nul/dataset.json"));
  j["frames"][0]["image"] = std::string("frames/000000.exr\0.png", 22);
  test::writeText(dir_ / "nul/dataset.json", j.dump(1));
  const RunResult nul = test::runWarpcheck(
      "validate '" + path("nul") + "' --model di --out '" + path("o1") + "'", dir_, 120);
  EXPECT_EQ(nul.exitCode, 2) << nul.err;
  EXPECT_NE(nul.err.find("/frames/0/image: holds a NUL character"), std::string::npos) << nul.err;

  fs::copy(datasetDir(), dir_ / "none", fs::copy_options::recursive);
  j = nlohmann::json::parse(test::readText(dir_ / "none/dataset.json"));
  j["pairs"] = nlohmann::json::array();
  test::writeText(dir_ / "none/dataset.json", j.dump(1));
  const RunResult none = test::runWarpcheck(
      "validate '" + path("none") + "' --model di --require-all --out '" + path("o2") + "'", dir_,
      120);
  EXPECT_EQ(none.exitCode, 2) << none.err;
  EXPECT_NE(none.err.find("dataset.json: /pairs: is empty"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(path("o1")));
  EXPECT_FALSE(fs::exists(path("o2")));
}

// Item 6: a plugin that crashed, called exit() or hung took the whole run with it (rc 139, rc 0
// without OUT, or forever). With --plugin-isolated each fails its pair only.
TEST_F(CliHostileWarpsTest, AnIsolatedPluginsCrashExitOrHangFailsThatPairOnly) {
  const struct {
    const char* config;
    const char* status;
    const char* message;
  } cases[] = {
      {"crash-pair=1", "failed",
       "the isolated plugin process was killed by signal 11 (SEGV) during "
       "warpcheck_plugin_warp"},
      {"exit-pair=2", "failed", "the isolated plugin process exited with status 0 during"},
      {"hang-pair=3", "timeout", "warpcheck_plugin_warp ran longer than --timeout-s 1"},
  };
  for (const auto& c : cases) {
    const std::string out = path(c.config);
    const auto start = std::chrono::steady_clock::now();
    const RunResult r = validate(fmt::format("--plugin '{}' --plugin-config {} --plugin-isolated "
                                             "--timeout-s 1",
                                             WARPCHECK_HOSTILE_PLUGIN, c.config),
                                 out);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60);
    ASSERT_EQ(r.exitCode, 0) << c.config << ": " << r.err;
    const nlohmann::json j = results(out);
    const int bad = c.config[std::string(c.config).size() - 1] - '0';
    std::vector<std::string> expected(kPairs, "ok");
    expected[size_t(bad)] = c.status;
    EXPECT_EQ(statuses(j), expected) << c.config;
    const std::string message = j.at("pairs").at(bad).at("message");
    EXPECT_NE(message.find(c.message), std::string::npos) << message;
    EXPECT_NE(
        message.find(fmt::format("on pair {:06d}-", j.at("pairs").at(bad).at("base").get<int>())),
        std::string::npos)
        << message;
  }
}

TEST_F(CliHostileWarpsTest, AnIsolatedPluginGivesTheInProcessResultsBitForBit) {
  const std::string plugin = fmt::format("--plugin '{}'", WARPCHECK_EXAMPLE_PLUGIN);
  const RunResult in = validate(plugin, path("in"));
  ASSERT_EQ(in.exitCode, 0) << in.err;
  const RunResult iso = validate(plugin + " --plugin-isolated", path("iso"));
  ASSERT_EQ(iso.exitCode, 0) << iso.err;
  EXPECT_EQ(test::readText(path("iso/pairs.csv")), test::readText(path("in/pairs.csv")));
  // Loading errors keep their in-process message and exit code.
  const RunResult bad = validate(plugin + " --plugin-isolated --plugin-config nonsense", path("b"));
  EXPECT_EQ(bad.exitCode, 2) << bad.err;
  EXPECT_NE(bad.err.find("example plugin: unknown config 'nonsense'"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(path("b")));
}

}  // namespace
}  // namespace warpcheck
