// Sweep files, job expansion, ids and shards (validate/sweep/, docs/sweeps.md).
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/strict_json.h>
#include <warpcheck/validate/sweep/sweep_file.h>
#include <warpcheck/validate/sweep/sweep_runner.h>
#include <warpcheck/validate/sweep/sweep_shard.h>

#include <map>
#include <set>

#include "test_files.h"

namespace warpcheck {
namespace {

using nlohmann::json;

class SweepFileTest : public test::ScratchDirTest {
 protected:
  SweepFileTest() : ScratchDirTest("sweep_file") {}
  SweepSpec parse(const std::string& text) { return loadSweep(write("s.json", text)); }
  /// The InputError a sweep text gives.
  InputError errorOf(const std::string& text) {
    try {
      parse(text);
    } catch (const InputError& e) {
      return e;
    }
    ADD_FAILURE() << "no InputError for " << text;
    return InputError("", "", "");
  }
};

TEST(Fnv1a64, KnownVectors) {
  // Reference values of the FNV-1a 64-bit test suite (Noll, "FNV hash" test vectors).
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
}

TEST(JobId, IsTheHashOfCanonicalConfigAndVersion) {
  const json config = {{"b", 1}, {"a", {2.5, "x"}}};
  // Keys sorted by nlohmann's dump: the canonical text is fixed.
  EXPECT_EQ(config.dump(), R"({"a":[2.5,"x"],"b":1})");
  EXPECT_EQ(jobId(config, "0.1.0"), fmt::format("{:016x}", fnv1a64(R"({"a":[2.5,"x"],"b":1})"
                                                                  "\nwarpcheck 0.1.0")));
  EXPECT_NE(jobId(config, "0.1.0"), jobId(config, "0.2.0"));
  EXPECT_EQ(jobId(config, "0.1.0").size(), 16u);
}

constexpr const char* kGrid = R"({"name": "g", "frames": 3,
  "axes": {"dof": ["Tz", "Ty"], "speed": [1, 2], "refresh": [2, 5, {"threshold_px": 0.25}],
           "resolution": [[64, 48]]}})";

TEST_F(SweepFileTest, FullGridInOrderLastAxisFastest) {
  const SweepSpec s = parse(kGrid);
  ASSERT_EQ(s.jobs.size(), 2u * 2u * 3u);
  const std::vector<std::string> expect0 = {"Tz", "1x", "2", "half", "64x48", "60", "30",
                                            "hills.json", "20240601", "90"};
  EXPECT_EQ(s.jobs[0].axisText, expect0);
  EXPECT_EQ(s.jobs[1].axisText[2], "5");
  EXPECT_EQ(s.jobs[2].axisText[2], "closed:0.25");
  EXPECT_EQ(s.jobs[3].axisText[1], "2x");
  EXPECT_EQ(s.jobs[6].axisText[0], "Ty");
  std::set<std::string> ids;
  for (const SweepJob& j : s.jobs) ids.insert(j.id);
  EXPECT_EQ(ids.size(), s.jobs.size());
}

TEST_F(SweepFileTest, AxesAreAppliedToTheResolvedFiles) {
  const SweepSpec s = parse(kGrid);
  const json& path = s.jobs[3].config["path"];  // Tz at 2x
  EXPECT_EQ(path["camera"]["width"], 64);
  EXPECT_EQ(path["camera"]["height"], 48);
  // scenes/paths/tz.json flies at 200 km/h; 2x doubles it.
  EXPECT_DOUBLE_EQ(path["ego_velocity"]["tz_kmh"].get<double>(), 400.0);
  EXPECT_EQ(s.jobs[0].config["refresh"]["policy"], "open");
  EXPECT_EQ(s.jobs[0].config["refresh"]["interval"], 2);
  EXPECT_EQ(s.jobs[2].config["refresh"]["policy"], "closed");
  EXPECT_DOUBLE_EQ(s.jobs[2].config["refresh"]["threshold_px"].get<double>(), 0.25);
  EXPECT_EQ(s.jobs[0].config["run"]["frame_limit"], 3);
}

