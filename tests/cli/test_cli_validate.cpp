// `warpcheck validate` (validate/warps/validation.h, validate/warps/warp.h, docs/design.md §5 "Validation",
// docs/validate-your-warp.md), end to end through the executable on a tiny dataset: closed forms
// first (the ground truth plus a constant offset in every flow format; warpcheck's own models
// equal the channels the dataset stores, bit for bit), then gates, broken candidates and the
// output directory's all-or-nothing rule.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/report/validation_writer.h>
#include <warpcheck/validate/warps/validation.h>
#include <warpcheck/validate/warps/warp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <regex>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "test_files.h"
#include "tiny_scene.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

/// Guards against a hung CLI: far above the second a tiny validation takes on a loaded machine.
/// A float flow plus 0.25 px, minus the float truth, in double: exact up to one float rounding
/// of the sum (|flow| < 64 px here, so ≤ 2^-18 px); the contract quoted to users is 1e-6 px.
constexpr double kOffsetTolPx = 1e-6;
/// KITTI stores round(64 u) / 64: the candidate's u and v are each off by ≤ 1/128 px (the truth
/// itself is not on the 1/64 grid), so by the triangle inequality each pixel's EPE is 0.25
/// within √2/128 px, and so are the mean and the max.
constexpr double kKittiTolPx = 1.4142135623730951 / 128.0 + 1e-6;
constexpr float kOffsetU = 0.25f;

using test::kTinyPathJson;
using test::kTinySceneJson;
/// The tiny path's 6 frames with refresh 3: pairs (0,1) (0,2) (0,3) (3,4) (3,5).
constexpr int kPairs = 5;

using test::RunResult;

/// pairs.csv as rows of column → cell.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  double number(size_t row, const std::string& column) const {
    return std::stod(rows.at(row).at(column));
  }
};

