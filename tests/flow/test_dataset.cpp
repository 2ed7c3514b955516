// Dataset export (flow/dataset.h, docs/design.md §5 "Dataset directory", §8): a tiny dataset
// written by exportDataset is read back through real files — the index against the path it came
// from, every frame and flow file against a fresh computation of the same thing (bit-exact), the
// interop files against the EXR ground truth — and the index reader and the CLI reject bad
// input with exit code 2 before writing anything.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/commanded_motion.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/depth_image_warp.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/linearized_flow.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_files.h"
#include "tiny_scene.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

/// KITTI stores round(64 u) / 64: the rounding error is ≤ 1/128 px; the contract quoted to
/// users is one quantisation step.
constexpr double kKittiTolPx = 1.0 / 64.0;
/// Guards against a hung CLI: far above the seconds the tiny dataset takes on a loaded machine.
constexpr const char* kTimeout = "timeout 300";

constexpr int kFrames = 6;
constexpr int kRefresh = 3;

using test::kTinyPathJson;
using test::kTinySceneJson;

using test::readText;
using test::writeText;

/// Float equality that treats NaN as equal to NaN (same bits): "bit-exact" for flow fields.
bool sameFloat(float a, float b) {
  return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b) ||
         (std::isnan(a) && std::isnan(b));
}

/// Number of pixels at which two u/v fields differ (NaN equals NaN).
size_t flowMismatches(const FlowField& a, const FlowField& b) {
  if (a.width != b.width || a.height != b.height) return size_t(-1);
  size_t bad = 0;
  for (size_t n = 0; n < a.pixelCount(); ++n) {
    bad += !sameFloat(a.u[n], b.u[n]) || !sameFloat(a.v[n], b.v[n]);
  }
  return bad;
}

glm::dmat4 matrixFromRows(const nlohmann::json& rows) {
  glm::dmat4 m(1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = rows.at(size_t(r)).at(size_t(c)).get<double>();
  return m;
}

Motion motionFromJson(const nlohmann::json& values) {
  Motion m;
  for (size_t i = 0; i < 6; ++i) m.p[i] = values.at(i).get<double>();
  return m;
}

struct RunResult {
  int exitCode = -1;
  std::string err, out;
};

/// Runs `warpcheck <args>` with stdout/stderr captured in `dir`.
RunResult runCli(const std::string& args, const fs::path& dir) {
  const std::string out = (dir / "stdout.txt").string(), err = (dir / "stderr.txt").string();
  const std::string cmd = std::string(kTimeout) + " '" + WARPCHECK_EXE + "' " + args + " >'" + out +
                          "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readText(out);
  r.err = readText(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

/// One dataset exported once for the whole suite (all models, .flo and KITTI, refresh 3).
class DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("warpcheck_test_dataset_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    sceneFile_ = new std::string((*root_ / "scene.json").string());
    pathFile_ = new std::string((*root_ / "path.json").string());
    writeText(*sceneFile_, kTinySceneJson);
    writeText(*pathFile_, kTinyPathJson);
    scene_ = new Scene(Scene::load(*sceneFile_));
    path_ = new CameraPath(
        loadCameraPath(*pathFile_, [](double x, double y) { return scene_->terrainHeight(x, y); }));
    DatasetOptions options;
    options.refresh = kRefresh;
    options.flo = options.kitti = true;
    options.onProgress = [](int done, int total) { progressCalls_.push_back({done, total}); };
    exportDataset(*scene_, *path_, options, datasetDir(), *sceneFile_, *pathFile_);
    json_ = new nlohmann::json(nlohmann::json::parse(readText(datasetDir() + "/dataset.json")));
  }
  static void TearDownTestSuite() {
    delete json_;
    delete path_;
    delete scene_;
    fs::remove_all(*root_);
    delete sceneFile_;
    delete pathFile_;
    delete root_;
  }

  static std::string datasetDir() { return (*root_ / "ds").string(); }
  static const nlohmann::json& json() { return *json_; }
  /// The base depth as the dataset's frame EXR holds it (Z is stored as float: exact).
  static std::vector<float> frameDepth(int k) {
    return readFrameExr(datasetDir() + "/" + datasetFrameFile(k)).depth;
  }

  static fs::path* root_;
  static std::string *sceneFile_, *pathFile_;
  static Scene* scene_;
  static CameraPath* path_;
  static nlohmann::json* json_;
  static std::vector<std::pair<int, int>> progressCalls_;
};

fs::path* DatasetTest::root_ = nullptr;
std::string* DatasetTest::sceneFile_ = nullptr;
std::string* DatasetTest::pathFile_ = nullptr;
Scene* DatasetTest::scene_ = nullptr;
CameraPath* DatasetTest::path_ = nullptr;
nlohmann::json* DatasetTest::json_ = nullptr;
std::vector<std::pair<int, int>> DatasetTest::progressCalls_;

const std::vector<std::pair<int, int>> kExpectedPairs = {{0, 1}, {0, 2}, {0, 3}, {3, 4}, {3, 5}};

TEST(DatasetPairs, OpenLoopBasesWithNextBaseIncludedAndClamped) {
  std::vector<std::pair<int, int>> got;
  for (const DatasetPairSpec& p : datasetPairs(6, 3)) got.emplace_back(p.base, p.target);
  EXPECT_EQ(got, kExpectedPairs);
  got.clear();
  // Base 6 is the last frame: a base with no target.
  for (const DatasetPairSpec& p : datasetPairs(7, 3)) got.emplace_back(p.base, p.target);
  EXPECT_EQ(got,
            (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {0, 3}, {3, 4}, {3, 5}, {3, 6}}));
  EXPECT_EQ(datasetPairs(1, 10).size(), 0u);
  EXPECT_EQ(datasetPairs(4, 1).size(), 3u);  // every frame a base, paired with the next
  EXPECT_EQ(datasetFrameFile(12), "frames/000012.exr");
  EXPECT_EQ(datasetFlowStem(10, 12), "flow/000010-000012");
}

TEST(DatasetOptionsCheck, RejectsBadModelsAndRefresh) {
  DatasetOptions o;
  EXPECT_NO_THROW(checkDatasetOptions(o));
  o.models = {"di", "optical-flow"};
  try {
    checkDatasetOptions(o);
    FAIL() << "accepted an unknown model";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "--models");
    EXPECT_NE(std::string(e.what()).find("optical-flow"), std::string::npos) << e.what();
  }
  o.models = {};
  EXPECT_THROW(checkDatasetOptions(o), InputError);
  o.models = {"lf"};
  o.refresh = 0;
  EXPECT_THROW(checkDatasetOptions(o), InputError);
  EXPECT_EQ(canonicalDatasetModels({"lf-incremental", "di", "lf-incremental"}),
            (std::vector<std::string>{"gt", "di", "lf-incremental"}));
}

