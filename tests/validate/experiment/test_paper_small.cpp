// End-to-end case tests/cases/paper-small (see its README for the tolerance): a reduced paper
// run whose table3.csv matches a committed reference, plus the physics of its rows.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

namespace {

constexpr double kAbsTol = 1e-6;        ///< px; see tests/cases/paper-small/README.md
constexpr double kRelTol = 1e-4;        ///< libm differences between machines
constexpr double kFloatNoisePx = 1e-4;  ///< float evaluation of exactly linear DOFs

using Table = std::map<std::string, std::map<std::string, std::string>>;

Table readTable(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) header.push_back(cell);
  Table t;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<std::string> cells;
    for (std::string cell; std::getline(ls, cell, ',');) cells.push_back(cell);
    cells.resize(header.size());
    for (size_t i = 0; i < header.size(); ++i) t[cells[0]][header[i]] = cells[i];
  }
  return t;
}

double value(const Table& t, const std::string& row, const std::string& column) {
  return std::stod(t.at(row).at(column));
}

class PaperSmall : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One output folder per process: ctest runs these tests as parallel processes.
    out_ = new std::string(::testing::TempDir() + "paper-small-out-" + std::to_string(::getpid()));
    std::filesystem::remove_all(*out_);
    const std::string cmd = std::string(WARPCHECK_EXE) +
                            " paper --experiment " WARPCHECK_SOURCE_DIR
                            "/tests/cases/paper-small/experiment.json --out " +
                            *out_ + " > " + *out_ + ".log 2>&1";
    status_ = std::system(cmd.c_str());
  }
  static void TearDownTestSuite() { delete out_; }
  static std::string* out_;
  static int status_;
};
std::string* PaperSmall::out_ = nullptr;
int PaperSmall::status_ = -1;

TEST_F(PaperSmall, RunSucceedsAndWritesEveryOutput) {
  ASSERT_EQ(status_, 0);
  for (const char* f : {"table3.csv", "results.json", "frames.csv", "report/index.html",
                        "sequences/Tz/worst_frame.exr"}) {
    EXPECT_TRUE(std::filesystem::exists(*out_ + "/" + f)) << f;
  }
}

TEST_F(PaperSmall, NoProgressLineOnAPipe) {
  ASSERT_EQ(status_, 0);
  std::ifstream log(*out_ + ".log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("wrote "), std::string::npos);
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_EQ(text.find("ETA"), std::string::npos);
}

TEST(ProgressOnATerminal, PaperShowsItemsRateAndEta) {
  // util-linux `script` runs the command on a pseudo-terminal: stderr is then a TTY.
  const std::string out = ::testing::TempDir() + "paper-small-tty-" + std::to_string(::getpid());
  const std::string log = out + ".log";
  const std::string cmd = "script -qec \"" + std::string(WARPCHECK_EXE) +
                          " paper --no-report --frames 12 --experiment " WARPCHECK_SOURCE_DIR
                          "/tests/cases/paper-small/experiment.json --out " +
                          out + "\" " + log + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("ETA"), std::string::npos) << text;
  EXPECT_NE(text.find("/84"), std::string::npos) << text;  // 7 sequences x 12 frames
  EXPECT_NE(text.find('\r'), std::string::npos);
}