TEST_F(SweepFileTest, AbsoluteSpeedKeepsTheDirectionAndOtherAxesChangeTheFiles) {
  const SweepSpec s = parse(R"({"axes": {"dof": ["Ty"], "speed": [{"kmh": 30}],
    "refresh": [4], "fps": [60], "hfov_deg": [90], "altitude_agl_m": [75], "scene_seed": [7]}})");
  ASSERT_EQ(s.jobs.size(), 1u);
  const json& path = s.jobs[0].config["path"];
  const double ty = path["ego_velocity"]["ty_kmh"].get<double>();
  EXPECT_DOUBLE_EQ(std::abs(ty), 30.0);
  EXPECT_EQ(path["fps"], 60.0);
  EXPECT_EQ(path["camera"]["hfov_deg"], 90.0);
  EXPECT_EQ(path["start"]["altitude_agl_m"], 75.0);
  EXPECT_EQ(s.jobs[0].config["scene"]["terrain"]["seed"], 7u);
  EXPECT_EQ(s.jobs[0].axisText[1], "30kmh");
}

// A scene with objects: the job's scene (written elsewhere) names the mesh files by paths
// that do not depend on where; a scene_seed on a scene without terrain is an error.
TEST_F(SweepFileTest, ObjectFilesAreResolvedAndSeedNeedsATerrain) {
  write("town.json", R"({"name": "t", "objects": [{"name": "a", "file": "assets/a.obj"},
    {"name": "b", "file": "/abs/b.glb"}]})");
  const SweepSpec s =
      parse(R"({"axes": {"dof": ["Tz"], "refresh": [4], "scene": ["town.json"]}})");
  ASSERT_EQ(s.jobs.size(), 1u);
  const json& objects = s.jobs[0].config["scene"]["objects"];
  EXPECT_EQ(objects[0]["file"], (dir_ / "assets/a.obj").lexically_normal().string());
  EXPECT_EQ(objects[1]["file"], "/abs/b.glb");
  const InputError e =
      errorOf(R"({"axes": {"dof": ["Tz"], "refresh": [4], "scene": ["town.json"],
                        "scene_seed": [3]}})");
  EXPECT_NE(std::string(e.what()).find("has none"), std::string::npos) << e.what();
}

TEST_F(SweepFileTest, TheSameJobInTwoSweepsHasTheSameId) {
  const SweepSpec a = parse(kGrid);
  const SweepSpec b = loadSweep(write("other.json", R"({"name": "other", "frames": 3,
    "axes": {"refresh": [5], "dof": ["Ty", "Tz"], "resolution": [[64, 48]], "speed": [2]},
    "description": "another file, another order"})"));
  std::map<std::string, std::string> idOf;
  for (const SweepJob& j : a.jobs) idOf[fmt::format("{}", fmt::join(j.axisText, ","))] = j.id;
  ASSERT_EQ(b.jobs.size(), 2u);
  for (const SweepJob& j : b.jobs) {
    EXPECT_EQ(idOf.at(fmt::format("{}", fmt::join(j.axisText, ","))), j.id);
  }
  // And a parse of the same file is stable.
  EXPECT_EQ(parse(kGrid).jobs[5].id, a.jobs[5].id);
}

TEST_F(SweepFileTest, ExtraCombinationsFollowTheGrid) {
  const SweepSpec s = parse(R"({"axes": {"dof": ["Tz"], "refresh": [4], "resolution": [[64, 48]]},
    "extra": [{"dof": "Rz", "speed": 3}]})");
  ASSERT_EQ(s.jobs.size(), 2u);
  EXPECT_EQ(s.jobs[1].axisText[0], "Rz");
  EXPECT_EQ(s.jobs[1].axisText[1], "3x");
  EXPECT_EQ(s.jobs[1].axisText[2], "4");  // the grid's first refresh value
  EXPECT_EQ(s.jobs[1].where, "/extra/0");
}