TEST_F(DatasetTest, IndexHoldsIntrinsicsConventionsProvenanceAndFrames) {
  const nlohmann::json& j = json();
  EXPECT_EQ(j.at("format"), "warpcheck-dataset");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("warpcheck_version"), WARPCHECK_VERSION);
  EXPECT_EQ(j.at("conventions"), conventionsText());
  const Intrinsics& in = path_->intrinsics;
  const nlohmann::json& ji = j.at("intrinsics");
  EXPECT_EQ(ji.at("width"), 64);
  EXPECT_EQ(ji.at("height"), 48);
  EXPECT_EQ(ji.at("fx").get<double>(), in.fx);
  EXPECT_EQ(ji.at("fy").get<double>(), in.fy);
  EXPECT_EQ(ji.at("cx").get<double>(), 32.0);
  EXPECT_EQ(ji.at("cy").get<double>(), 24.0);
  EXPECT_EQ(j.at("scene").at("name"), "tiny-hills");
  // The dataset's own copy of the scene (no file referenced: a procedural terrain).
  EXPECT_EQ(j.at("scene").at("file"), "scene/scene.json");
  EXPECT_EQ(nlohmann::json::parse(readText(fs::path(datasetDir()) / "scene/scene.json")),
            nlohmann::json::parse(readText(*sceneFile_)));
  EXPECT_EQ(j.at("scene").at("seed").get<uint64_t>(), scene_->seed());
  EXPECT_EQ(j.at("path").at("file"), *pathFile_);
  EXPECT_EQ(j.at("path").at("name"), "tiny-flight");
  EXPECT_EQ(j.at("path").at("frames"), kFrames);
  EXPECT_EQ(j.at("refresh"), kRefresh);
  EXPECT_EQ(j.at("models"), nlohmann::json({"gt", "di", "di-incremental", "lf", "lf-incremental"}));
  EXPECT_EQ(j.at("bases"), nlohmann::json({0, 3}));

  const nlohmann::json& frames = j.at("frames");
  ASSERT_EQ(frames.size(), size_t(kFrames));
  for (int k = 0; k < kFrames; ++k) {
    const nlohmann::json& f = frames[size_t(k)];
    EXPECT_EQ(f.at("index"), k);
    EXPECT_EQ(f.at("time_s").get<double>(), k / 30.0);
    EXPECT_EQ(f.at("image"), datasetFrameFile(k));
    // JSON numbers are written with round-trip precision, so the rows are the pose exactly;
    // row-major: rows[r][c] = glm m[c][r].
    const glm::dmat4& pose = path_->worldFromCamera[size_t(k)];
    const nlohmann::json& rows = f.at("world_from_camera");
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) EXPECT_EQ(rows[size_t(r)][size_t(c)].get<double>(), pose[c][r]);
  }
  // One progress call per frame and pair, ending at the total.
  ASSERT_EQ(progressCalls_.size(), size_t(kFrames) + kExpectedPairs.size());
  EXPECT_EQ(progressCalls_.back(), std::make_pair(11, 11));
}

