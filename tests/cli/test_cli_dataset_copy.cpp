// What a new user meets with a dataset (issue 24 item 4, item 3, frictions): `warpcheck
// dataset` copies the scene and every file it references into DATASET/scene/ and records that
// path, so a dataset moved elsewhere (its sources gone) validates in every form from any
// directory; results.json's per-base records hold what docs/validate-your-warp.md promises; a
// dataset the user cannot write is exit 2 asking for --out before any work.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeightmapScene =
    R"({"name": "hm", "terrain": {"type": "heightmap", "file": "maps/hm.png", "cell_m": 4,
        "height_offset_m": 10, "height_scale_m": 0.001}})";
constexpr const char* kPath = R"({
  "name": "over-hm", "fps": 30, "frames": 6,
  "camera": {"width": 32, "height": 24, "hfov_deg": 60},
  "start": {"position_m": [64, 64], "altitude_agl_m": 60, "heading_deg": 30,
            "pitch_deg": -50, "roll_deg": 0},
  "ego_velocity": {"tz_kmh": 40, "ry_deg_s": 10}
})";

class CliDatasetCopyTest : public test::ScratchDirTest {
 protected:
  CliDatasetCopyTest() : ScratchDirTest("test_cli_dataset_copy") {}

  /// `warpcheck dataset scene.json path.json --out ds` run in dir_/src with a heightmap in
  /// src/maps/, as a user would type it (relative paths).
  void makeDataset() {
    const fs::path src = dir_ / "src";
    fs::create_directories(src / "maps");
    std::vector<uint16_t> heights(33 * 33);
    for (int r = 0; r < 33; ++r)
      for (int c = 0; c < 33; ++c) heights[size_t(r) * 33 + c] = uint16_t(20000 + 300 * (c + r));
    writeImage16((src / "maps/hm.png").string(), 33, 33, 1, heights.data());
    test::writeText(src / "scene.json", kHeightmapScene);
    test::writeText(src / "path.json", kPath);
    const test::RunResult r = test::runWarpcheck(
        "dataset scene.json path.json --out ds --refresh 3 --models gt,di", dir_, 300, src);
    ASSERT_EQ(r.exitCode, 0) << r.err;
  }
};

TEST_F(CliDatasetCopyTest, AMovedDatasetValidatesInEveryFormFromAnotherDirectory) {
  makeDataset();
  const fs::path ds = dir_ / "src/ds";
  const nlohmann::json index = nlohmann::json::parse(test::readText(ds / "dataset.json"));
  EXPECT_EQ(index["scene"]["file"], "scene/scene.json");
  // The copy references its own heightmap, byte for byte the original.
  const nlohmann::json copy = nlohmann::json::parse(test::readText(ds / "scene/scene.json"));
  EXPECT_EQ(copy["terrain"]["file"], "hm.png");
  EXPECT_EQ(test::readText(ds / "scene/hm.png"), test::readText(dir_ / "src/maps/hm.png"));
  EXPECT_EQ(copy["terrain"]["cell_m"], 4);

  // Moved elsewhere, the sources gone.
  fs::create_directories(dir_ / "elsewhere");
  fs::rename(ds, dir_ / "elsewhere/moved");
  fs::remove_all(dir_ / "src");
  const fs::path cwd = dir_ / "cwd";
  fs::create_directories(cwd);
  const std::string moved = (dir_ / "elsewhere/moved").string();
  const DatasetIndex moved_index = readDatasetIndex(moved);
  const fs::path targets = dir_ / "targets";
  fs::create_directories(targets);
  for (const DatasetPair& p : moved_index.pairs) {
    fs::copy_file(moved_index.pathOf(moved_index.frames[size_t(p.target)].image),
                  targets / fmt::format("{:06d}-{:06d}.exr", p.base, p.target));
  }
  const std::vector<std::string> forms = {
      "--images '" + targets.string() + "'",
      "--model di",
      "--candidate '" + moved + "/flow' --exr-model di",
      // The target frame itself as the program's warped image (frame numbers zero-padded).
      "--command \"sh -c 'cp {dataset}/frames/\\$(printf %06d {target}).exr {out}'\" "
      "--out-kind image",
  };
  for (size_t k = 0; k < forms.size(); ++k) {
    SCOPED_TRACE(forms[k]);
    const std::string out = (dir_ / fmt::format("out{}", k)).string();
    const test::RunResult r = test::runWarpcheck(
        fmt::format("validate ../elsewhere/moved {} --out '{}' --require-all", forms[k], out), dir_,
        300, cwd);
    EXPECT_EQ(r.exitCode, 0) << r.err;
  }
}