// Issue 25 item 15: the job cap applies to the grid and its extras together (a grid at the
// cap plus one extra was accepted: 100 001 jobs, 850 MB), checked before any job is made.
TEST_F(SweepFileTest, TheJobCapCountsTheExtrasToo) {
  std::string refresh, hfov;
  for (int i = 1; i <= 1000; ++i) refresh += (i > 1 ? ", " : "") + std::to_string(i);
  for (int i = 1; i <= 100; ++i) hfov += (i > 1 ? ", " : "") + std::to_string(i);
  const std::string text = R"({"axes": {"dof": ["Tz"], "refresh": [)" + refresh +
                           R"(], "hfov_deg": [)" + hfov + R"(]}, "extra": [{"dof": "Rz"}]})";
  try {
    parse(text);
    FAIL() << "a grid at the cap plus one extra was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/extra: 1 extra combinations with the grid's 100000 "
                                         "jobs make 100001, above the cap of 100000 jobs"),
              std::string::npos)
        << e.what();
  }
}

struct BadSweep {
  const char* text;
  const char* where;
  const char* says;
};

TEST_F(SweepFileTest, BadInputNamesTheFileThePathAndTheRule) {
  const BadSweep cases[] = {
      {R"({"axes": {"dof": ["Tz"], "refresh": [4]}, "colour": 1})", "/colour", "unknown"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "bogus": [1]}})", "/axes/bogus", "unknown"},
      {R"({"axes": {"dof": ["Tq"], "refresh": [4]}})", "/axes/dof/0", "\"Tq\" is not a DOF"},
      {R"({"axes": {"refresh": [4]}})", "/axes/dof", "required"},
      {R"({"axes": {"dof": [], "refresh": [4]}})", "/axes/dof", "list of 1 to"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "speed": ["fast"]}})", "/axes/speed/0",
       "multiplier"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "speed": [-1]}})", "/axes/speed/0", "(0, 1000]"},
      {R"({"axes": {"dof": ["Rx"], "refresh": [4], "speed": [{"kmh": 10}]}})", "/axes/speed/0",
       "km/h applies to Tx, Ty, Tz only"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [2.5]}})", "/axes/refresh/0", "integer"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [0]}})", "/axes/refresh/0", "[1, 100000]"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "hfov_deg": [200]}})", "/axes/hfov_deg/0",
       "200"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "fps": [true]}})", "/axes/fps/0", "number"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "resolution": [[64]]}})", "/axes/resolution/0",
       ""},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "linearization": ["middle"]}})",
       "/axes/linearization/0", "half"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "scene": ["nowhere.json"]}})",
       "/axes/scene/0", "does not exist"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4, 4]}})", "/axes", "is the same job as job 0"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4]}, "extra": [{"dof": "Tz", "sped": 1}]})",
       "/extra/0/sped", "unknown"},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4]}, "threshold_px": 0})", "/threshold_px", ""},
      {R"({"axes": {"dof": ["Tz"], "refresh": [4], "speed": [100]}})", "/axes",
       "does not load"},  // 20000 km/h is above the camera path's cap
  };
  for (const BadSweep& c : cases) {
    const InputError e = errorOf(c.text);
    EXPECT_EQ(e.file(), path("s.json")) << c.text;
    EXPECT_EQ(e.where(), c.where) << c.text << "\n" << e.what();
    EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << c.text << "\n" << e.what();
  }
}

TEST_F(SweepFileTest, DeepJsonIsRefusedBeforeParsing) {
  std::string deep = R"({"axes": {"dof": ["Tz"], "refresh": [4]}, "extra": )";
  for (int i = 0; i < kMaxJsonDepth + 10; ++i) deep += "[";
  for (int i = 0; i < kMaxJsonDepth + 10; ++i) deep += "]";
  deep += "}";
  const InputError e = errorOf(deep);
  EXPECT_EQ(e.file(), path("s.json"));
  EXPECT_NE(std::string(e.what()).find("deep"), std::string::npos) << e.what();
}