TEST_F(DatasetTest, PairsAreTheOpenLoopListWithMotionFromThePoses) {
  const nlohmann::json& frames = json().at("frames");
  const nlohmann::json& pairs = json().at("pairs");
  std::vector<std::pair<int, int>> got;
  for (const nlohmann::json& pair : pairs) got.emplace_back(pair.at("base"), pair.at("target"));
  ASSERT_EQ(got, kExpectedPairs);
  for (const nlohmann::json& pair : pairs) {
    const int b = pair.at("base"), k = pair.at("target");
    const glm::dmat4 poseB = matrixFromRows(frames[size_t(b)].at("world_from_camera"));
    const glm::dmat4 poseK = matrixFromRows(frames[size_t(k)].at("world_from_camera"));
    // Recomputed from the index's own poses; exact because the poses round-trip exactly.
    EXPECT_EQ(motionFromJson(pair.at("p")), motionFromTransform(targetFromBase(poseB, poseK)))
        << b << "->" << k;
    ASSERT_EQ(pair.at("p0").size(), 6u);
    const CommandedMotion command = commandedMotion(*path_, b);
    EXPECT_EQ(motionFromJson(pair.at("p0")), linearizationPoint(command, kRefresh));
    EXPECT_EQ(motionFromJson(pair.at("p_commanded")), command.at(k - b));
    EXPECT_EQ(pair.at("flow"), datasetFlowStem(b, k) + ".exr");
    EXPECT_EQ(pair.at("flo"), datasetFlowStem(b, k) + ".flo");
    EXPECT_EQ(pair.at("kitti"), datasetFlowStem(b, k) + ".png");
  }
  // The path flies forward: Tz < 0 in the point motion (docs/design.md §3).
  EXPECT_LT(pairs[0].at("p")[2].get<double>(), 0.0);
}

TEST_F(DatasetTest, EveryReferencedFileExistsAndNoTemporaryIsLeft) {
  std::set<std::string> referenced{"dataset.json",
                                   json().at("scene").at("file").get<std::string>()};
  for (const nlohmann::json& f : json().at("frames")) referenced.insert(f.at("image"));
  for (const nlohmann::json& p : json().at("pairs")) {
    for (const char* key : {"flow", "flo", "kitti"}) referenced.insert(p.at(key));
  }
  std::set<std::string> present;
  for (const auto& e : fs::recursive_directory_iterator(datasetDir())) {
    if (e.is_regular_file()) present.insert(fs::relative(e.path(), datasetDir()).string());
  }
  EXPECT_EQ(present, referenced);  // everything referenced exists; nothing else (no .tmp-*)
}

