// End-to-end regression cases for hostile inputs (issue 11, input side; docs/input-checks.md):
// each case runs the `warpcheck` binary on one broken or extreme input and must exit with
// code 2, print one `warpcheck: error:` line holding the expected substring, and leave the
// output directory exactly as it was (nothing created, nothing half-written).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "test_files.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

/// Guards against a hang (a FIFO, /dev/zero): far above the ~1 s each rejected case takes.
constexpr const char* kTimeout = "timeout 120";

const std::string kSource = WARPCHECK_SOURCE_DIR;

const char* kCamera = R"({"width": 32, "height": 24, "hfov_deg": 60, "position_m": [500, 500, 300],
  "heading_deg": 0, "pitch_deg": -10, "roll_deg": 0})";

/// A camera path over scenes/flat.json with the given extra top-level text and ego velocity.
std::string pathJson(const std::string& fps, const std::string& frames, const std::string& ego) {
  return R"({"fps": )" + fps + R"(, "frames": )" + frames +
         R"(, "camera": {"width": 32, "height": 24, "hfov_deg": 60},
  "start": {"position_m": [500, 500, 300], "pitch_deg": -10}, "ego_velocity": {)" +
         ego + "}}";
}

/// An experiment on scenes/flat.json with the given sequences array and extra keys.
std::string experimentJson(const std::string& sequences, const std::string& extra = "") {
  return R"({"scene": ")" + kSource + R"(/scenes/flat.json", "sequences": )" + sequences + extra +
         "}";
}

std::string sequence(const std::string& keys) {
  return R"({"path": ")" + kSource + R"(/scenes/paths/tx.json")" + keys + "}";
}

struct Outcome {
  int exitCode = -1;
  std::string err;
};

class CliHostileInputsTest : public test::ScratchDirTest {
 protected:
  CliHostileInputsTest() : ScratchDirTest("test_cli_hostile") {}

  Outcome run(const std::string& args) const {
    const std::string cmd = std::string(kTimeout) + " '" + WARPCHECK_EXE + "' " + args +
                            " >/dev/null 2>'" + path("stderr.txt") + "'";
    const int status = std::system(cmd.c_str());
    Outcome o;
    o.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.err = test::readText(path("stderr.txt"));
    fs::remove(path("stderr.txt"));
    return o;
  }

  /// Every entry below `dir` (recursively, hidden ones included); empty if it does not exist.
  static std::set<std::string> listing(const std::string& dir) {
    std::set<std::string> names;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return names;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      names.insert(fs::relative(e.path(), dir).string());
    }
    return names;
  }

  std::string q(const std::string& name) const { return "'" + path(name) + "'"; }
};

struct HostileCase {
  const char* name;
  std::string args;     ///< arguments after `warpcheck`
  const char* message;  ///< a substring of the one error line
  std::string outDir;   ///< the directory that must be left as it was
};

