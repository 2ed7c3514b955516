// Experiment-file rules that keep a run inside --out (docs/input-checks.md): the output-name
// rule, unique sequence names, the resolution and threshold caps, and paths that must name a
// regular file.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/experiment/experiment.h>

namespace warpcheck {
namespace {

const std::string kFile = WARPCHECK_SOURCE_DIR "/scenes/experiments/in-memory.json";

nlohmann::json withSequences(const nlohmann::json& sequences) {
  return {{"scene", "../hills.json"}, {"sequences", sequences}};
}

InputError errorOf(const nlohmann::json& j) {
  try {
    parseExperiment(j, kFile);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted " << j.dump();
  return InputError("", "", "");
}

TEST(OutputName, AllowsOnlyPortableNamesThatStayInTheDirectory) {
  for (const char* good : {"Tx", "full-flyby_2", "a.b", "...", ".hidden", "0"}) {
    EXPECT_FALSE(outputNameProblem(good)) << good;
  }
  for (const char* bad : {"", ".", "..", "../../evil", "a/b", "a,b\"c\nd", "sp ace", "é", "a\\b"}) {
    EXPECT_TRUE(outputNameProblem(bad)) << bad;
  }
  EXPECT_FALSE(outputNameProblem(std::string(kMaxOutputNameChars, 'a')));
  EXPECT_TRUE(outputNameProblem(std::string(kMaxOutputNameChars + 1, 'a')));
}

TEST(Experiment, SequenceNamesFollowTheRuleAndAreUnique) {
  const InputError evil =
      errorOf(withSequences({{{"path", "../paths/tz.json"}, {"name", "../../evil"}}}));
  EXPECT_EQ(evil.file(), kFile);
  EXPECT_EQ(evil.where(), "/sequences/0/name");
  EXPECT_EQ(errorOf(withSequences({{{"path", "../paths/tz.json"}, {"name", ".."}}})).where(),
            "/sequences/0/name");
  const InputError twice = errorOf(withSequences(
      {{{"path", "../paths/tz.json"}}, {{"path", "../paths/tx.json"}, {"name", "tz"}}}));
  EXPECT_EQ(twice.where(), "/sequences/1/name");
  EXPECT_NE(twice.whatPart().find("also the name of /sequences/0"), std::string::npos);
  // Default names (the path's stem) are checked too.
  EXPECT_EQ(errorOf(withSequences({{{"path", "../paths/tz.json"}}, {{"path", "../paths/tz.json"}}}))
                .where(),
            "/sequences/1/name");
}

TEST(Experiment, ResolutionAndThresholdCapsNameFileAndPath) {
  nlohmann::json big = withSequences({{{"path", "../paths/tz.json"}}});
  big["resolution"] = {16384, 16384};
  const InputError e = errorOf(big);
  EXPECT_EQ(e.file(), kFile);
  EXPECT_EQ(e.where(), "/resolution");
  nlohmann::json threshold =
      withSequences({{{"path", "../paths/tz.json"},
                      {"refresh", {{"policy", "closed"}, {"threshold_px", 1e308}}}}});
  const InputError t = errorOf(threshold);
  EXPECT_EQ(t.where(), "/sequences/0/refresh/threshold_px");
  EXPECT_EQ(t.whatPart(), "1e+308 is outside (0, 10000]");
}

TEST(Experiment, LinearizationRuleIsOneOfThreeNamedValues) {
  const nlohmann::json seq = {{"path", "../paths/tz.json"}, {"linearization", "end"}};
  EXPECT_EQ(parseExperiment(withSequences(nlohmann::json::array({seq})), kFile).sequences[0].linearization,
            LinearizationRule::kEnd);
  nlohmann::json plain = seq;
  plain.erase("linearization");
  EXPECT_EQ(parseExperiment(withSequences(nlohmann::json::array({plain})), kFile).sequences[0].linearization,
            LinearizationRule::kHalf);
  nlohmann::json bad = seq;
  bad["linearization"] = "middle";
  const InputError e = errorOf(withSequences(nlohmann::json::array({bad})));
  EXPECT_NE(std::string(e.what()).find("/sequences/0/linearization"), std::string::npos)
      << e.what();
  EXPECT_NE(std::string(e.what()).find("middle"), std::string::npos) << e.what();
}

TEST(Experiment, PathThatIsADirectoryIsSaidToBeOne) {
  const InputError e = errorOf(withSequences({{{"path", "../paths"}}}));
  EXPECT_EQ(e.where(), "/sequences/0/path");
  EXPECT_NE(e.whatPart().find("is a directory"), std::string::npos) << e.whatPart();
}

}  // namespace
}  // namespace warpcheck