TEST(RunCommand, BadPathFileExitsTwoAndLeavesNoOutput) {
  // The experiment itself is valid; its path file is not: the error is found before any work
  // and the output directory is never created.
  const std::string dir = ::testing::TempDir() + "run-bad-path-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/path.json") << "{\"fps\": 30, \"frames\": 0}";
  std::ofstream(dir + "/exp.json") << "{\"scene\": \"" WARPCHECK_SOURCE_DIR
                                      "/scenes/hills.json\", \"sequences\": [{\"path\": "
                                      "\"path.json\"}]}";
  const std::string out = dir + "/out";
  const std::string cmd = std::string(WARPCHECK_EXE) + " run " + dir + "/exp.json --out " + out +
                          " > " + dir + "/log.txt 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream log(dir + "/log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("path.json"), std::string::npos) << text;
  EXPECT_NE(text.find("/frames"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(PaperSmall, Table3MatchesReferenceWithinTolerance) {
  ASSERT_EQ(status_, 0);
  const Table ours = readTable(*out_ + "/table3.csv");
  const Table ref = readTable(WARPCHECK_SOURCE_DIR "/tests/cases/paper-small/reference/table3.csv");
  ASSERT_EQ(ours.size(), 7u);
  ASSERT_EQ(ours.size(), ref.size());
  for (const auto& [motion, row] : ref) {
    ASSERT_TRUE(ours.count(motion)) << motion;
    for (const char* c :
         {"refresh_avg", "max_mse_px", "small_rotation_px", "linearization_px", "gain_ops_model"}) {
      const double r = value(ref, motion, c), o = value(ours, motion, c);
      EXPECT_NEAR(o, r, kAbsTol + kRelTol * std::abs(r)) << motion << " " << c;
    }
    for (const char* c : {"paper_refresh", "paper_max_mse_px", "paper_gain"}) {
      EXPECT_EQ(ours.at(motion).at(c), row.at(c)) << motion << " " << c;
    }
    EXPECT_GT(value(ours, motion, "gain_measured"), 0.0);
  }
}

TEST_F(PaperSmall, FramesCsvCarriesMaskCountsAndWhereTheMaxIs) {
  ASSERT_EQ(status_, 0);
  std::ifstream in(*out_ + "/frames.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) header.push_back(cell);
  const auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return size_t(it - header.begin());
  };
  // Contract prefix (docs/design.md §5).
  ASSERT_GE(header.size(), 4u);
  EXPECT_EQ(header[0], "sequence");
  EXPECT_EQ(header[3], "refreshed");
  EXPECT_EQ(header[4], "small_rotation_all_mean_px");
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) c.push_back(cell);
    c.resize(header.size());
    long long sum = 0;
    for (const char* k :
         {"count_visible", "count_occluded", "count_out_of_frame", "count_behind", "count_sky"}) {
      sum += std::stoll(c[col(k)]);
    }
    EXPECT_EQ(sum, 80 * 60) << line;
    const int i = std::stoi(c[col("total_all_max_i")]), j = std::stoi(c[col("total_all_max_j")]);
    EXPECT_TRUE(i >= -1 && i < 80 && j >= -1 && j < 60) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 7 * 60);
}

TEST_F(PaperSmall, RowsShowThePapersPhysics) {
  ASSERT_EQ(status_, 0);
  const Table t = readTable(*out_ + "/table3.csv");
  EXPECT_LT(value(t, "Tx", "linearization_px"), kFloatNoisePx);
  EXPECT_LT(value(t, "Ty", "linearization_px"), kFloatNoisePx);
  for (const char* other : {"Tx", "Ty", "Rx", "Ry", "Rz"}) {
    EXPECT_GT(value(t, "Tz", "linearization_px"), value(t, other, "linearization_px")) << other;
  }
  EXPECT_GT(value(t, "Rz", "small_rotation_px"), 10 * value(t, "Rz", "linearization_px"));
  EXPECT_NEAR(value(t, "Rz", "max_mse_px"), value(t, "Rz", "small_rotation_px"),
              0.01 * value(t, "Rz", "max_mse_px"));
}

}  // namespace

TEST(PaperProfile, PrintsAndWritesAPhaseBreakdown) {
  const std::string out = ::testing::TempDir() + "paper-small-profile-" + std::to_string(::getpid());
  std::filesystem::remove_all(out);
  const std::string log = out + ".log";
  const std::string cmd = std::string(WARPCHECK_EXE) +
                          " paper --no-report --profile --frames 8 --experiment " WARPCHECK_SOURCE_DIR
                          "/tests/cases/paper-small/experiment.json --out " +
                          out + " > " + log + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* phase : {"scene_build", "base_render", "ground_truth", "occlusion", "metrics",
                            "image_render", "timing_passes", "write_results", "wall"}) {
    EXPECT_NE(text.find(phase), std::string::npos) << phase << "\n" << text;
  }
  std::ifstream results(out + "/results.json");
  const std::string json((std::istreambuf_iterator<char>(results)),
                         std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"profile\""), std::string::npos);
  EXPECT_NE(json.find("\"unaccounted_seconds\""), std::string::npos);
  EXPECT_NE(json.find("\"phase\": \"occlusion\""), std::string::npos);
}

TEST_F(PaperSmall, NoProfileWithoutTheFlag) {
  ASSERT_EQ(status_, 0);
  std::ifstream results(*out_ + "/results.json");
  const std::string json((std::istreambuf_iterator<char>(results)),
                         std::istreambuf_iterator<char>());
  EXPECT_EQ(json.find("\"profile\""), std::string::npos);
}