TEST_F(CliHostileInputsTest, EachExitsTwoWithItsMessageAndLeavesTheOutputAlone) {
  const std::string scene = kSource + "/scenes/flat.json";
  const std::string camera = write("camera.json", kCamera);
  const std::string deep(100000, '[');
  write("deep.json", deep);
  ASSERT_EQ(::mkfifo(path("fifo.json").c_str(), 0600), 0);
  fs::create_directories(path("a_directory.json"));
  {
    std::ofstream(path("huge.json")) << "";
    fs::resize_file(path("huge.json"), (std::uintmax_t(64) << 20) + 1);  // sparse
  }
  write("dup_scene.json", R"({"name": "a", "name": "b", "terrain": {}})");
  write("zero_heightmap.json",
        R"({"terrain": {"type": "heightmap", "file": "/dev/zero", "cell_m": 4}})");
  write("tiny_focal.json", R"({"width": 32, "height": 24, "focal_px": 1e-20,
    "position_m": [500, 500, 300]})");
  write("far_camera.json", R"({"width": 32, "height": 24, "hfov_deg": 60,
    "position_m": [2e18, 500, 300]})");
  write("huge_coordinate.json", R"({"width": 32, "height": 24, "hfov_deg": 60,
    "position_m": [1e308, 500, 300]})");
  write("far_pose.json", R"({"width": 32, "height": 24, "hfov_deg": 60, "world_from_camera":
    [[1, 0, 0, 1e200], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]})");
  write("flies_away.json", pathJson("1e-20", "3", R"("tz_m_s": 1000)"));
  write("deep_path.json", deep);
  write("evil.json", experimentJson("[" + sequence(R"(, "name": "../../evil")") + "]"));
  write("dotdot.json", experimentJson("[" + sequence(R"(, "name": "..")") + "]"));
  write("twice.json", experimentJson("[" + sequence(R"(, "name": "A")") + ", " +
                                     sequence(R"(, "name": "A")") + "]"));
  write("big_resolution.json",
        experimentJson("[" + sequence("") + "]", R"(, "resolution": [16384, 16384])"));
  write("threshold.json", experimentJson("[" + sequence(R"(, "refresh": {"policy": "closed",
    "threshold_px": 1e308})") + "]"));
  write("path_is_dir.json",
        R"({"scene": ")" + scene + R"(", "sequences": [{"path": "a_directory.json"}]})");
  write("not_a_dir", "a regular file");
  fs::create_directories(path("deep_results"));
  write("deep_results/results.json", deep);
  fs::create_directories(path("future_results"));
  write("future_results/results.json",
        R"({"format": "warpcheck-results", "version": 2, "sequences": []})");
  fs::create_directories(path("dup_results"));
  write("dup_results/results.json",
        R"({"format": "warpcheck-results", "version": 1, "version": 1, "sequences": []})");

  const std::string out = path("out");
  const auto render = [&](const std::string& sceneFile, const std::string& cameraFile) {
    return "render '" + sceneFile + "' --camera '" + cameraFile + "' --out '" + out + "/f.exr'";
  };
  const auto runExperiment = [&](const std::string& file) {
    return "run " + q(file) + " --out '" + out + "'";
  };
  const std::vector<HostileCase> cases = {
      // 1. nesting depth
      {"deep scene", render(path("deep.json"), camera), "nested deeper than 256 levels", out},
      {"deep camera", render(scene, path("deep.json")), "nested deeper than 256 levels", out},
      {"deep camera path",
       "dataset '" + scene + "' " + q("deep_path.json") + " --out '" + out + "'",
       "nested deeper than 256 levels", out},
      {"deep experiment", runExperiment("deep.json"), "nested deeper than 256 levels", out},
      {"deep results.json", "report " + q("deep_results"), "nested deeper than 256 levels",
       path("deep_results")},
      // 2. geometric bounds
      {"focal_px 1e-20", render(scene, path("tiny_focal.json")), "/focal_px: 1e-20 px", out},
      {"camera at 2e18", render(scene, path("far_camera.json")), "above the cap of 1e+07 m", out},
      {"pose translation 1e200", render(scene, path("far_pose.json")),
       "/world_from_camera: position [1e+200", out},
      {"path flies to 1e23",
       "dataset '" + scene + "' " + q("flies_away.json") + " --out '" + out + "'",
       "leaves the bounds at frame 1", out},
      // 3. special and oversized files
      {"scene is a FIFO", render(path("fifo.json"), camera), "is a FIFO", out},
      {"camera is /dev/zero", render(scene, "/dev/zero"), "/dev/zero: is a character device", out},
      {"heightmap is /dev/zero", render(path("zero_heightmap.json"), camera),
       "/terrain/file: heightmap \"/dev/zero\": is a character device", out},
      {"scene above 64 MiB", render(path("huge.json"), camera), "above the cap of 67108864", out},
      // 6. sequence names
      {"name ../../evil", runExperiment("evil.json"), "/sequences/0/name: \"../../evil\" has a",
       out},
      {"name ..", runExperiment("dotdot.json"), "/sequences/0/name: \"..\" is not allowed", out},
      {"duplicate names", runExperiment("twice.json"), "/sequences/1/name: \"A\" is also", out},
      // 11. the resolution cap with file and JSON path
      {"resolution 16384x16384", runExperiment("big_resolution.json"),
       "big_resolution.json: /resolution: 16384x16384", out},
      // 12. messages that name the real problem
      {"1e308 coordinate", render(scene, path("huge_coordinate.json")), "|x| = 1e+308 is above",
       out},
      {"threshold_px 1e308", runExperiment("threshold.json"), "1e+308 is outside (0, 10000]", out},
      {"--out is a regular file",
       "run '" + kSource + "/tests/cases/paper-small/experiment.json' --out " + q("not_a_dir"),
       "not_a_dir: --out: exists and is not a directory", out},
      {"experiment path is a directory", runExperiment("path_is_dir.json"),
       "/sequences/0/path: \"a_directory.json\" is a directory", out},
      {"scene is a directory", render(path("a_directory.json"), camera),
       "a_directory.json: is a directory, expected a file", out},
      {"unknown subcommand", "frobnicate",
       "unknown subcommand 'frobnicate' (expected one of: render", out},
      {"--frames -5", "run " + q("evil.json") + " --frames -5 --out '" + out + "'",
       "must be an integer >= 0", out},
      // 13. silent acceptance
      {"duplicate key", render(path("dup_scene.json"), camera), "/name: duplicate key \"name\"",
       out},
      {"duplicate key in results.json", "report " + q("dup_results"), "duplicate key \"version\"",
       path("dup_results")},
      {"future results version", "report " + q("future_results"),
       "/version: 2 is not supported; this warpcheck reads version 1", path("future_results")},
  };
  for (const HostileCase& c : cases) {
    SCOPED_TRACE(c.name);
    fs::create_directories(out);
    const std::set<std::string> before = listing(c.outDir);
    const Outcome o = run(c.args);
    EXPECT_EQ(o.exitCode, 2) << o.err;
    // One line, in the documented format, holding the expected text.
    EXPECT_EQ(o.err.rfind("warpcheck: error: ", 0), 0u) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_NE(o.err.find(c.message), std::string::npos) << o.err;
    EXPECT_LT(o.err.size(), 400u) << o.err;  // no 309-digit DBL_MAX, no dumped values
    EXPECT_EQ(listing(c.outDir), before) << c.outDir;
    fs::remove_all(out);
  }
}

}  // namespace
}  // namespace warpcheck
