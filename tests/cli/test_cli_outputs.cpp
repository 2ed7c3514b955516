// End-to-end tests of the output side (docs/design.md §5, §8; issue 11 items 4, 5, 8-11): a
// candidate run reports through `report`; a kill -9 at any moment of `run`, `dataset` or
// `report` leaves the previous complete output, the new complete one or none — never a mix —
// and a rerun gives what an uninterrupted run gives; bad inputs exit 2 and leave nothing.
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_runner.h"
#include "test_files.h"

extern char** environ;

namespace warpcheck {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kW = 32, kH = 24;
/// Kill points per command: spread evenly over an uninterrupted run's duration (and past it).
constexpr int kKillPoints = 8;

using test::RunResult;

/// A relative file name → its bytes, for every regular file under `dir`, with the lines of
/// CSV/JSON/HTML/Markdown files reduced by `normalise` (timings vary between runs).
using Tree = std::map<std::string, std::string>;

/// Drops what varies between runs: per-frame timing columns of frames.csv and every line of
/// the text files that mentions a time, a date or a measured gain.
std::string withoutTimings(const std::string& name, const std::string& text) {
  if (name.ends_with(".exr") || name.ends_with(".png")) return text;
  std::istringstream in(text);
  std::string out, line;
  while (std::getline(in, line)) {
    if (name.ends_with("frames.csv")) {
      // The five timing columns are the last before the two density columns.
      std::vector<std::string> cells(1);
      for (char c : line) {
        if (c == ',') {
          cells.emplace_back();
        } else {
          cells.back().push_back(c);
        }
      }
      if (cells.size() > 7) cells.erase(cells.end() - 7, cells.end() - 2);
      for (const std::string& c : cells) out += c + ",";
      out += "\n";
      continue;
    }
    out += line + "\n";
  }
  return out;
}

Tree readTree(const fs::path& dir, bool contents) {
  Tree t;
  if (!fs::exists(dir)) return t;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() && !e.is_directory()) continue;
    const std::string name = fs::relative(e.path(), dir).string();
    std::string bytes;
    // Only byte-deterministic files are compared by content; the rest by presence.
    if (contents && e.is_regular_file() &&
        (name.ends_with("frames.csv") || name.ends_with(".exr") || name == "dataset.json")) {
      bytes = withoutTimings(name, test::readText(e.path()));
    }
    t[name + (e.is_directory() ? "/" : "")] = bytes;
  }
  return t;
}

class CliOutputsTest : public test::ScratchDirTest {
 protected:
  CliOutputsTest() : ScratchDirTest("test_cli_outputs") {}

  void SetUp() override {
    ScratchDirTest::SetUp();
    // An 8-frame Tz path at 32x24: a run takes a few seconds.
    const std::string tz = test::readText(WARPCHECK_SOURCE_DIR "/scenes/paths/tz.json");
    nlohmann::json path = nlohmann::json::parse(tz);
    path["frames"] = 8;
    path["camera"] = {{"width", kW}, {"height", kH}, {"hfov_deg", 60}};
    write("path.json", path.dump());
    fs::create_directories(dir_ / "cand");
    writeExperiment("exp.json", "cand");
  }

  void writeExperiment(const std::string& name, const std::string& candidate) const {
    nlohmann::json exp = {{"scene", WARPCHECK_SOURCE_DIR "/scenes/hills.json"},
                          {"timing_repeats", 1},
                          {"sequences",
                           {{{"name", "Tz"},
                             {"path", "path.json"},
                             {"refresh", {{"policy", "open"}, {"interval", 4}}}}}}};
    if (!candidate.empty()) exp["sequences"][0]["candidate"] = candidate;
    write(name, exp.dump());
  }

  /// A candidate flow as numpy float32 H×W×2 (docs/design.md §5), (u, v) from `uv(i, j)`.
  template <class Fn>
  void writeCandidate(const std::string& name, Fn uv) const {
    std::string header =
        fmt::format("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}, 2), }}", kH, kW);
    header += std::string(63 - (10 + header.size()) % 64, ' ') + "\n";
    std::string bytes = "\x93NUMPY\x01";
    bytes += '\0';
    bytes += char(header.size() & 0xff);
    bytes += char(header.size() >> 8);
    bytes += header;
    for (int j = 0; j < kH; ++j)
      for (int i = 0; i < kW; ++i) {
        const auto [u, v] = uv(i, j);
        const float f[2] = {float(u), float(v)};
        bytes.append(reinterpret_cast<const char*>(f), sizeof f);
      }
    write("cand/" + name, bytes);
  }

  RunResult run(const std::string& args) const { return test::runWarpcheck(args, dir_, 300, dir_); }