TEST_F(SweepFileTest, ListingHasOneLinePerJobOfTheShard) {
  const SweepSpec s = parse(kGrid);
  const std::string all = sweepJobListing(s, Shard{});
  EXPECT_EQ(std::count(all.begin(), all.end(), '\n'), 12);
  EXPECT_EQ(all.rfind(s.jobs[0].id + " dof=Tz speed=1x refresh=2 ", 0), 0u) << all;
  // Shard 2/5 of 12 jobs: grid indices 1, 6 and 11, each line as in the full listing.
  const std::string second = sweepJobListing(s, Shard{2, 5});
  std::vector<std::string> lines;
  for (size_t at = 0, nl; (nl = all.find('\n', at)) != std::string::npos; at = nl + 1)
    lines.push_back(all.substr(at, nl - at + 1));
  EXPECT_EQ(second, lines[1] + lines[6] + lines[11]);
  EXPECT_EQ(lines[6].rfind(s.jobs[6].id, 0), 0u);
}

TEST(SweepShard, ShardsAreDisjointAndCoverTheSweep) {
  for (size_t jobs = 0; jobs <= 23; ++jobs) {
    for (int n = 1; n <= 9; ++n) {
      std::vector<int> owner(jobs, 0);
      for (int i = 1; i <= n; ++i) {
        for (const size_t j : shardJobs(jobs, Shard{i, n})) {
          ASSERT_LT(j, jobs);
          EXPECT_EQ(owner[j], 0) << "job " << j << " in two shards of " << n;
          owner[j] = i;
          EXPECT_EQ(int(j % size_t(n)) + 1, i);  // round robin
        }
      }
      for (size_t j = 0; j < jobs; ++j) EXPECT_NE(owner[j], 0) << "job " << j << " of " << n;
    }
  }
}

TEST(SweepShard, ParsesIOverN) {
  EXPECT_EQ(parseShard("3/4").index, 3);
  EXPECT_EQ(parseShard("3/4").count, 4);
  for (const char* bad : {"0/4", "5/4", "1/0", "a/b", "3", "3/4x", "-1/4", " 1/4", ""}) {
    EXPECT_THROW(parseShard(bad), InputError) << bad;
  }
}

TEST(SweepShard, SlurmArrayVariablesGiveTheShard) {
  std::map<std::string, std::string> vars;
  const EnvLookup env = [&vars](const char* name) -> std::optional<std::string> {
    const auto it = vars.find(name);
    if (it == vars.end()) return std::nullopt;
    return it->second;
  };
  EXPECT_FALSE(shardFromSlurm(env));
  vars = {{"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_MIN", "3"},
          {"SLURM_ARRAY_TASK_COUNT", "4"}};
  const auto s = shardFromSlurm(env);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 3);
  EXPECT_EQ(s->count, 4);
  vars["SLURM_ARRAY_TASK_ID"] = "0";  // an array 0-3 started at MIN=3: not contiguous from MIN
  EXPECT_THROW(shardFromSlurm(env), InputError);
  vars["SLURM_ARRAY_TASK_ID"] = "x";
  EXPECT_THROW(shardFromSlurm(env), InputError);
  // Issue 25 item 15: a partial set is an error naming the missing variable, not ignored.
  vars["SLURM_ARRAY_TASK_ID"] = "2";
  vars.erase("SLURM_ARRAY_TASK_MIN");
  try {
    shardFromSlurm(env);
    ADD_FAILURE() << "ID and COUNT without MIN were ignored";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("SLURM_ARRAY_TASK_MIN: is not set"), std::string::npos)
        << e.what();
  }
  vars.clear();
  EXPECT_FALSE(shardFromSlurm(env));
}

}  // namespace
}  // namespace warpcheck