TEST_F(DatasetTest, FrameExrsReadBackWithIndexTimePoseAndExactDepth) {
  for (int k = 0; k < kFrames; ++k) {
    FrameMetadata meta;
    const Frame frame = readFrameExr(datasetDir() + "/" + datasetFrameFile(k), &meta);
    EXPECT_EQ(meta.frameIndex, k);
    EXPECT_EQ(meta.timeS, path_->timeOf(k));
    EXPECT_EQ(meta.sceneName, "tiny-hills");
    EXPECT_EQ(meta.sceneSeed, scene_->seed());
    EXPECT_EQ(meta.camera.worldFromCamera, path_->worldFromCamera[size_t(k)]);
    EXPECT_EQ(meta.camera.intrinsics.fx, path_->intrinsics.fx);
    ASSERT_EQ(frame.width, 64);
    ASSERT_EQ(frame.height, 48);
    EXPECT_EQ(frame.rgb.size(), 3u * 64 * 48);  // shaded: users warp the images
    const Frame fresh = render(*scene_, path_->cameraAt(k));
    EXPECT_EQ(std::memcmp(frame.depth.data(), fresh.depth.data(), frame.depth.size() * 4), 0)
        << "frame " << k;
  }
}

TEST_F(DatasetTest, FlowExrsHoldGroundTruthMaskAndEveryModelChannel) {
  const std::set<std::string> expected{"flow.u",
                                       "flow.v",
                                       "mask",
                                       "object",
                                       "flow.di.u",
                                       "flow.di.v",
                                       "flow.di-incremental.u",
                                       "flow.di-incremental.v",
                                       "flow.lf.u",
                                       "flow.lf.v",
                                       "flow.lf-incremental.u",
                                       "flow.lf-incremental.v",
                                       // moving-object channels, on every dataset (issue 23)
                                       "scene_flow.x",
                                       "scene_flow.y",
                                       "scene_flow.z",
                                       "backward.u",
                                       "backward.v",
                                       "backward.mask"};
  for (const nlohmann::json& pair : json().at("pairs")) {
    const std::string file = datasetDir() + "/" + pair.at("flow").get<std::string>();
    const std::vector<std::string> names = ExrReader(file).channelNames();
    EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), expected) << file;
    const FlowExrContent content = readFlowExr(file);
    EXPECT_EQ(content.base, pair.at("base").get<int>());
    EXPECT_EQ(content.target, pair.at("target").get<int>());
    EXPECT_EQ(Motion(content.p), motionFromJson(pair.at("p")));
    EXPECT_EQ(Motion(content.p0), motionFromJson(pair.at("p0")));
    EXPECT_EQ(content.conventions, conventionsText());
    // The base pixel's object: a terrain-and-forest scene has 0 everywhere but the sky.
    ASSERT_EQ(content.object.size(), content.gt.pixelCount());
    for (size_t k = 0; k < content.object.size(); ++k) {
      const bool sky = content.gt.mask[k] == uint8_t(PixelClass::Sky);
      EXPECT_EQ(content.object[k], sky ? 0xFFFFFFFFu : 0u) << file << " pixel " << k;
    }
  }
}

TEST_F(DatasetTest, GroundTruthAndModelsEqualAFreshComputationBitExactly) {
  const Intrinsics& in = path_->intrinsics;
  size_t occluded = 0, outOfFrame = 0, sky = 0;
  for (const int base : {0, 3}) {
    const std::vector<float> depth = frameDepth(base);
    const CommandedMotion command = commandedMotion(*path_, base);
    const Motion p0 = linearizationPoint(command, kRefresh);
    const LinearizedFlow lf = linearize(in, depth, p0);
    IncrementalDepthImageWarp diIncremental(in, depth, command.pFirst, command.dp, command.ddp);
    IncrementalLinearizedFlow lfIncremental(lf, command.pFirst, command.dp, command.ddp);
    for (int target = base + 1; target <= std::min(base + kRefresh, kFrames - 1); ++target) {
      SCOPED_TRACE(testing::Message() << base << "->" << target);
      const FlowExrContent c =
          readFlowExr(datasetDir() + "/" + datasetFlowStem(base, target) + ".exr");
      FlowField gt, di, dii, lff, lfi;
      groundTruthWithVisibility(*scene_, path_->cameraAt(base), path_->cameraAt(target), depth, gt);
      EXPECT_EQ(flowMismatches(c.gt, gt), 0u);
      EXPECT_EQ(c.gt.mask, gt.mask);
      const Motion p = relativeMotion(*path_, base, target);
      depthImageWarp(in, depth, p, di);
      evaluate(lf, p, lff);
      diIncremental.next(dii);
      lfIncremental.next(lfi);
      ASSERT_EQ(c.models.size(), 4u);
      for (const auto& [name, field] : c.models) {
        const FlowField& fresh = name == "di"               ? di
                                 : name == "di-incremental" ? dii
                                 : name == "lf"             ? lff
                                                            : lfi;
        EXPECT_EQ(flowMismatches(field, fresh), 0u) << name;
      }
      for (uint8_t m : gt.mask) {
        occluded += m == uint8_t(PixelClass::Occluded);
        outOfFrame += m == uint8_t(PixelClass::OutOfFrame);
        sky += m == uint8_t(PixelClass::Sky);
      }
    }
  }
  // The tiny flight must exercise every visibility class the interop files treat specially.
  EXPECT_GT(occluded, 0u);
  EXPECT_GT(outOfFrame, 0u);
  EXPECT_GT(sky, 0u);
}