  /// Starts `warpcheck args...` in the scratch directory, kills it with SIGKILL after `delay`
  /// (or lets it finish first), and returns whether it was killed.
  bool runAndKill(const std::vector<std::string>& args, std::chrono::microseconds delay) const {
    fs::current_path(dir_);
    const pid_t pid = test::spawnWarpcheck(args);
    EXPECT_GT(pid, 0);
    if (pid <= 0) return false;
    std::this_thread::sleep_for(delay);
    const bool killed = ::kill(pid, SIGKILL) == 0;
    int status = 0;
    ::waitpid(pid, &status, 0);
    return killed && WIFSIGNALED(status);
  }

  /// Kills `args` at kKillPoints moments over `duration`; after each kill, `out` must be one of
  /// `allowed` (by names and deterministic contents); then reruns and compares with `complete`.
  void killAtSeveralPoints(const std::vector<std::string>& args, const fs::path& out,
                           Clock::duration duration, const std::vector<Tree>& allowed,
                           const Tree& complete) const {
    int killed = 0;
    for (int k = 0; k <= kKillPoints; ++k) {
      const auto delay =
          std::chrono::duration_cast<std::chrono::microseconds>(duration * k / kKillPoints);
      killed += runAndKill(args, delay);
      const Tree now = readTree(out, true);
      bool matches = now.empty();
      for (const Tree& t : allowed) matches = matches || now == t;
      std::string names;
      for (const auto& [n, bytes] : now) names += n + " ";
      EXPECT_TRUE(matches) << "after a kill at " << delay.count() << " us: " << names;
    }
    EXPECT_GT(killed, 0);  // at least one kill hit a running process
    std::vector<std::string> argv;
    std::string cmd;
    for (const std::string& a : args) cmd += "'" + a + "' ";
    ASSERT_EQ(run(cmd).exitCode, 0);
    EXPECT_EQ(readTree(out, true), complete);
    // No side directory or temporary is left beside the output.
    for (const auto& e : fs::directory_iterator(out.parent_path())) {
      EXPECT_NE(e.path().filename().string().rfind(".wc-", 0), 0u) << e.path();
    }
  }
};

TEST_F(CliOutputsTest, CandidateRunAndReportSucceedWithPerFrameArraysLinedUp) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  // Frames 0 and 4 are refreshes; 3, 5 and 7 have no candidate file.
  writeCandidate("000000-000001.npy", [&](int, int) { return std::pair{nan, nan}; });
  writeCandidate("000000-000002.npy", [](int, int) { return std::pair{0.0, 0.0}; });
  writeCandidate("000004-000006.npy", [&](int, int j) {
    return j < kH / 2 ? std::pair{inf, 0.0} : std::pair{0.0, 0.0};
  });
  const RunResult r = run("run exp.json --out out --no-report");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  const nlohmann::json& s = j["sequences"][0];
  const nlohmann::json& pf = s["per_frame"];
  for (const auto& [name, array] : pf.items()) EXPECT_EQ(array.size(), 8u) << name;
  for (int f : {0, 3, 4, 5, 7}) {
    EXPECT_TRUE(pf["candidate_all_mean_px"][f].is_null()) << f;
    EXPECT_TRUE(pf["candidate_all_density"][f].is_null()) << f;
  }
  // All NaN: judged, no estimate — density 0, error unknown, and so is the max over frames.
  EXPECT_TRUE(pf["candidate_all_mean_px"][1].is_null());
  EXPECT_EQ(pf["candidate_all_density"][1], 0.0);
  EXPECT_TRUE(s["max_mean_px"]["candidate"].is_null());
  EXPECT_EQ(pf["candidate_all_density"][2], 1.0);
  EXPECT_GT(pf["candidate_all_mean_px"][2].get<double>(), 0.0);
  // +inf on the top half: those pixels are missing, not exact.
  const double d6 = pf["candidate_all_density"][6].get<double>();
  EXPECT_GT(d6, 0.0);
  EXPECT_LT(d6, 1.0);
  const std::string csv = test::readText(path("out/frames.csv"));
  EXPECT_NE(csv.find("candidate_all_density,candidate_noc_density\n"), std::string::npos);
  EXPECT_NE(csv.find(",0,0\nTz,2,"), std::string::npos);  // frame 1: density 0
  EXPECT_NE(csv.find(",,\nTz,4,"), std::string::npos);    // frame 3: not judged

  const RunResult rep = run("report out");
  EXPECT_EQ(rep.exitCode, 0) << rep.err;
  EXPECT_TRUE(fs::exists(path("out/report/index.html")));
}