std::vector<std::string> splitLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream s(line);
  while (std::getline(s, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

Csv parseCsv(const std::string& text) {
  Csv csv;
  std::stringstream s(text);
  std::string line;
  std::getline(s, line);
  csv.header = splitLine(line);
  while (std::getline(s, line)) {
    const std::vector<std::string> cells = splitLine(line);
    EXPECT_EQ(cells.size(), csv.header.size()) << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < cells.size() && i < csv.header.size(); ++i)
      row[csv.header[i]] = cells[i];
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

bool sameBits(const FlowField& a, const FlowField& b) {
  if (a.width != b.width || a.height != b.height) return false;
  for (size_t n = 0; n < a.pixelCount(); ++n) {
    const bool u = std::bit_cast<uint32_t>(a.u[n]) == std::bit_cast<uint32_t>(b.u[n]) ||
                   (std::isnan(a.u[n]) && std::isnan(b.u[n]));
    const bool v = std::bit_cast<uint32_t>(a.v[n]) == std::bit_cast<uint32_t>(b.v[n]) ||
                   (std::isnan(a.v[n]) && std::isnan(b.v[n]));
    if (!u || !v) return false;
  }
  return true;
}

/// One dataset per test process (gtest_discover_tests runs each test in its own process).
class CliValidateTest : public test::ScratchDirTest {
 protected:
  CliValidateTest() : ScratchDirTest("test_cli_validate") {}

  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("warpcheck_test_cli_validate_ds_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    test::writeText(*root_ / "scene.json", kTinySceneJson);
    test::writeText(*root_ / "path.json", kTinyPathJson);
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

  RunResult run(const std::string& args) const { return test::runWarpcheck(args, dir_); }

  /// `validate DATASET <args> --out OUT`.
  RunResult validate(const std::string& args, const std::string& out) const {
    return run("validate '" + datasetDir() + "' " + args + " --out '" + out + "'");
  }

  /// Writes the ground truth plus (du, dv) for every pair into dir as `ext` files.
  static void writeOffsetCandidates(const fs::path& dir, const std::string& ext, float du,
                                    float dv) {
    fs::create_directories(dir);
    for (const DatasetPair& pair : index().pairs) {
      FlowField f = readFlowExr(datasetDir() + "/" + pair.flow).gt;
      f.mask.clear();
      for (size_t n = 0; n < f.pixelCount(); ++n) {
        f.u[n] += du;
        f.v[n] += dv;
      }
      writeFlowFile((dir / fmt::format("{:06d}-{:06d}{}", pair.base, pair.target, ext)).string(),
                    f);
    }
  }

  static fs::path* root_;
};

fs::path* CliValidateTest::root_ = nullptr;

TEST_F(CliValidateTest, PairsCsvHeaderIsTheContract) {
  std::vector<std::string> expected = {"base", "target", "offset", "status", "p_tx",
                                       "p_ty", "p_tz",   "p_rx",   "p_ry",   "p_rz"};
  for (const char* set : {"all", "noc"}) {
    for (const char* stat : {"mean_px", "rms_px", "max_px", "p50_px", "p95_px", "p99_px",
                             "over05_frac", "over1_frac", "over3_frac", "fl_frac", "aae_deg"}) {
      expected.push_back(fmt::format("candidate_{}_{}", set, stat));
    }
  }
  expected.push_back("candidate_all_density");
  expected.push_back("candidate_noc_density");
  EXPECT_EQ(validationCsvHeader(), expected);
}

TEST_F(CliValidateTest, TruthPlusQuarterPixelGivesQuarterPixelInEveryFormat) {
  for (const std::string ext : {".exr", ".flo", ".png", ".npy", ".pfm"}) {
    SCOPED_TRACE(ext);
    const fs::path cdir = dir_ / ("cand" + ext.substr(1));
    writeOffsetCandidates(cdir, ext, kOffsetU, 0.0f);
    const std::string out = path("out" + ext.substr(1));
    const RunResult r = validate("--candidate '" + cdir.string() + "'", out);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const Csv csv = parseCsv(test::readText(out + "/pairs.csv"));
    ASSERT_EQ(csv.rows.size(), size_t(kPairs));
    const double tol = ext == ".png" ? kKittiTolPx : kOffsetTolPx;
    for (size_t i = 0; i < csv.rows.size(); ++i) {
      EXPECT_EQ(csv.rows[i].at("status"), "ok");
      EXPECT_NEAR(csv.number(i, "candidate_all_mean_px"), 0.25, tol);
      EXPECT_NEAR(csv.number(i, "candidate_noc_mean_px"), 0.25, tol);
      EXPECT_NEAR(csv.number(i, "candidate_noc_max_px"), 0.25, ext == ".png" ? kKittiTolPx : 1e-5);
      EXPECT_EQ(csv.number(i, "candidate_all_over05_frac"), 0.0);
      // Every format keeps an estimate wherever the truth is finite (|flow| is far inside
      // KITTI's ±512 px range at 64×48).
      EXPECT_EQ(csv.number(i, "candidate_all_density"), 1.0);
      EXPECT_EQ(csv.number(i, "candidate_noc_density"), 1.0);
      EXPECT_EQ(csv.number(i, "offset"), csv.number(i, "target") - csv.number(i, "base"));
    }
  }
}

TEST_F(CliValidateTest, ModelsEqualTheStoredChannelsBitForBit) {
  const DatasetIndex ds = index();
  for (const char* model : kWarpModelNames) {
    SCOPED_TRACE(model);
    std::unique_ptr<Warp> warp = makeModelWarp(model);
    warp->prepare(ds);
    for (size_t i = 0; i < ds.pairs.size(); ++i) {
      const DatasetPair& pair = ds.pairs[i];
      const Frame base = readFrameExr(ds.pathOf(ds.frames[size_t(pair.base)].image));
      const WarpOutput got = warp->warp(pairWarpInput(ds, int(i), base));
      ASSERT_EQ(got.status, WarpStatus::kOk);
      EXPECT_TRUE(sameBits(got.flow, readFlowFile(ds.pathOf(pair.flow), model)))
          << pair.base << "-" << pair.target;
    }
  }
}

TEST_F(CliValidateTest, ModelDiEqualsTheStoredDiChannelAsCandidate) {
  // The stored flow.di channels written out as plain .exr candidates (flow.u/.v).
  const fs::path cdir = dir_ / "stored-di";
  fs::create_directories(cdir);
  for (const DatasetPair& pair : index().pairs) {
    writeFlowFile((cdir / fmt::format("{:06d}-{:06d}.exr", pair.base, pair.target)).string(),
                  readFlowFile(datasetDir() + "/" + pair.flow, "di"));
  }
  const RunResult model = validate("--model di", path("model"));
  ASSERT_EQ(model.exitCode, 0) << model.err;
  const RunResult files = validate("--candidate '" + cdir.string() + "'", path("files"));
  ASSERT_EQ(files.exitCode, 0) << files.err;
  const RunResult channel =
      validate("--candidate '" + datasetDir() + "/flow' --exr-model di", path("channel"));
  ASSERT_EQ(channel.exitCode, 0) << channel.err;
  const std::string csv = test::readText(path("model/pairs.csv"));
  EXPECT_EQ(csv, test::readText(path("files/pairs.csv")));
  EXPECT_EQ(csv, test::readText(path("channel/pairs.csv")));
  const Csv parsed = parseCsv(csv);
  ASSERT_EQ(parsed.rows.size(), size_t(kPairs));
  for (size_t i = 0; i < parsed.rows.size(); ++i) {
    EXPECT_EQ(parsed.rows[i].at("status"), "ok");
    EXPECT_GT(parsed.number(i, "candidate_all_mean_px"), 0.0);  // a real, non-zero error
  }
}

TEST_F(CliValidateTest, ResultsDoNotDependOnThreadsAndDefaultOutIsInTheDataset) {
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".flo", kOffsetU, -0.5f);
  const RunResult one = run("--threads 1 validate '" + datasetDir() + "' --candidate '" +
                            cdir.string() + "' --out '" + path("t1") + "'");
  ASSERT_EQ(one.exitCode, 0) << one.err;
  const RunResult dflt = run("validate '" + datasetDir() + "' --candidate '" + cdir.string() + "'");
  ASSERT_EQ(dflt.exitCode, 0) << dflt.err;
  const std::string out = datasetDir() + "/validation/cand";
  EXPECT_NE(dflt.out.find(out + "/pairs.csv"), std::string::npos) << dflt.out;
  EXPECT_EQ(test::readText(path("t1/pairs.csv")), test::readText(out + "/pairs.csv"));
  EXPECT_EQ(test::readText(path("t1/results.json")), test::readText(out + "/results.json"));
  const nlohmann::json j = nlohmann::json::parse(test::readText(out + "/results.json"));
  EXPECT_EQ(j.at("format"), kValidationFormat);
  EXPECT_EQ(j.at("summary").at("ok"), kPairs);
  EXPECT_EQ(j.at("pairs").size(), size_t(kPairs));
  EXPECT_NEAR(j.at("summary").at("stats").at("noc_mean_px").at("max").get<double>(),
              std::hypot(0.25, 0.5), kOffsetTolPx);
  // Only the two files: no staging or earlier directory left beside OUT.
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(datasetDir() + "/validation")) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u);
  fs::remove_all(datasetDir() + "/validation");
}

TEST_F(CliValidateTest, GatesExitOneWhenCrossedAndZeroOtherwise) {
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".npy", kOffsetU, 0.0f);
  const std::string c = "--candidate '" + cdir.string() + "' ";
  EXPECT_EQ(validate(c + "--fail-above noc_mean_px=0.3 --fail-below noc_density=0.99", path("a"))
                .exitCode,
            0);
  const RunResult above = validate(c + "--fail-above noc_mean_px=0.2", path("b"));
  EXPECT_EQ(above.exitCode, 1) << above.err;
  EXPECT_NE(above.err.find("noc_mean_px > 0.2 in 5 of 5"), std::string::npos) << above.err;
  EXPECT_NE(above.err.find("worst pair"), std::string::npos) << above.err;
  EXPECT_TRUE(fs::exists(path("b/pairs.csv")));  // a crossed gate still reports
  const RunResult below = validate(c + "--fail-below all_p95_px=0.3", path("c"));
  EXPECT_EQ(below.exitCode, 1) << below.err;
  const RunResult two =
      validate(c + "--fail-above all_max_px=1 --fail-above noc_p99_px=0.1", path("d"));
  EXPECT_EQ(two.exitCode, 1) << two.err;
  EXPECT_NE(two.err.find("noc_p99_px"), std::string::npos) << two.err;
  const RunResult both =
      validate(c + "--fail-above all_max_px=0.1 --fail-above noc_p99_px=0.1", path("e"));
  EXPECT_EQ(both.exitCode, 1) << both.err;
  EXPECT_NE(both.err.find(": all_max_px = "), std::string::npos) << both.err;
  EXPECT_NE(both.err.find("and 1 more crossed bound,"), std::string::npos) << both.err;
  EXPECT_EQ(std::count(both.err.begin(), both.err.end(), '\n'), 1);  // one line

  for (const char* bad : {"--fail-above noc_mean=0.5", "--fail-below density=1",
                          "--fail-above noc_mean_px=abc", "--fail-above noc_mean_px"}) {
    const RunResult r = validate(c + bad, path("bad"));
    EXPECT_EQ(r.exitCode, 2) << bad << ": " << r.err;
    EXPECT_FALSE(fs::exists(path("bad"))) << bad;
  }
  const RunResult unknown = validate(c + "--fail-above noc_mean=0.5", path("bad"));
  EXPECT_NE(unknown.err.find("noc_mean_px, noc_rms_px"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("noc_density"), std::string::npos) << unknown.err;
}

TEST_F(CliValidateTest, WrongSizeIsExitTwoNamingFileAndSizesAndLeavesNoOutput) {
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".flo", 0.0f, 0.0f);
  FlowField small;
  small.allocate(32, 24, WithMask::kNo);
  const std::string wrong = (cdir / "000003-000005.flo").string();
  writeFlowFile(wrong, small);
  const RunResult r = validate("--candidate '" + cdir.string() + "'", path("out"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find(wrong), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("32x24"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("64x48"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".out"), std::string::npos) << e.path();
  }
}

TEST_F(CliValidateTest, TwoFormatsForOnePairIsExitTwoNamingBoth) {
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".flo", 0.0f, 0.0f);
  writeOffsetCandidates(cdir, ".pfm", 0.0f, 0.0f);
  const RunResult r = validate("--candidate '" + cdir.string() + "'", path("out"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("000000-000001.flo"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("000000-000001.pfm"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
}

TEST_F(CliValidateTest, MissingTruncatedAndNanCandidatesAreReportedPerPair) {
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".npy", 0.0f, 0.0f);
  fs::remove(cdir / "000000-000002.npy");  // missing
  const std::string bytes = test::readText(cdir / "000003-000004.npy");
  test::writeText(cdir / "000003-000004.npy", bytes.substr(0, bytes.size() / 2));  // truncated
  FlowField nan;
  nan.allocate(64, 48, WithMask::kNo);  // NaN everywhere: no estimate at all
  writeFlowFile((cdir / "000003-000005.npy").string(), nan);

  const std::string c = "--candidate '" + cdir.string() + "'";
  const RunResult r = validate(c, path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Csv csv = parseCsv(test::readText(path("out/pairs.csv")));
  ASSERT_EQ(csv.rows.size(), size_t(kPairs));
  EXPECT_EQ(csv.rows[0].at("status"), "ok");
  EXPECT_EQ(csv.number(0, "candidate_noc_mean_px"), 0.0);
  EXPECT_EQ(csv.rows[1].at("status"), "missing");
  EXPECT_EQ(csv.rows[1].at("candidate_noc_mean_px"), "");
  EXPECT_EQ(csv.rows[3].at("status"), "failed");
  EXPECT_EQ(csv.rows[4].at("status"), "ok");
  EXPECT_EQ(csv.rows[4].at("candidate_noc_mean_px"), "nan");  // never 0
  EXPECT_EQ(csv.number(4, "candidate_noc_density"), 0.0);
  EXPECT_EQ(csv.number(4, "candidate_all_density"), 0.0);
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  EXPECT_EQ(j.at("summary").at("missing"), 1);
  EXPECT_EQ(j.at("summary").at("failed"), 1);
  EXPECT_NE(j.at("pairs").at(3).at("message").get<std::string>().find("000003-000004.npy"),
            std::string::npos);

  const RunResult all = validate(c + " --require-all", path("all"));
  EXPECT_EQ(all.exitCode, 1) << all.err;
  EXPECT_NE(all.err.find("1 missing, 1 failed"), std::string::npos) << all.err;
  // The NaN pair crosses any bound on its mean: a statistic that cannot be computed never passes.
  const RunResult gate = validate(c + " --fail-above noc_mean_px=100", path("gate"));
  EXPECT_EQ(gate.exitCode, 1) << gate.err;
  EXPECT_NE(gate.err.find("000003-000005: noc_mean_px = nan"), std::string::npos) << gate.err;
}

TEST_F(CliValidateTest, ABrokenDatasetIsExitTwoNamingTheFileAndLeavesNoOutput) {
  const fs::path copy = dir_ / "ds";
  fs::copy(datasetDir(), copy, fs::copy_options::recursive);
  const std::string lost = (copy / "flow" / "000003-000004.exr").string();
  fs::remove(lost);
  const RunResult r =
      run("validate '" + copy.string() + "' --model di --no-report --out '" + path("out") + "'");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("warpcheck: error: " + lost), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("out")));
  const RunResult ok =
      run("validate '" + datasetDir() + "' --model lf --no-report --out '" + path("lf") + "'");
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
  EXPECT_NE(ok.out.find("model-lf: 5 pairs: 5 ok, 0 missing, 0 failed"), std::string::npos)
      << ok.out;
}

TEST_F(CliValidateTest, UsageErrorsAreExitTwo) {
  EXPECT_EQ(run("validate '" + datasetDir() + "'").exitCode, 2);  // no warp
  EXPECT_EQ(run("validate '" + datasetDir() + "' --model di --candidate x").exitCode, 2);
  const RunResult model = run("validate '" + datasetDir() + "' --model sift");
  EXPECT_EQ(model.exitCode, 2);
  EXPECT_NE(model.err.find("di, di-incremental, lf, lf-incremental"), std::string::npos);
  EXPECT_EQ(run("validate '" + path("nowhere") + "' --model di").exitCode, 2);
  EXPECT_EQ(run("validate '" + datasetDir() + "' --model di --exr-model di").exitCode, 2);
}

TEST_F(CliValidateTest, ReportNamesTheWorstPairAndSummarisesEverySequence) {
  // Truth + 0.25 px everywhere except pair (3,5) at + 1 px, and pair (0,2) missing: the worst
  // pair, the per-sequence maxima and the not-judged table are known in closed form.
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".flo", kOffsetU, 0.0f);
  const fs::path worse = dir_ / "worse";
  writeOffsetCandidates(worse, ".flo", 1.0f, 0.0f);
  fs::copy_file(worse / "000003-000005.flo", cdir / "000003-000005.flo",
                fs::copy_options::overwrite_existing);
  fs::remove(cdir / "000000-000002.flo");
  const RunResult r = validate("--candidate '" + cdir.string() + "'", path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find(path("out") + "/report/index.html"), std::string::npos) << r.out;

  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  const nlohmann::json& seqs = j.at("sequences");
  ASSERT_EQ(seqs.size(), 2u);
  EXPECT_EQ(seqs[0].at("base"), 0);
  EXPECT_EQ(seqs[0].at("pairs"), 3);
  EXPECT_EQ(seqs[0].at("ok"), 2);
  EXPECT_EQ(seqs[0].at("missing"), 1);
  EXPECT_EQ(seqs[0].at("stat"), "noc_mean_px");
  EXPECT_NEAR(seqs[0].at("worst").get<double>(), 0.25, kOffsetTolPx);
  EXPECT_EQ(seqs[1].at("base"), 3);
  EXPECT_EQ(seqs[1].at("worst_target"), 5);
  EXPECT_NEAR(seqs[1].at("worst").get<double>(), 1.0, kOffsetTolPx);
  EXPECT_NEAR(seqs[1].at("mean").get<double>(), 0.625, kOffsetTolPx);

  const std::string html = test::readText(path("out/report/index.html"));
  EXPECT_NE(html.find("Pair 000003-000005 (offset 2) has the largest noc mean endpoint error"),
            std::string::npos);
  EXPECT_NE(html.find("<td>000000-000002</td><td>missing</td>"), std::string::npos);
  // Charts: the offset plot, and one per DOF that moves (the tiny path has Tz, Ωy, Ωz; the
  // poses' small cross terms move the others too, so only count what must be there).
  EXPECT_NE(html.find("Error against the frame offset"), std::string::npos);
  EXPECT_NE(html.find("Error against |Tz|"), std::string::npos);
  EXPECT_EQ(std::count(html.begin(), html.end(), '\n') > 10, true);
  for (const char* png : {"worst_error.png", "worst_flow_candidate.png", "worst_flow_truth.png",
                          "colour_wheel.png"}) {
    EXPECT_GT(fs::file_size(path("out/report/images/") + png), 100u) << png;
  }
  // Every pair's noc mean appears as a point of the |Tz| chart: 4 judged pairs.
  const size_t tz = html.find("Error against |Tz|");
  const size_t tzEnd = html.find("</svg>", tz);
  size_t points = 0;
  for (size_t at = html.find("class=\"pair-point\"", tz); at < tzEnd;
       at = html.find("class=\"pair-point\"", at + 1)) {
    ++points;
  }
  EXPECT_EQ(points, 4u);

  const RunResult bare = validate("--candidate '" + cdir.string() + "' --no-report", path("bare"));
  ASSERT_EQ(bare.exitCode, 0) << bare.err;
  EXPECT_FALSE(fs::exists(path("bare/report")));
  EXPECT_EQ(test::readText(path("bare/pairs.csv")), test::readText(path("out/pairs.csv")));
}

TEST_F(CliValidateTest, AnOutOfForeignFilesIsRefusedBeforeAnyPairIsJudged) {
  fs::create_directories(path("mine"));
  test::writeText(path("mine/notes.txt"), "keep me");
  const RunResult r = validate("--model di", path("mine"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::readText(path("mine/notes.txt")), "keep me");
  // A second validation into an OUT of a first one replaces it as a whole.
  ASSERT_EQ(validate("--model di", path("again")).exitCode, 0);
  ASSERT_EQ(validate("--model lf --no-report", path("again")).exitCode, 0);
  EXPECT_FALSE(fs::exists(path("again/report")));
  EXPECT_NE(test::readText(path("again/results.json")).find("\"model-lf\""), std::string::npos);
}

TEST_F(CliValidateTest, ModelDiAgreesBitForBitWithTheSmallRotationColumnsOfARun) {
  // `warpcheck run` on the dataset's scene and path, open loop every 3 frames like the
  // dataset: its small_rotation comparison (ground truth vs depth-image warp) of frame k warped
  // from base b is the pair (b, k) of `validate --model di`, cell for cell.
  test::writeText(*root_ / "exp.json", R"({"name": "agree", "scene": "scene.json",
    "occlusion": true, "image_metrics": false, "timing_repeats": 1,
    "search_longest_interval": false,
    "sequences": [{"name": "tiny", "path": "path.json",
                   "refresh": {"policy": "open", "interval": 3}}]})");
  const RunResult runResult =
      run("run '" + (*root_ / "exp.json").string() + "' --no-report --out '" + path("run") + "'");
  ASSERT_EQ(runResult.exitCode, 0) << runResult.err;
  ASSERT_EQ(validate("--model di --no-report", path("di")).exitCode, 0);
  const Csv frames = parseCsv(test::readText(path("run/frames.csv")));
  const Csv pairs = parseCsv(test::readText(path("di/pairs.csv")));
  int compared = 0;
  for (const auto& pair : pairs.rows) {
    for (const auto& frame : frames.rows) {
      if (frame.at("frame") != pair.at("target") || frame.at("base_frame") != pair.at("base"))
        continue;
      ++compared;
      for (std::string_view set : kSetNames) {
        for (std::string_view stat : kStatNames) {
          const std::string name = fmt::format("{}_{}", set, stat);
          EXPECT_EQ(frame.at("small_rotation_" + name), pair.at("candidate_" + name))
              << pair.at("base") << "-" << pair.at("target") << " " << name;
        }
      }
    }
  }
  // Pair (0, 3) is a refresh in the run (frame 3 is ray traced), so 4 of the 5 pairs compare.
  EXPECT_EQ(compared, 4);
}

TEST_F(CliValidateTest, OneWarpJudgesADatasetTwiceWithTheSameResult) {
  // prepare() runs at every validateDataset: the second scan must not see the first's files as
  // duplicates.
  const fs::path cdir = dir_ / "cand";
  writeOffsetCandidates(cdir, ".flo", kOffsetU, 0.0f);
  const std::unique_ptr<Warp> warp = makeCandidateDirWarp(cdir.string(), "");
  const ValidationResult first = validateDataset(index(), *warp);
  const ValidationResult second = validateDataset(index(), *warp);
  EXPECT_EQ(first.ok, kPairs);
  EXPECT_EQ(validationCsv(first), validationCsv(second));
}

TEST_F(CliValidateTest, ImageModeReportRanksPairsByPsnr) {
  // The ray-traced target frames as the warped images (PSNR +inf) except pair (3,5), which gets
  // the base frame 0 instead: it is the one finite, lowest PSNR, and the sequences of
  // results.json rank by image_psnr_db.
  const fs::path cdir = dir_ / "img";
  fs::create_directories(cdir);
  for (const DatasetPair& pair : index().pairs) {
    const int source = pair.base == 3 && pair.target == 5 ? 0 : pair.target;
    fs::copy_file(datasetDir() + "/" + index().frames[size_t(source)].image,
                  cdir / fmt::format("{:06d}-{:06d}.exr", pair.base, pair.target));
  }
  const RunResult r = validate("--images '" + cdir.string() + "' --scene '" +
                                   (*root_ / "scene.json").string() + "'",
                               path("out"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Csv csv = parseCsv(test::readText(path("out/pairs.csv")));
  const double psnr = csv.number(4, "image_psnr_db");
  EXPECT_TRUE(std::isfinite(psnr));
  const std::string html = test::readText(path("out/report/index.html"));
  EXPECT_NE(html.find(fmt::format("Pair 000003-000005 (offset 2) has the lowest PSNR: {:.2f} dB",
                                  psnr)),
            std::string::npos);
  EXPECT_NE(html.find("Image quality against the frame offset"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("out/results.json")));
  const nlohmann::json& seq = j.at("sequences").at(1);
  EXPECT_EQ(seq.at("stat"), "image_psnr_db");
  EXPECT_EQ(seq.at("worst_target"), 5);
  EXPECT_EQ(seq.at("worst").get<double>(), psnr);
  EXPECT_TRUE(j.at("sequences").at(0).at("worst").is_null());  // every PSNR there is +inf
}

TEST_F(CliValidateTest, CaptionNumbersAreFormattedForPeople) {
  // Issue 24 item 7: a 3e-6 px error gives the heatmap scale 5 × 10^-6, which the caption
  // printed as the round-trip "4.9999999999999996e-06".
  const fs::path cdir = dir_ / "tiny-error";
  writeOffsetCandidates(cdir, ".exr", 3e-6f, 0.0f);
  const std::string out = path("captions");
  ASSERT_EQ(validate("--candidate '" + cdir.string() + "'", out).exitCode, 0);
  const std::string html = test::readText(out + "/report/index.html");
  EXPECT_NE(html.find("viridis, 0 to 5e-06 px"), std::string::npos);
  // What a person reads (text, captions, tooltips: not the attributes' machine data) holds no
  // round-trip digits such as the points' "|Ωy| = 3.999999999999997".
  const std::string text = std::regex_replace(html, std::regex("=\"[^\"]*\""), "=\"\"");
  EXPECT_EQ(text.find("99999"), std::string::npos);
  EXPECT_EQ(text.find("000000000"), std::string::npos);
}

}  // namespace
}  // namespace warpcheck