TEST_F(CliDatasetCopyTest, PerBaseRecordsHoldTheDocumentedFields) {
  makeDataset();
  const std::string ds = (dir_ / "src/ds").string();
  const test::RunResult r =
      test::runWarpcheck("validate '" + ds + "' --model di --out '" + path("o") + "'", dir_);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("o") + "/results.json"));
  ASSERT_EQ(j["sequences"].size(), 2u);  // bases 0 and 3
  for (const auto& seq : j["sequences"]) {
    double maxAll = -1, maxNoc = -1;
    int pairs = 0;
    for (const auto& p : j["pairs"]) {
      if (p["base"] != seq["base"]) continue;
      ++pairs;
      maxAll = std::max(maxAll, p["candidate"]["all_mean_px"].get<double>());
      maxNoc = std::max(maxNoc, p["candidate"]["noc_mean_px"].get<double>());
    }
    EXPECT_EQ(seq["pairs"], pairs);
    EXPECT_EQ(seq["ok"], pairs);
    EXPECT_EQ(seq["missing"], 0);
    EXPECT_EQ(seq["failed"], 0);
    EXPECT_EQ(seq["timeout"], 0);
    EXPECT_EQ(seq["stat"], "noc_mean_px");
    EXPECT_EQ(seq["worst"].get<double>(), maxNoc);
    EXPECT_EQ(seq["all_mean_px_max"].get<double>(), maxAll);
  }
}

TEST_F(CliDatasetCopyTest, ADatasetTheUserCannotWriteAsksForOutBeforeAnyWork) {
  if (std::system("command -v setpriv >/dev/null 2>&1") != 0) GTEST_SKIP() << "no setpriv";
  makeDataset();
  const std::string ds = (dir_ / "src/ds").string();
  fs::permissions(dir_, fs::perms::others_read | fs::perms::others_exec,
                  fs::perm_options::add);  // others may enter and read
  // As an unprivileged user (root writes anywhere), for whom the dataset is read-only.
  const auto run = [&](const std::string& args) {
    const std::string cmd = fmt::format(
        "setpriv --reuid=65534 --regid=65534 --clear-groups '{}' validate '{}' --model di {} "
        ">'{}' 2>'{}'",
        WARPCHECK_EXE, ds, args, path("stdout"), path("stderr"));
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  fs::permissions(dir_ / "src", fs::perms::others_write, fs::perm_options::remove);
  EXPECT_EQ(run(""), 2);
  const std::string err = test::readText(path("stderr"));
  EXPECT_NE(err.find(ds + ": --out:"), std::string::npos) << err;
  EXPECT_NE(err.find("is not writable"), std::string::npos) << err;
  EXPECT_NE(err.find("give --out DIR"), std::string::npos) << err;
  EXPECT_EQ(test::readText(path("stdout")), "");  // no work started, no progress
  EXPECT_FALSE(fs::exists(ds + "/validation"));
  const fs::path writable = dir_ / "mine";
  fs::create_directories(writable);
  fs::permissions(writable, fs::perms::all, fs::perm_options::add);
  EXPECT_EQ(run("--out '" + (writable / "o").string() + "'"), 0) << test::readText(path("stderr"));
}

}  // namespace
}  // namespace warpcheck