TEST_F(DatasetTest, FloEqualsExrGroundTruthAndKittiIsValidOnVisiblePixelsOnly) {
  for (const nlohmann::json& pair : json().at("pairs")) {
    const FlowExrContent c = readFlowExr(datasetDir() + "/" + pair.at("flow").get<std::string>());
    const FlowField flo = readFlo(datasetDir() + "/" + pair.at("flo").get<std::string>());
    EXPECT_EQ(flowMismatches(flo, c.gt), 0u);
    const FlowField kitti = readKittiPng(datasetDir() + "/" + pair.at("kitti").get<std::string>());
    ASSERT_EQ(kitti.pixelCount(), c.gt.pixelCount());
    size_t wrongValidity = 0, visible = 0;
    for (size_t n = 0; n < kitti.pixelCount(); ++n) {
      const bool isVisible = c.gt.mask[n] == uint8_t(PixelClass::Visible);
      visible += isVisible;
      wrongValidity += isVisible == std::isnan(kitti.u[n]);
      if (!isVisible) continue;
      EXPECT_NEAR(kitti.u[n], c.gt.u[n], kKittiTolPx);
      EXPECT_NEAR(kitti.v[n], c.gt.v[n], kKittiTolPx);
    }
    EXPECT_EQ(wrongValidity, 0u);
    EXPECT_GT(visible, 0u);
  }
}

TEST_F(DatasetTest, ReaderRoundTripsTheIndex) {
  const DatasetIndex index = readDatasetIndex(datasetDir());
  EXPECT_EQ(index.version, 1);
  EXPECT_EQ(index.intrinsics.width, 64);
  EXPECT_EQ(index.intrinsics.fx, path_->intrinsics.fx);
  EXPECT_EQ(index.sceneSeed, scene_->seed());
  EXPECT_EQ(index.refresh, kRefresh);
  EXPECT_EQ(index.models.size(), 5u);
  EXPECT_EQ(index.bases, (std::vector<int>{0, 3}));
  ASSERT_EQ(index.frames.size(), size_t(kFrames));
  for (int k = 0; k < kFrames; ++k) {
    EXPECT_EQ(index.frames[size_t(k)].worldFromCamera, path_->worldFromCamera[size_t(k)]);
    EXPECT_TRUE(fs::exists(index.pathOf(index.frames[size_t(k)].image)));
  }
  ASSERT_EQ(index.pairs.size(), kExpectedPairs.size());
  for (size_t i = 0; i < index.pairs.size(); ++i) {
    const DatasetPair& p = index.pairs[i];
    EXPECT_EQ(std::make_pair(p.base, p.target), kExpectedPairs[i]);
    EXPECT_EQ(p.p, relativeMotion(*path_, p.base, p.target));
    EXPECT_TRUE(fs::exists(index.pathOf(p.flow)));
    EXPECT_TRUE(fs::exists(index.pathOf(p.flo)));
    EXPECT_TRUE(fs::exists(index.pathOf(p.kitti)));
  }
}