TEST_F(CliOutputsTest, CandidateSymlinkLoopIsAnInputErrorNamingTheFile) {
  fs::create_symlink("000000-000001.exr", dir_ / "cand/000000-000001.exr");
  const RunResult r = run("run exp.json --out out");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("000000-000001.exr"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("filesystem error"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_NE(e.path().filename().string().rfind(".wc-", 0), 0u) << e.path();
  }
}

TEST_F(CliOutputsTest, TruncatedCandidatePngIsOneErrorLineWithoutLibpngsOwn) {
  // A valid 16-bit KITTI PNG cut in half: libpng would print its own "libpng error:" line.
  const std::string png = path("cand/000000-000001.png");
  {
    auto out = OIIO::ImageOutput::create(png);
    ASSERT_TRUE(out);
    const OIIO::ImageSpec spec(kW, kH, 3, OIIO::TypeDesc::UINT16);
    ASSERT_TRUE(out->open(png, spec));
    std::vector<uint16_t> pixels(size_t(3 * kW * kH), 32768);
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, pixels.data()));
    out->close();
  }
  const std::string bytes = test::readText(png);
  test::writeText(png, bytes.substr(0, bytes.size() / 2));
  const RunResult r = run("run exp.json --out out");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.err.rfind("warpcheck: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("000000-000001.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
}

TEST_F(CliOutputsTest, ReportOnATruncatedWorstFrameLeavesNoPartialReport) {
  writeExperiment("exp.json", "");
  ASSERT_EQ(run("run exp.json --out out --no-report").exitCode, 0);
  const std::string exr = path("out/sequences/Tz/worst_frame.exr");
  const std::string bytes = test::readText(exr);
  test::writeText(exr, bytes.substr(0, bytes.size() / 2));
  const RunResult r = run("report out");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("worst_frame.exr"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(path("out/report")));
  for (const auto& e : fs::directory_iterator(path("out"))) {
    EXPECT_NE(e.path().filename().string().rfind(".wc-", 0), 0u) << e.path();
  }
}

TEST_F(CliOutputsTest, RunOutputRefusesADirectoryOfOtherFiles) {
  writeExperiment("exp.json", "");
  fs::create_directories(path("mine"));
  write("mine/notes.txt", "keep");
  const RunResult r = run("run exp.json --out mine");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::readText(path("mine/notes.txt")), "keep");
}

TEST_F(CliOutputsTest, KillDuringRunLeavesOneCompleteRunAndARerunCompletesIt) {
  writeExperiment("exp.json", "");
  // The previous run (6 frames) and the complete new one (8 frames), uninterrupted.
  ASSERT_EQ(run("run exp.json --out out --frames 6").exitCode, 0);
  const Tree previous = readTree(path("out"), true);
  const auto start = Clock::now();
  ASSERT_EQ(run("run exp.json --out reference").exitCode, 0);
  const auto duration = Clock::now() - start;
  const Tree complete = readTree(path("reference"), true);
  ASSERT_NE(previous, complete);
  killAtSeveralPoints({"run", "exp.json", "--out", "out"}, path("out"), duration,
                      {previous, complete}, complete);
}

TEST_F(CliOutputsTest, KillDuringDatasetLeavesOneCompleteDatasetAndARerunCompletesIt) {
  const std::string scene = WARPCHECK_SOURCE_DIR "/scenes/hills.json";
  ASSERT_EQ(run("dataset '" + scene + "' path.json --out ds --refresh 2").exitCode, 0);
  const Tree previous = readTree(path("ds"), true);
  const auto start = Clock::now();
  ASSERT_EQ(run("dataset '" + scene + "' path.json --out reference --refresh 3").exitCode, 0);
  const auto duration = Clock::now() - start;
  const Tree complete = readTree(path("reference"), true);
  ASSERT_NE(previous, complete);
  killAtSeveralPoints({"dataset", scene, "path.json", "--out", "ds", "--refresh", "3"}, path("ds"),
                      duration, {previous, complete}, complete);
}

TEST_F(CliOutputsTest, KillDuringReportLeavesOneCompleteReportAndARerunCompletesIt) {
  writeExperiment("exp.json", "");
  ASSERT_EQ(run("run exp.json --out out --no-report").exitCode, 0);
  const auto start = Clock::now();
  ASSERT_EQ(run("report out").exitCode, 0);
  const auto duration = Clock::now() - start;
  const Tree complete = readTree(path("out/report"), true);
  ASSERT_FALSE(complete.empty());
  killAtSeveralPoints({"report", "out"}, path("out/report"), duration, {complete}, complete);
}

}  // namespace
}  // namespace warpcheck
