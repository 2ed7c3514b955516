// `warpcheck sweep` and `warpcheck report DIR` end to end on the tests' tiny sweep
// (tests/sweep/data, 64x48, 6 frames): merge, shards, resume, refusals, the report.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <warpcheck/validate/report/sweep_report.h>
#include <warpcheck/validate/sweep/sweep_file.h>
#include <warpcheck/validate/sweep/sweep_runner.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cli_runner.h"
#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(WARPCHECK_SOURCE_DIR) + "/tests/sweep/data";
const std::string kSweep = kData + "/tiny_sweep.json";

/// sweep.csv without its timing columns (the last kSweepTimingColumns of every row).
std::string withoutTiming(const std::string& csv) {
  std::string out;
  for (const auto& row : parseCsv(csv)) {
    for (size_t i = 0; i + kSweepTimingColumns < row.size(); ++i) out += row[i] + "|";
    out += "\n";
  }
  return out;
}

class CliSweepTest : public test::ScratchDirTest {
 protected:
  CliSweepTest() : ScratchDirTest("cli_sweep") {}
  test::RunResult run(const std::string& args) { return test::runWarpcheck(args, dir_, 300); }
};

TEST_F(CliSweepTest, UnshardedRunMergesEveryJobInGridOrder) {
  const auto r = run("sweep '" + kSweep + "' --out '" + path("a") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const SweepSpec spec = loadSweep(kSweep);
  const auto rows = parseCsv(test::readText(dir_ / "a/sweep.csv"));
  ASSERT_EQ(rows.size(), spec.jobs.size() + 1);
  EXPECT_EQ(rows[0], sweepCsvHeader());
  for (size_t j = 0; j < spec.jobs.size(); ++j) {
    EXPECT_EQ(rows[j + 1][0], spec.jobs[j].id);
    EXPECT_EQ(rows[j + 1][1], spec.jobs[j].axisText[0]);
    EXPECT_EQ(rows[j + 1][11], "ok") << rows[j + 1][12];
    // Every job directory holds its frames (6 frames + header) and its summary.
    const std::string frames = test::readText(dir_ / "a/jobs" / spec.jobs[j].id / "frames.csv");
    EXPECT_EQ(std::count(frames.begin(), frames.end(), '\n'), 7);
  }
  // Tz and Rz alone have no linearization error / no small-rotation error (docs/design.md §3)
  // at interval 2 (one warped frame per base, p0 = p there): the parts are what they should be.
  const size_t maxSr = 17, maxLin = 18;
  EXPECT_EQ(rows[0][maxSr], "max_small_rotation_px");
  EXPECT_EQ(std::stod(rows[1][maxLin]), 0.0);           // Tz 1x N=2
  EXPECT_GT(std::stod(rows[2][maxLin]), 1e-4);          // Tz 1x N=3: linearization error
  EXPECT_LT(std::stod(rows[6][maxLin]), 1e-6);          // Rz 1x N=3: none
  EXPECT_GT(std::stod(rows[6][maxSr]), 1e-4);           // Rz: all small-rotation
  // Doubling the speed of Rz quadruples its (second-order) small-rotation error, roughly.
  EXPECT_NEAR(std::stod(rows[8][maxSr]) / std::stod(rows[6][maxSr]), 4.0, 0.2);
  EXPECT_TRUE(fs::exists(dir_ / "a/report/sweep.html"));
}

TEST_F(CliSweepTest, LinearizationAxisReachesTheEngine) {
  // Tz at constant velocity, interval 3 (frames 1 and 2 warped): with p0 at the interval's end
  // the linearization error is largest at frame 1; at its start, at frame 2. Both are non-zero
  // and differ from each other, and the jobs have different ids.
  const std::string sweep = write("lin.json", R"({"name": "lin", "frames": 6,
    "scene": ")" + kData + R"(/tiny_scene.json", "paths": {"Tz": ")" + kData + R"(/tiny_tz.json"},
    "axes": {"dof": ["Tz"], "refresh": [3], "linearization": ["start", "end"]}})");
  const auto r = run("sweep '" + sweep + "' --out '" + path("lin") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto rows = parseCsv(test::readText(dir_ / "lin/sweep.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][4], "start");
  EXPECT_EQ(rows[2][4], "end");
  EXPECT_NE(rows[1][0], rows[2][0]);
  const size_t maxLin = 18;
  const double start = std::stod(rows[1][maxLin]), end = std::stod(rows[2][maxLin]);
  EXPECT_GT(start, 1e-4);
  EXPECT_GT(end, 1e-4);
  EXPECT_NE(start, end);
}

TEST_F(CliSweepTest, ShardsInAnyOrderMergeToTheSameCsv) {
  ASSERT_EQ(run("sweep '" + kSweep + "' --out '" + path("whole") + "'").exitCode, 0);
  for (const char* shard : {"3/3", "1/3"}) {
    const auto r = run("sweep '" + kSweep + "' --out '" + path("parts") + "' --shard " + shard);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("not complete yet"), std::string::npos) << r.out;
  }
  EXPECT_FALSE(fs::exists(dir_ / "parts/sweep.csv"));
  // The merge refuses while a shard is missing, naming how many jobs.
  const auto early = run("report '" + path("parts") + "'");
  EXPECT_EQ(early.exitCode, 2);
  EXPECT_NE(early.err.find("3 of 9 jobs are not complete"), std::string::npos) << early.err;
  // The last shard leaves every job complete: it merges.
  const auto last = run("sweep '" + kSweep + "' --out '" + path("parts") + "' --shard 2/3");
  ASSERT_EQ(last.exitCode, 0) << last.err;
  const std::string merged = test::readText(dir_ / "parts/sweep.csv");
  EXPECT_EQ(withoutTiming(merged), withoutTiming(test::readText(dir_ / "whole/sweep.csv")));
  // `report DIR` merges the same bytes again.
  ASSERT_EQ(run("report '" + path("parts") + "'").exitCode, 0);
  EXPECT_EQ(test::readText(dir_ / "parts/sweep.csv"), merged);
}

TEST_F(CliSweepTest, ResumeSkipsCompleteJobsAndSlurmVariablesPickTheShard) {
  const std::string out = path("r");
  const auto slurm = test::runWarpcheck(
      "sweep '" + kSweep + "' --out '" + out + "'", dir_, 300);
  ASSERT_EQ(slurm.exitCode, 0);
  const auto again = run("sweep '" + kSweep + "' --out '" + out + "' --resume");
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_NE(again.out.find("ran 0 jobs, skipped 9 complete"), std::string::npos) << again.out;
  // SLURM_ARRAY_TASK_ID - MIN + 1 of COUNT: task 7 of 5..8 is shard 3/4 (jobs 2 and 6).
  const std::string env =
      "env SLURM_ARRAY_TASK_ID=7 SLURM_ARRAY_TASK_MIN=5 SLURM_ARRAY_TASK_COUNT=4 ";
  const std::string cmd = env + "'" + std::string(WARPCHECK_EXE) + "' sweep '" + kSweep +
                          "' --list > '" + path("list.txt") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const SweepSpec spec = loadSweep(kSweep);
  EXPECT_EQ(test::readText(dir_ / "list.txt"), sweepJobListing(spec, Shard{3, 4}));
}

TEST_F(CliSweepTest, ADirectoryOfAnotherSweepIsRefusedNamingBoth) {
  ASSERT_EQ(run("sweep '" + kData + "/tiny_sweep_other.json' --out '" + path("d") + "'").exitCode,
            0);
  const auto r = run("sweep '" + kSweep + "' --out '" + path("d") + "'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("tiny_sweep.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tiny_sweep_other.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("different sweep file"), std::string::npos) << r.err;
  fs::create_directories(dir_ / "plain");
  test::writeText(dir_ / "plain/notes.txt", "mine");
  ASSERT_TRUE(fs::exists(dir_ / "plain/notes.txt"));
  const auto plain = run("sweep '" + kSweep + "' --out '" + path("plain") + "'");
  EXPECT_EQ(plain.exitCode, 2);
  EXPECT_NE(plain.err.find("not a sweep directory"), std::string::npos) << plain.err;
}

TEST_F(CliSweepTest, BadSweepFileExitsTwoWithFileAndPath) {
  const std::string bad = write("bad.json", R"({"axes": {"dof": ["Tz"], "refresh": [4], "speed": ["x"]}})");
  const auto r = run("sweep '" + bad + "' --out '" + path("o") + "'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/axes/speed/0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
  EXPECT_EQ(run("sweep '" + kSweep + "' --shard 5/4 --list").exitCode, 2);
  // Issue 25 item 15: an empty --shard is a bad shard, not the whole sweep.
  const auto empty = run("sweep '" + kSweep + "' --shard '' --list");
  EXPECT_EQ(empty.exitCode, 2) << empty.out;
  EXPECT_NE(empty.err.find("--shard: \"\" is not a shard i/N"), std::string::npos) << empty.err;
  EXPECT_EQ(empty.out, "");
}

TEST_F(CliSweepTest, AFailedJobIsAResultListedWithItsError) {
  const auto r = run("sweep '" + kData + "/failing_sweep.json' --out '" + path("f") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("ran 2 jobs, skipped 0 complete, 1 failed"), std::string::npos) << r.out;
  const auto rows = parseCsv(test::readText(dir_ / "f/sweep.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][11], "ok");
  EXPECT_EQ(rows[2][11], "failed");
  // The message names the job's scene file where it stays, the key and the heightmap.
  EXPECT_NE(rows[2][12].find("jobs/" + rows[2][0] + "/scene.json"), std::string::npos) << rows[2][12];
  EXPECT_NE(rows[2][12].find("not_an_image.png"), std::string::npos) << rows[2][12];
  EXPECT_EQ(rows[2][12].find(".wc-stage"), std::string::npos) << rows[2][12];
  const std::string html = test::readText(dir_ / "f/report/sweep.html");
  EXPECT_NE(html.find("<tr class=\"failed\"><td>" + rows[2][0] + "</td>"), std::string::npos);
}

TEST_F(CliSweepTest, ParallelJobsGiveTheSameResults) {
  ASSERT_EQ(run("sweep '" + kSweep + "' --out '" + path("one") + "'").exitCode, 0);
  ASSERT_EQ(run("sweep '" + kSweep + "' --out '" + path("two") + "' --jobs 2").exitCode, 0);
  EXPECT_EQ(withoutTiming(test::readText(dir_ / "two/sweep.csv")),
            withoutTiming(test::readText(dir_ / "one/sweep.csv")));
}

TEST_F(CliSweepTest, ReportHasThePlannerFirstAndTheContour) {
  ASSERT_EQ(run("sweep '" + kSweep + "' --out '" + path("rep") + "'").exitCode, 0);
  const std::string html = test::readText(dir_ / "rep/report/sweep.html");
  const size_t planner = html.find("id=\"planner\""), perDof = html.find("id=\"per-dof\"");
  ASSERT_NE(planner, std::string::npos);
  EXPECT_LT(planner, perDof);
  // Threshold 0.005 px: Tz 1x passes at N = 3 (0.0015 px), Tz 2x only at N = 2 (N = 3: 0.0066),
  // Rz 1x at N = 2 (N = 3: 0.0056), Rz 2x at neither.
  const auto rows = parseCsv(test::readText(dir_ / "rep/sweep.csv"));
  const auto longest = [&](const std::string& dof, const std::string& speed) {
    int best = 0;
    for (size_t i = 1; i < rows.size(); ++i)
      if (rows[i][1] == dof && rows[i][2] == speed && rows[i][3].find(':') == std::string::npos &&
          std::stod(rows[i][16]) <= 0.005)
        best = std::max(best, std::stoi(rows[i][3]));
    return best;
  };
  for (const auto& [dof, speed] : std::vector<std::pair<std::string, std::string>>{
           {"Tz", "1x"}, {"Tz", "2x"}, {"Rz", "1x"}, {"Rz", "2x"}}) {
    const std::string attr = fmt::format("data-dof=\"{}\" data-speed=\"{}\" data-longest=\"{}\"",
                                         dof, speed, longest(dof, speed));
    EXPECT_NE(html.find(attr), std::string::npos) << attr;
  }
  EXPECT_EQ(longest("Rz", "2x"), 0);
  EXPECT_NE(html.find("class=\"threshold-contour\""), std::string::npos);
  EXPECT_NE(html.find("No job failed."), std::string::npos);
  // Well-formed markup, like the run report (an XML parser reads it).
  const std::string parse = "python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' '" +
                            path("rep/report/sweep.html") + "'";
  EXPECT_EQ(std::system(parse.c_str()), 0);
}

TEST_F(CliSweepTest, ReportFitsThePageAt1300And1900Pixels) {
  // Issue 24 item 6: the per-DOF plots were clipped on the right (a 760 px plot in a 575 px
  // column) and the "Every job" table made the page scroll sideways.
  ASSERT_EQ(run("sweep '" + kSweep + "' --out '" + path("fit") + "'").exitCode, 0);
  const std::string page = path("fit/report/sweep.html");
  for (const int width : {1300, 1900}) {
    SCOPED_TRACE(width);
    // The screenshot: the page loads without console messages (exit 3: no chromium, a failure).
    const std::string shot = path(fmt::format("shot{}.png", width));
    const std::string check =
        fmt::format("sh '{}/tests/validate/report/chromium_check.sh' '{}' '{}' {},1000",
                    WARPCHECK_SOURCE_DIR, page, shot, width);
    EXPECT_EQ(std::system(check.c_str()), 0) << check;
    EXPECT_TRUE(fs::exists(shot));
    // The layout: no sideways scrolling of the document, every plot inside the window.
    const std::string out = path(fmt::format("layout{}.txt", width));
    const std::string measure = fmt::format("sh '{}/tests/validate/report/chromium_layout.sh' '{}' "
                                            "{} >'{}'",
                                            WARPCHECK_SOURCE_DIR, page, width, out);
    ASSERT_EQ(std::system(measure.c_str()), 0) << measure;
    const std::string line = test::readText(out);
    int viewport = 0, document = 0, svgs = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "viewport=%d document=%d svgs=%d", &viewport, &document,
                          &svgs),
              3)
        << line;
    EXPECT_EQ(viewport, width) << line;
    EXPECT_LE(document, viewport) << line;
    EXPECT_GE(svgs, 6) << line;  // two DOFs: two line plots and a heatmap each
    EXPECT_NE(line.find("outside=\n"), std::string::npos) << line;
  }
}

}  // namespace
}  // namespace warpcheck