/// Writes `mutate`d copies of the index and expects readDatasetIndex to reject each, naming
/// the JSON path.
TEST_F(DatasetTest, ReaderRejectsBrokenIndexes) {
  struct Case {
    const char* name;
    void (*mutate)(nlohmann::json&);
    const char* where;
  };
  const Case cases[] = {
      {"format", [](nlohmann::json& j) { j["format"] = "other"; }, "/format"},
      {"version", [](nlohmann::json& j) { j["version"] = 2; }, "/version"},
      {"unknown key", [](nlohmann::json& j) { j["extra"] = 1; }, "extra"},
      {"frame order", [](nlohmann::json& j) { j["frames"][1]["index"] = 2; }, "/frames/1/index"},
      {"frame count", [](nlohmann::json& j) { j["frames"].erase(5); }, "/frames"},
      {"pose", [](nlohmann::json& j) { j["frames"][0]["world_from_camera"][0][0] = 2.0; },
       "/frames/0/world_from_camera"},
      {"escaping file", [](nlohmann::json& j) { j["pairs"][0]["flow"] = "../x.exr"; },
       "/pairs/0/flow"},
      {"absolute file", [](nlohmann::json& j) { j["frames"][0]["image"] = "/etc/passwd"; },
       "/frames/0/image"},
      {"target frame", [](nlohmann::json& j) { j["pairs"][0]["target"] = 6; }, "/pairs/0/target"},
      {"backward pair", [](nlohmann::json& j) { j["pairs"][0]["target"] = 0; }, "/pairs/0/target"},
      {"short p", [](nlohmann::json& j) { j["pairs"][0]["p"].erase(5); }, "/pairs/0/p"},
      {"model", [](nlohmann::json& j) { j["models"][1] = "sift"; }, "/models/1"},
      {"width", [](nlohmann::json& j) { j["intrinsics"]["width"] = 0; }, "/intrinsics/width"},
  };
  const fs::path dir = *root_ / "broken";
  fs::create_directories(dir);
  for (const Case& c : cases) {
    nlohmann::json j = json();
    c.mutate(j);
    writeText((dir / "dataset.json").string(), j.dump());
    try {
      readDatasetIndex(dir.string());
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.where), std::string::npos)
          << c.name << ": " << e.what();
    }
  }
  EXPECT_THROW(readDatasetIndex((*root_ / "missing").string()), InputError);
}

TEST_F(DatasetTest, PrepareRemovesAStaleIndex) {
  const fs::path dir = *root_ / "stale";
  fs::create_directories(dir);
  writeText((dir / "dataset.json").string(), "{}");
  prepareDatasetDirectory(dir.string());
  EXPECT_FALSE(fs::exists(dir / "dataset.json"));
  EXPECT_TRUE(fs::is_directory(dir / "frames"));
  EXPECT_TRUE(fs::is_directory(dir / "flow"));
  writeText((*root_ / "a-file").string(), "x");
  EXPECT_THROW(checkDatasetDirectory((*root_ / "a-file").string()), InputError);
  EXPECT_THROW(checkDatasetDirectory((*root_ / "a-file" / "sub").string()), InputError);
  EXPECT_NO_THROW(checkDatasetDirectory((*root_ / "new" / "sub").string()));
}

TEST_F(DatasetTest, CliBadOptionsExitTwoBeforeWritingAnything) {
  const fs::path out = *root_ / "cli-bad";
  const std::string common =
      "dataset '" + *sceneFile_ + "' '" + *pathFile_ + "' --out '" + out.string() + "'";
  RunResult r = runCli(common + " --models gt,flownet", *root_);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("--models"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("flownet"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "dataset.json"));
  EXPECT_FALSE(fs::exists(out));  // validated before the directory is created
  r = runCli(common + " --models di,,lf", *root_);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  r = runCli(common + " --refresh 0", *root_);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("--refresh"), std::string::npos) << r.err;
  r = runCli("dataset '" + *sceneFile_ + "' '" + (*root_ / "nope.json").string() + "' --out '" +
                 out.string() + "'",
             *root_);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_FALSE(fs::exists(out / "dataset.json"));
}

TEST_F(DatasetTest, CliWritesTheSameDatasetOnOneThread) {
  const fs::path out = *root_ / "cli";
  const RunResult r = runCli("--threads 1 dataset '" + *sceneFile_ + "' '" + *pathFile_ +
                                 "' --out '" + out.string() + "' --refresh 3 --flo --kitti",
                             *root_);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("dataset.json"), std::string::npos) << r.out;
  // Same inputs, different thread count: the same bytes (docs/design.md §8).
  EXPECT_EQ(readText((out / "dataset.json").string()), readText(datasetDir() + "/dataset.json"));
  for (const std::string name : {"flow/000003-000005.exr", "flow/000000-000002.flo",
                                 "flow/000003-000004.png", "frames/000004.exr"}) {
    EXPECT_EQ(readText((out / name).string()), readText(datasetDir() + "/" + name)) << name;
  }
}

}  // namespace
}  // namespace warpcheck
