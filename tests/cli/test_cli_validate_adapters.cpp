// `warpcheck validate --command` and `--plugin` (validate/warps/subprocess_warp.h, validate/warps/plugin_warp.h,
// <warpcheck/validate/warps/warp_plugin.h>, docs/validate-your-warp.md): one warp written three ways
// (a C plugin, a Python program, files) gives byte-identical pairs.csv; then every way a program
// or a plugin can fail, each with its documented status or exit code and message.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/warps/subprocess_warp.h>
#include <warpcheck/validate/warps/warp.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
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

/// Debian's interpreter, where python3-numpy installs (a python3 first on PATH may lack numpy).
constexpr const char* kPython = "/usr/bin/python3";
const std::string kDepthWarpPy = std::string(WARPCHECK_SOURCE_DIR) + "/tests/plugin/depth_warp.py";
/// The tiny path's pairs with refresh 3: (0,1) (0,2) (0,3) (3,4) (3,5).
constexpr int kPairs = 5;

std::vector<std::vector<std::string>> csvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) {
    std::vector<std::string> cells;
    std::stringstream l(line);
    for (std::string cell; std::getline(l, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

/// Column `name` of every data row of pairs.csv.
std::vector<std::string> column(const std::string& csv, const std::string& name) {
  const auto rows = csvRows(csv);
  size_t c = 0;
  while (c < rows.at(0).size() && rows[0][c] != name) ++c;
  std::vector<std::string> out;
  for (size_t r = 1; r < rows.size(); ++r) out.push_back(c < rows[r].size() ? rows[r][c] : "");
  return out;
}

/// The example plugin's warp (tests/plugin/example_plugin.c) in C++, operation for operation.
FlowField depthWarp(const DatasetIndex& ds, const DatasetPair& pair, const Frame& base) {
  const Intrinsics& k = ds.intrinsics;
  const glm::dmat4& b = ds.frames[size_t(pair.base)].worldFromCamera;
  const glm::dmat4& t = ds.frames[size_t(pair.target)].worldFromCamera;
  const auto at = [](const glm::dmat4& m, int row, int col) { return m[col][row]; };
  FlowField f;
  f.allocate(k.width, k.height, WithMask::kNo);
  for (int j = 0; j < k.height; ++j) {
    for (int i = 0; i < k.width; ++i) {
      const size_t n = size_t(j) * size_t(k.width) + size_t(i);
      const double u = i + 0.5, v = j + 0.5, z = base.depth[n];
      const double x = (u - k.cx) / k.fx * z, y = (v - k.cy) / k.fy * z;
      double d[3], c[3];
      for (int r = 0; r < 3; ++r) {
        d[r] = at(b, r, 0) * x + at(b, r, 1) * y + at(b, r, 2) * z + at(b, r, 3) - at(t, r, 3);
      }
      for (int r = 0; r < 3; ++r) c[r] = at(t, 0, r) * d[0] + at(t, 1, r) * d[1] + at(t, 2, r) * d[2];
      if (!std::isfinite(z) || !(c[2] > 0.0)) continue;
      f.u[n] = float(k.fx * c[0] / c[2] + k.cx - u);
      f.v[n] = float(k.fy * c[1] / c[2] + k.cy - v);
    }
  }
  return f;
}

bool processGone(pid_t pid) {
  if (::kill(pid, 0) != 0) return true;
  // A zombie not yet reaped by init has ended too.
  const std::string stat = test::readText("/proc/" + std::to_string(pid) + "/stat");
  const size_t close = stat.rfind(')');
  return close == std::string::npos || stat.substr(close + 2, 1) == "Z";
}

class CliValidateAdaptersTest : public test::ScratchDirTest {
 protected:
  CliValidateAdaptersTest() : ScratchDirTest("test_cli_validate_adapters") {}

  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("warpcheck_test_cli_validate_adapters_ds_" + std::to_string(::getpid())));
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
  static DatasetIndex index() { return readDatasetIndex(datasetDir()); }

  RunResult validate(const std::string& args, const std::string& out) const {
    return test::runWarpcheck("validate '" + datasetDir() + "' " + args + " --out '" + out + "'",
                              dir_);
  }

  /// The depth-image warp of every pair as .flo files in `dir`.
  static void writeDepthWarpFiles(const fs::path& dir) {
    fs::create_directories(dir);
    const DatasetIndex ds = index();
    for (const DatasetPair& pair : ds.pairs) {
      const Frame base = readFrameExr(ds.pathOf(ds.frames[size_t(pair.base)].image));
      writeFlowFile((dir / fmt::format("{:06d}-{:06d}.flo", pair.base, pair.target)).string(),
                    depthWarp(ds, pair, base));
    }
  }

  static fs::path* root_;
};

fs::path* CliValidateAdaptersTest::root_ = nullptr;

TEST(CommandLine, SplitsLikeAShellWithoutExpansions) {
  using V = std::vector<std::string>;
  EXPECT_EQ(splitCommandLine("prog  a\tb\n c"), (V{"prog", "a", "b", "c"}));
  EXPECT_EQ(splitCommandLine("sh -c 'echo $HOME *' x"), (V{"sh", "-c", "echo $HOME *", "x"}));
  EXPECT_EQ(splitCommandLine(R"(p "a \"b\" \\ \n" c\ d '')"),
            (V{"p", R"(a "b" \ \n)", "c d", ""}));
  EXPECT_EQ(splitCommandLine(R"(p a"b"'c'd)"), (V{"p", "abcd"}));
  for (const char* bad : {"", "   ", "p 'open", "p \"open", "p end\\"}) {
    EXPECT_THROW(splitCommandLine(bad), InputError) << bad;
  }
}

TEST(CommandLine, ExpandsPlaceholdersAndRejectsUnknownOnes) {
  const std::map<std::string, std::string> values = {
      {"base_exr", "/d/frames/000000.exr"}, {"target_json", "/t/a b.json"}, {"out", "/t/o.flo"},
      {"base", "0"}, {"target", "3"}, {"pair", "000000-000003"}, {"dataset", "/d"}};
  EXPECT_EQ(expandPlaceholders("--in={base_exr},{target_json}", values),
            "--in=/d/frames/000000.exr,/t/a b.json");
  EXPECT_EQ(expandPlaceholders("{pair}:{base}-{target}@{dataset}>{out}", values),
            "000000-000003:0-3@/d>/t/o.flo");
  EXPECT_EQ(expandPlaceholders("{{out}} }}", values), "{out} }");
  for (const char* bad : {"{outt}", "{ out}", "{", "x}", "{base_exr"}) {
    try {
      expandPlaceholders(bad, values);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--command"), std::string::npos) << e.what();
    }
  }
}

TEST_F(CliValidateAdaptersTest, OneWarpWrittenThreeWaysGivesIdenticalPairsCsv) {
  const fs::path files = dir_ / "files";
  writeDepthWarpFiles(files);
  const RunResult f = validate("--candidate '" + files.string() + "'", path("files-out"));
  ASSERT_EQ(f.exitCode, 0) << f.err;
  const RunResult p = validate(fmt::format("--plugin '{}'", WARPCHECK_EXAMPLE_PLUGIN), path("p"));
  ASSERT_EQ(p.exitCode, 0) << p.err;
  EXPECT_NE(p.out.find("plugin-warpcheck_example_plugin: 5 pairs: 5 ok"), std::string::npos)
      << p.out;
  const RunResult c = validate(fmt::format("--command \"{} '{}' {{base_exr}} {{target_json}} "
                                           "{{out}}\" --out-ext .npy",
                                           kPython, kDepthWarpPy),
                               path("c"));
  ASSERT_EQ(c.exitCode, 0) << c.err;

  const std::string csv = test::readText(path("files-out/pairs.csv"));
  EXPECT_EQ(test::readText(path("p/pairs.csv")), csv);
  EXPECT_EQ(test::readText(path("c/pairs.csv")), csv);
  EXPECT_EQ(column(csv, "status"), std::vector<std::string>(kPairs, "ok"));
  // The exact warp of a static scene: only float rounding remains (the di model's 1e-6 px).
  for (const std::string& mean : column(csv, "candidate_noc_mean_px")) {
    EXPECT_LT(std::stod(mean), 1e-4);
  }
  for (const std::string& density : column(csv, "candidate_noc_density")) {
    EXPECT_EQ(density, "1");
  }
}

TEST_F(CliValidateAdaptersTest, JobsDoNotChangeTheResults) {
  const std::string cmd = fmt::format("--command \"{} '{}' {{base_exr}} {{target_json}} {{out}}\" "
                                      "--out-ext .npy",
                                      kPython, kDepthWarpPy);
  const RunResult one = validate(cmd + " --jobs 1", path("j1"));
  ASSERT_EQ(one.exitCode, 0) << one.err;
  const RunResult three = validate(cmd + " --jobs 3", path("j3"));
  ASSERT_EQ(three.exitCode, 0) << three.err;
  EXPECT_EQ(test::readText(path("j1/pairs.csv")), test::readText(path("j3/pairs.csv")));
  EXPECT_EQ(test::readText(path("j1/results.json")), test::readText(path("j3/results.json")));
}

TEST_F(CliValidateAdaptersTest, PlaceholdersAndTargetJsonFollowTheContract) {
  const fs::path seen = dir_ / "seen";
  fs::create_directories(seen);
  // Each argument on its own line, and a copy of the pair's JSON; writes no {out}.
  const std::string script = write(
      "seen.sh", "printf '%s\\n' \"$@\" > " + seen.string() + "/$6.args; cp \"$2\" " +
                     seen.string() + "/$6.json\n");
  const RunResult r = validate("--command 'sh " + script +
                                   " {base_exr} {target_json} {out} {base} {target} {pair} "
                                   "{dataset} {{x}}'",
                               path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const DatasetIndex ds = index();
  const std::string dsAbs = fs::absolute(datasetDir()).lexically_normal().string();
  for (size_t i = 0; i < ds.pairs.size(); ++i) {
    const DatasetPair& pair = ds.pairs[i];
    const std::string stem = fmt::format("{:06d}-{:06d}", pair.base, pair.target);
    SCOPED_TRACE(stem);
    std::vector<std::string> args;
    std::stringstream s(test::readText(seen / (stem + ".args")));
    for (std::string line; std::getline(s, line);) args.push_back(line);
    ASSERT_EQ(args.size(), 8u);
    EXPECT_EQ(args[0], dsAbs + "/" + ds.frames[size_t(pair.base)].image);
    EXPECT_EQ(fs::path(args[1]).filename(), "target.json");
    EXPECT_EQ(fs::path(args[2]).filename(), "out.flo");
    EXPECT_EQ(fs::path(args[1]).parent_path(), fs::path(args[2]).parent_path());
    EXPECT_FALSE(fs::exists(args[1])) << "the private temporary directory is removed";
    EXPECT_EQ(args[3], std::to_string(pair.base));
    EXPECT_EQ(args[4], std::to_string(pair.target));
    EXPECT_EQ(args[5], stem);
    EXPECT_EQ(args[6], dsAbs);
    EXPECT_EQ(args[7], "{x}");

    const nlohmann::ordered_json j =
        nlohmann::ordered_json::parse(test::readText(seen / (stem + ".json")));
    std::vector<std::string> keys;
    for (const auto& [key, value] : j.items()) keys.push_back(key);
    EXPECT_EQ(keys, (std::vector<std::string>{"base", "target", "intrinsics", "world_from_base",
                                              "world_from_target", "p", "time_s"}));
    EXPECT_EQ(j.at("base"), pair.base);
    EXPECT_EQ(j.at("target"), pair.target);
    const nlohmann::json& k = j.at("intrinsics");
    EXPECT_EQ(k.size(), 6u);
    EXPECT_EQ(k.at("width"), ds.intrinsics.width);
    EXPECT_EQ(k.at("height"), ds.intrinsics.height);
    EXPECT_EQ(k.at("fx").get<double>(), ds.intrinsics.fx);
    EXPECT_EQ(k.at("fy").get<double>(), ds.intrinsics.fy);
    EXPECT_EQ(k.at("cx").get<double>(), ds.intrinsics.cx);
    EXPECT_EQ(k.at("cy").get<double>(), ds.intrinsics.cy);
    const glm::dmat4& b = ds.frames[size_t(pair.base)].worldFromCamera;
    const glm::dmat4& t = ds.frames[size_t(pair.target)].worldFromCamera;
    for (int row = 0; row < 4; ++row) {
      for (int col = 0; col < 4; ++col) {
        EXPECT_EQ(j.at("world_from_base").at(row).at(col).get<double>(), b[col][row]);
        EXPECT_EQ(j.at("world_from_target").at(row).at(col).get<double>(), t[col][row]);
      }
    }
    ASSERT_EQ(j.at("p").size(), 6u);
    for (int n = 0; n < 6; ++n) EXPECT_EQ(j.at("p").at(n).get<double>(), pair.p[n]);
    EXPECT_EQ(j.at("time_s").get<double>(), ds.frames[size_t(pair.target)].timeS);
    EXPECT_NE(j.at("time_s").get<double>(), ds.frames[size_t(pair.base)].timeS);
  }
  // Nothing written to {out}: every pair failed, and says so.
  const nlohmann::json results = nlohmann::json::parse(test::readText(path("out/results.json")));
  EXPECT_EQ(results.at("summary").at("failed"), kPairs);
  EXPECT_NE(results.at("pairs").at(0).at("message").get<std::string>().find(
                "wrote nothing to {out}"),
            std::string::npos);
}

TEST_F(CliValidateAdaptersTest, FailingProgramsAreRecordedPerPairAndTheRunGoesOn) {
  const fs::path files = dir_ / "files";
  writeDepthWarpFiles(files);
  // Per pair: 000000-000001 crashes, 000000-000002 prints 15 lines and exits 7, 000000-000003
  // writes nothing, the others copy the right file.
  const std::string script = write(
      "fail.sh", "case $1 in 000000-000001) kill -SEGV $$;; 000000-000002) for i in $(seq 1 15); "
                 "do echo line$i >&2; done; exit 7;; 000000-000003) exit 0;; esac\ncp " +
                     files.string() + "/$1.flo \"$2\"\n");
  const std::string command = "--command 'sh " + script + " {pair} {out}'";
  const RunResult r = validate(command, path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string csv = test::readText(path("out/pairs.csv"));
  EXPECT_EQ(column(csv, "status"),
            (std::vector<std::string>{"failed", "failed", "failed", "ok", "ok"}));
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  EXPECT_EQ(j.at("summary").at("failed"), 3);
  EXPECT_EQ(j.at("summary").at("ok"), 2);
  const std::string crash = j.at("pairs").at(0).at("message");
  EXPECT_NE(crash.find("killed by signal 11 (SEGV)"), std::string::npos) << crash;
  const std::string exit7 = j.at("pairs").at(1).at("message");
  EXPECT_NE(exit7.find("exited with status 7; last stderr lines:\nline6\nline7"),
            std::string::npos)
      << exit7;
  EXPECT_EQ(exit7.substr(exit7.size() - 7), "\nline15");
  EXPECT_EQ(exit7.find("line5\n"), std::string::npos) << "only the last 10 lines";
  const std::string nothing = j.at("pairs").at(2).at("message");
  EXPECT_NE(nothing.find("exited with status 0 but wrote nothing to {out}"), std::string::npos)
      << nothing;

  // --require-all turns them into exit 1, on one line.
  const RunResult all =
      validate(command + " --require-all", path("all"));
  EXPECT_EQ(all.exitCode, 1) << all.err;
  EXPECT_NE(all.err.find("0 missing, 3 failed, 0 timeout; first 000000-000001 failed"),
            std::string::npos)
      << all.err;
  EXPECT_EQ(std::count(all.err.begin(), all.err.end(), '\n'), 1) << all.err;
}

TEST_F(CliValidateAdaptersTest, AProgramPastTheTimeoutIsKilledWithItsChildren) {
  const fs::path files = dir_ / "files";
  writeDepthWarpFiles(files);
  const std::string pidFile = path("sleeper.pid");
  // Pair 000000-000002 starts a background sleeper (same process group) and sleeps itself.
  const std::string script =
      write("slow.sh", "if [ $1 = 000000-000002 ]; then sleep 60 & echo $! > " + pidFile +
                           "; sleep 60; fi\ncp " + files.string() + "/$1.flo \"$2\"\n");
  const auto start = std::chrono::steady_clock::now();
  const RunResult r =
      validate("--command 'sh " + script + " {pair} {out}' --timeout-s 1", path("out"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_LT(seconds, 30.0) << "the run did not wait for the sleepers";
  EXPECT_EQ(column(test::readText(path("out/pairs.csv")), "status"),
            (std::vector<std::string>{"ok", "timeout", "ok", "ok", "ok"}));
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  EXPECT_EQ(j.at("summary").at("timeout"), 1);
  const std::string message = j.at("pairs").at(1).at("message");
  EXPECT_NE(message.find("ran longer than --timeout-s 1"), std::string::npos) << message;
  const pid_t sleeper = std::stoi(test::readText(pidFile));
  for (int i = 0; i < 100 && !processGone(sleeper); ++i) ::usleep(20000);
  EXPECT_TRUE(processGone(sleeper)) << "background child " << sleeper << " survived";
}

// Ctrl-C reaches only warpcheck's process group; the programs run in their own (for
// --timeout-s), so warpcheck must end them itself, with what they started, and then end as
// interrupted, leaving no OUT.
TEST_F(CliValidateAdaptersTest, CtrlCEndsTheRunningProgramWithItsChildrenAndLeavesNoOut) {
  const std::string programPid = path("program.pid"), childPid = path("child.pid");
  const std::string script =
      write("stuck.sh", "sleep 60 & echo $! > " + childPid + "; echo $$ > " + programPid +
                            ".tmp; mv " + programPid + ".tmp " + programPid + "; wait\n");
  const std::string out = path("out");
  const std::string command = "sh " + script + " {pair} {out}";
  const pid_t warpcheck = test::spawnWarpcheck(
      {"validate", datasetDir(), "--command", command, "--jobs", "1", "--out", out});
  ASSERT_GT(warpcheck, 0);
  for (int i = 0; i < 1000 && !fs::exists(programPid); ++i) ::usleep(20000);
  ASSERT_TRUE(fs::exists(programPid)) << "the program never started";
  ASSERT_EQ(::kill(warpcheck, SIGINT), 0);
  int status = 0;
  pid_t ended = 0;
  for (int i = 0; i < 500 && ended == 0; ++i) {
    ended = ::waitpid(warpcheck, &status, WNOHANG);
    if (ended == 0) ::usleep(20000);
  }
  if (ended == 0) {
    ::kill(warpcheck, SIGKILL);
    ::waitpid(warpcheck, &status, 0);
    FAIL() << "warpcheck did not end within 10 s of SIGINT";
  }
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << "status " << status;
  for (const std::string& file : {programPid, childPid}) {
    const pid_t pid = std::stoi(test::readText(file));
    for (int i = 0; i < 100 && !processGone(pid); ++i) ::usleep(20000);
    EXPECT_TRUE(processGone(pid)) << file << ": " << pid << " survived warpcheck's SIGINT";
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliValidateAdaptersTest, BadCommandsAreExitTwoBeforeAnyPair) {
  const struct {
    const char* args;
    const char* message;
  } cases[] = {
      {"--command 'no-such-program-xyz {out}'", "program 'no-such-program-xyz' not found on PATH"},
      {"--command '/etc/passwd {out}'", "program '/etc/passwd' is not an executable file"},
      {"--command 'true {base_exr} {outt}'", "unknown placeholder '{outt}'"},
      {"--command \"true 'open\"", "unterminated ' quote"},
      {"--command 'true {out}' --out-ext .txt", "'.txt' is not a flow format"},
      {"--command 'true {out}' --timeout-s 0", "--timeout-s: 0 is not a positive number"},
      {"--model di --jobs 2", "apply to --command only"},
      {"--model di --command true", "give exactly one of"},
  };
  for (const auto& c : cases) {
    const RunResult r = validate(c.args, path("out"));
    EXPECT_EQ(r.exitCode, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(path("out"))) << c.args;
  }
}

TEST_F(CliValidateAdaptersTest, OutKindImageMakesTheProgramAnImageWarp) {
  if (std::system("command -v oiiotool >/dev/null 2>&1") != 0) GTEST_SKIP() << "no oiiotool";
  // The "warp" copies the base frame's colour as a float TIFF: the image returned must be it.
  SubprocessWarpOptions options;
  options.command = "oiiotool {base_exr} --ch R,G,B -d float -o {out}";
  options.outKind = WarpProduct::kImage;
  options.outExt = ".tif";
  const std::unique_ptr<Warp> warp = makeSubprocessWarp(options);
  EXPECT_EQ(warp->product(), WarpProduct::kImage);
  const DatasetIndex ds = index();
  warp->prepare(ds);
  const Frame base = readFrameExr(ds.pathOf(ds.frames[0].image));
  const WarpOutput out = warp->warp(pairWarpInput(ds, 0, base));
  ASSERT_EQ(out.status, WarpStatus::kOk) << out.message;
  EXPECT_EQ(out.image.width, 64);
  EXPECT_EQ(out.image.height, 48);
  ASSERT_EQ(out.image.channels, 3);
  ASSERT_EQ(out.image.pixels.size(), base.rgb.size());
  EXPECT_EQ(out.image.pixels, base.rgb);
  EXPECT_TRUE(out.flow.u.empty());
}

TEST_F(CliValidateAdaptersTest, PluginWithAnotherAbiVersionIsExitTwoNamingBoth) {
  const RunResult r = validate(fmt::format("--plugin '{}'", WARPCHECK_BAD_ABI_PLUGIN), path("out"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find(WARPCHECK_BAD_ABI_PLUGIN), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("plugin ABI version 999 but this warpcheck expects version 1"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
}

TEST_F(CliValidateAdaptersTest, PluginMissingAFunctionIsExitTwoNamingIt) {
  const RunResult r =
      validate(fmt::format("--plugin '{}'", WARPCHECK_MISSING_WARP_PLUGIN), path("out"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find(WARPCHECK_MISSING_WARP_PLUGIN), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not export the required function warpcheck_plugin_warp"),
            std::string::npos)
      << r.err;
  const RunResult none = validate("--plugin '" + path("nope.so") + "'", path("out"));
  EXPECT_EQ(none.exitCode, 2) << none.err;
  // The rule of every input file, before dlopen (issue 25 item 7).
  EXPECT_NE(none.err.find("nope.so: --plugin: does not exist"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(path("out")));
}

TEST_F(CliValidateAdaptersTest, PluginErrorOnOnePairFailsThatPairOnly) {
  const std::string plugin = fmt::format("--plugin '{}'", WARPCHECK_EXAMPLE_PLUGIN);
  const RunResult r = validate(plugin + " --plugin-config fail-pair=3", path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(column(test::readText(path("out/pairs.csv")), "status"),
            (std::vector<std::string>{"ok", "ok", "ok", "failed", "ok"}));
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  EXPECT_EQ(j.at("pairs").at(3).at("message"),
            "plugin returned 1: example plugin: asked to fail on pair 000003-000004");
  // A create that fails is exit 2 with the plugin's message.
  const RunResult bad = validate(plugin + " --plugin-config nonsense", path("bad"));
  EXPECT_EQ(bad.exitCode, 2) << bad.err;
  EXPECT_NE(bad.err.find("example plugin: unknown config 'nonsense'"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(path("bad")));
}

TEST_F(CliValidateAdaptersTest, AGateIsCrossedByAProgramThatFailsEveryPair) {
  // The README's python3 example where python3 lacks numpy: every pair fails.
  const std::string failing =
      "--command \"sh -c 'echo Traceback >&2; echo ModuleNotFoundError: numpy >&2; exit 1' "
      "{out}\"";
  RunResult r = validate(failing, path("nogate"));
  EXPECT_EQ(r.exitCode, 0) << r.err;  // without a gate a failed pair is reported, not gated
  // The summary line names the first failed pair and its program's last stderr line.
  EXPECT_NE(r.out.find("5 failed, 0 timeout; largest noc mean EPE n/a px; first failed "
                       "000000-000001: program exited with status 1; last stderr lines: … "
                       "ModuleNotFoundError: numpy"),
            std::string::npos)
      << r.out;
  r = validate(failing + " --fail-above noc_mean_px=0.5", path("gate"));
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("warpcheck: validation failed: 5 failed and 0 timeout of 5 pairs"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("first failed 000000-000001: program exited with status 1"),
            std::string::npos)
      << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("gate/results.json")));
  EXPECT_EQ(j["gates"]["crossed"], true);
  EXPECT_EQ(j["gates"]["crossings"], 5);
  // A timeout crosses a gate too.
  r = validate("--command 'sleep 5' --timeout-s 0.2 --fail-below noc_density=0", path("slow"));
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("0 failed and 5 timeout of 5 pairs"), std::string::npos) << r.err;
  // Per base frame, timeouts are counted apart from failures (docs/validate-your-warp.md).
  const nlohmann::json slow = nlohmann::json::parse(test::readText(path("slow/results.json")));
  ASSERT_EQ(slow["sequences"].size(), 2u);
  EXPECT_EQ(slow["sequences"][0]["timeout"], 3);
  EXPECT_EQ(slow["sequences"][0]["failed"], 0);
  EXPECT_EQ(slow["sequences"][1]["timeout"], 2);
  EXPECT_TRUE(slow["sequences"][0]["all_mean_px_max"].is_null());
}

TEST_F(CliValidateAdaptersTest, AGateWithNoJudgedPairIsNotAPass) {
  const fs::path empty = dir_ / "empty";
  fs::create_directories(empty);
  RunResult r = validate("--candidate '" + empty.string() + "' --fail-above noc_mean_px=0.5",
                         path("o"));
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("no pair was judged (5 of 5 missing): a gate needs at least one ok pair"),
            std::string::npos)
      << r.err;
  // Missing pairs beside judged ones stay --require-all's business.
  const fs::path some = dir_ / "some";
  writeDepthWarpFiles(some);
  fs::remove(some / "000000-000001.flo");
  r = validate("--candidate '" + some.string() + "' --fail-above noc_mean_px=0.5", path("o2"));
  EXPECT_EQ(r.exitCode, 0) << r.err;
  r = validate("--candidate '" + some.string() + "' --fail-above noc_mean_px=0.5 --require-all",
               path("o3"));
  EXPECT_EQ(r.exitCode, 1) << r.err;
}

}  // namespace
}  // namespace warpcheck
