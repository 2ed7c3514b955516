// `warpcheck validate --images` (validate/warps/image_warp.h, validate/warps/image_metrics.h,
// validate/warps/covisibility.h, docs/validate-your-warp.md "Warped images") end to end through the
// executable on the tiny dataset: the ray-traced target itself, a one-pixel shift and an 8-bit
// sRGB PNG against PSNRs computed here from the files, the covisible / disoccluded split on a
// pure rotation (known answer) and on a flight over terrain, broken candidates, gates and
// determinism across thread counts.
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/warps/covisibility.h>
#include <warpcheck/validate/report/validation_writer.h>

#include <algorithm>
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

/// A pure yaw of 15° per frame at 30 fps from a fixed position: no translation, so nothing can
/// be occluded and only what leaves the base image is disoccluded.
constexpr const char* kRotationPathJson = R"({
  "name": "tiny-yaw", "fps": 30, "frames": 3,
  "camera": {"width": 64, "height": 48, "hfov_deg": 60},
  "start": {"position_m": [500, 500], "altitude_agl_m": 25, "heading_deg": 30,
            "pitch_deg": -3, "roll_deg": 0},
  "ego_velocity": {"ry_deg_s": 450}
})";

std::vector<std::string> splitLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream s(line);
  while (std::getline(s, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

/// pairs.csv as rows of column → cell.
std::vector<std::map<std::string, std::string>> parseCsv(const std::string& text,
                                                         std::vector<std::string>* header = {}) {
  std::stringstream s(text);
  std::string line;
  std::getline(s, line);
  const std::vector<std::string> head = splitLine(line);
  if (header) *header = head;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(s, line)) {
    const std::vector<std::string> cells = splitLine(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < cells.size() && i < head.size(); ++i) row[head[i]] = cells[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

/// Writes interleaved float samples as an EXR (or any format by extension) through OIIO.
void writeFloatImage(const fs::path& file, int w, int h, int channels,
                     const std::vector<float>& pixels) {
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::FLOAT);
  if (channels == 4) spec.alpha_channel = 3;
  ASSERT_TRUE(out->open(file.string(), spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
  ASSERT_TRUE(out->close());
}

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

/// PSNR (peak 1) of the clamped samples of `a` against `b` (3 floats per pixel) over the pixels
/// `use` selects, computed plainly.
double psnrByHand(const std::vector<float>& a, const std::vector<float>& b,
                  const std::vector<bool>& use) {
  double sq = 0;
  size_t samples = 0;
  for (size_t k = 0; k < use.size(); ++k) {
    if (!use[k]) continue;
    for (size_t c = 0; c < 3; ++c) {
      const double d = clamp01(a[3 * k + c]) - clamp01(b[3 * k + c]);
      sq += d * d;
      ++samples;
    }
  }
  return 10.0 * std::log10(double(samples) / sq);
}

class CliImagesTest : public test::ScratchDirTest {
 protected:
  CliImagesTest() : ScratchDirTest("test_cli_images") {}

  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("warpcheck_test_cli_images_ds_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    test::writeText(*root_ / "scene.json", test::kTinySceneJson);
    test::writeText(*root_ / "path.json", test::kTinyPathJson);
    test::writeText(*root_ / "yaw.json", kRotationPathJson);
    scene_ = new Scene(Scene::load((*root_ / "scene.json").string()));
    for (const char* name : {"path", "yaw"}) {
      const std::string pathFile = (*root_ / (std::string(name) + ".json")).string();
      const CameraPath path =
          loadCameraPath(pathFile, [&](double x, double y) { return scene_->terrainHeight(x, y); });
      DatasetOptions options;
      options.refresh = 3;
      options.models = {"gt"};
      // The dataset holds its own copy of the scene, so validate finds it from any directory.
      exportDataset(*scene_, path, options, (*root_ / name).string(),
                    (*root_ / "scene.json").string(), pathFile);
    }
  }
  static void TearDownTestSuite() {
    delete scene_;
    fs::remove_all(*root_);
    delete root_;
  }
  static std::string datasetDir(const char* name = "path") { return (*root_ / name).string(); }
  static DatasetIndex index(const char* name = "path") {
    return readDatasetIndex(datasetDir(name));
  }
  static Frame frame(const DatasetIndex& ds, int k) {
    return readFrameExr(ds.pathOf(ds.frames[size_t(k)].image));
  }

  test::RunResult validate(const std::string& args, const std::string& out,
                           const char* ds = "path") const {
    return test::runWarpcheck("validate '" + datasetDir(ds) + "' " + args + " --out '" + out + "'",
                              dir_);
  }

  /// For every pair, `make(target frame, base frame)` written as CDIR/BBBBBB-KKKKKK.exr.
  template <typename Make>
  fs::path writeCandidates(const std::string& name, Make make) const {
    const fs::path cdir = dir_ / name;
    fs::create_directories(cdir);
    const DatasetIndex ds = index();
    for (const DatasetPair& p : ds.pairs) {
      make(cdir / fmt::format("{:06d}-{:06d}.exr", p.base, p.target), frame(ds, p.target),
           frame(ds, p.base));
    }
    return cdir;
  }

  fs::path copyTargets(const std::string& name) const {
    const fs::path cdir = dir_ / name;
    fs::create_directories(cdir);
    const DatasetIndex ds = index();
    for (const DatasetPair& p : ds.pairs) {
      fs::copy_file(ds.pathOf(ds.frames[size_t(p.target)].image),
                    cdir / fmt::format("{:06d}-{:06d}.exr", p.base, p.target));
    }
    return cdir;
  }

  static fs::path* root_;
  static Scene* scene_;
};

fs::path* CliImagesTest::root_ = nullptr;
Scene* CliImagesTest::scene_ = nullptr;

TEST_F(CliImagesTest, PairsCsvHeaderInImageModeIsTheContract) {
  std::vector<std::string> expected = {"base", "target", "offset", "status", "p_tx",
                                       "p_ty", "p_tz",   "p_rx",   "p_ry",   "p_rz"};
  for (const char* set : {"", "_covisible", "_disoccluded"}) {
    for (const char* stat : {"psnr_db", "ssim", "hole_frac"})
      expected.push_back(fmt::format("image_{}{}", stat, set));
  }
  EXPECT_EQ(validationCsvHeader(WarpProduct::kImage), expected);
}

TEST_F(CliImagesTest, TheRayTracedTargetItselfIsPerfect) {
  const fs::path cdir = copyTargets("targets");
  const std::string out = path("out");
  const test::RunResult r = validate("--images '" + cdir.string() + "'", out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("lowest PSNR inf dB"), std::string::npos) << r.out;
  const auto rows = parseCsv(test::readText(out + "/pairs.csv"));
  ASSERT_EQ(rows.size(), index().pairs.size());
  const nlohmann::json j = nlohmann::json::parse(test::readText(out + "/results.json"));
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("status"), "ok");
    for (const char* set : {"", "_covisible", "_disoccluded"}) {
      SCOPED_TRACE(set);
      EXPECT_EQ(rows[i].at(fmt::format("image_psnr_db{}", set)), "inf");
      EXPECT_EQ(rows[i].at(fmt::format("image_ssim{}", set)), "1");
      EXPECT_EQ(rows[i].at(fmt::format("image_hole_frac{}", set)), "0");
    }
    // The flight over hills and trees leaves every pair some disoccluded pixels.
    const auto& sets = j["pairs"][i]["image_sets"];
    EXPECT_GT(sets["disoccluded"]["pixels"].get<int>(), 0);
    EXPECT_EQ(sets["covisible"]["pixels"].get<int>() + sets["disoccluded"]["pixels"].get<int>(),
              64 * 48);
    EXPECT_EQ(sets["all"]["mse"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["candidate"]["product"], "image");
}

TEST_F(CliImagesTest, OnePixelShiftGivesThePsnrComputedByHand) {
  // The target moved one pixel right; column 0 has no source and is a hole (alpha 0).
  const fs::path cdir =
      writeCandidates("shift", [](const fs::path& f, const Frame& t, const Frame&) {
        std::vector<float> rgba(size_t(t.width * t.height * 4));
        for (int j = 0; j < t.height; ++j)
          for (int i = 0; i < t.width; ++i) {
            const size_t k = size_t(j * t.width + i), src = k - (i > 0 ? 1 : 0);
            for (size_t c = 0; c < 3; ++c) rgba[4 * k + c] = t.rgb[3 * src + c];
            rgba[4 * k + 3] = i > 0 ? 1.0f : 0.0f;
          }
        writeFloatImage(f, t.width, t.height, 4, rgba);
      });
  const std::string out = path("out");
  const test::RunResult r = validate("--images '" + cdir.string() + "'", out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto rows = parseCsv(test::readText(out + "/pairs.csv"));
  const DatasetIndex ds = index();
  for (size_t p = 0; p < rows.size(); ++p) {
    const Frame t = frame(ds, ds.pairs[p].target);
    std::vector<float> shifted(t.rgb.size());
    std::vector<bool> use(t.pixelCount());
    for (size_t k = 0; k < t.pixelCount(); ++k) {
      const bool col0 = k % size_t(t.width) == 0;
      use[k] = !col0;
      for (size_t c = 0; c < 3; ++c) shifted[3 * k + c] = t.rgb[3 * (col0 ? k : k - 1) + c];
    }
    EXPECT_NEAR(std::stod(rows[p].at("image_psnr_db")), psnrByHand(shifted, t.rgb, use), 1e-9);
    EXPECT_DOUBLE_EQ(std::stod(rows[p].at("image_hole_frac")), 1.0 / 64.0);
    const double ssim = std::stod(rows[p].at("image_ssim"));
    EXPECT_GT(ssim, 0.0);
    EXPECT_LT(ssim, 1.0);
  }
}

TEST_F(CliImagesTest, EightBitSrgbPngIsDecodedToLinearLight) {
  const fs::path cdir = dir_ / "png";
  fs::create_directories(cdir);
  const DatasetIndex ds = index();
  const DatasetPair& pair = ds.pairs[0];
  const Frame t = frame(ds, pair.target);
  std::vector<uint8_t> encoded(t.rgb.size());
  std::transform(t.rgb.begin(), t.rgb.end(), encoded.begin(), linearToSrgb8);
  writeImage8((cdir / fmt::format("{:06d}-{:06d}.png", pair.base, pair.target)).string(), t.width,
              t.height, 3, encoded.data());
  const std::string out = path("out");
  const test::RunResult r = validate("--images '" + cdir.string() + "'", out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto rows = parseCsv(test::readText(out + "/pairs.csv"));
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[1].at("status"), "missing");
  // The sRGB decoding of IEC 61966-2-1 applied here to the 8-bit codes.
  std::vector<float> decoded(encoded.size());
  for (size_t s = 0; s < encoded.size(); ++s) {
    const double c = encoded[s] / 255.0;
    decoded[s] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
  }
  const double expected = psnrByHand(decoded, t.rgb, std::vector<bool>(t.pixelCount(), true));
  EXPECT_NEAR(std::stod(rows[0].at("image_psnr_db")), expected, 1e-6);
  EXPECT_GT(expected, 40.0);  // 8-bit quantisation only; read as linear it would be ~10 dB
}

TEST_F(CliImagesTest, TranslationSplitsIntoCovisibleAndDisoccludedMixingToAll) {
  // The base frame itself as the "warp": wrong everywhere, worse where disoccluded.
  const fs::path cdir =
      writeCandidates("base", [](const fs::path& f, const Frame&, const Frame& b) {
        writeFloatImage(f, b.width, b.height, 3, b.rgb);
      });
  const std::string out = path("out");
  ASSERT_EQ(validate("--images '" + cdir.string() + "'", out).exitCode, 0);
  const nlohmann::json j = nlohmann::json::parse(test::readText(out + "/results.json"));
  for (const auto& pair : j["pairs"]) {
    const auto& s = pair["image_sets"];
    const double nc =
        s["covisible"]["pixels"].get<double>() - s["covisible"]["holes"].get<double>();
    const double nd =
        s["disoccluded"]["pixels"].get<double>() - s["disoccluded"]["holes"].get<double>();
    ASSERT_GT(nd, 0);
    const double mix =
        (nc * s["covisible"]["mse"].get<double>() + nd * s["disoccluded"]["mse"].get<double>()) /
        (nc + nd);
    EXPECT_GT(s["all"]["mse"].get<double>(), 0.0);
    EXPECT_NEAR(s["all"]["mse"].get<double>(), mix, 1e-15);
    const double psnr = pair["candidate"]["image_psnr_db"].get<double>();
    EXPECT_NEAR(psnr, -10 * std::log10(s["all"]["mse"].get<double>()), 1e-12);
  }
}

TEST_F(CliImagesTest, PureRotationDisoccludesExactlyWhatLeavesTheBaseImage) {
  const DatasetIndex ds = index("yaw");
  for (const DatasetPair& pair : ds.pairs) {
    SCOPED_TRACE(fmt::format("{}-{}", pair.base, pair.target));
    const Camera base{ds.intrinsics, ds.frames[size_t(pair.base)].worldFromCamera};
    const Camera target{ds.intrinsics, ds.frames[size_t(pair.target)].worldFromCamera};
    const glm::dmat4 baseFromTarget = targetFromBase(target.worldFromCamera, base.worldFromCamera);
    ASSERT_LT(glm::length(glm::dvec3(baseFromTarget[3])), 1e-9);  // no translation
    const Frame t = frame(ds, pair.target);
    const std::vector<uint8_t> cov = covisibleFromBase(*scene_, base, target, t.depth);
    // Known answer: the target pixel's ray, rotated into the base camera, lands in the image.
    const Intrinsics& in = ds.intrinsics;
    size_t disoccluded = 0, mismatches = 0;
    for (size_t k = 0; k < cov.size(); ++k) {
      const glm::dvec3 d((double(k % size_t(in.width)) + 0.5 - in.cx) / in.fx,
                         (double(k / size_t(in.width)) + 0.5 - in.cy) / in.fy, 1.0);
      const glm::dvec3 q = glm::dmat3(baseFromTarget) * d;
      const double u = in.fx * q.x / q.z + in.cx, v = in.fy * q.y / q.z + in.cy;
      const bool inside = q.z > 0 && u >= 0 && u < in.width && v >= 0 && v < in.height;
      disoccluded += !inside;
      mismatches += cov[k] != uint8_t(inside);
    }
    EXPECT_GT(disoccluded, 0u);
    EXPECT_EQ(mismatches, 0u);
  }
}

TEST_F(CliImagesTest, WrongSizeIsExitTwoNamingTheFileAndBothSizes) {
  const fs::path cdir = copyTargets("sized");
  const fs::path bad = cdir / "000000-000002.exr";
  fs::remove(bad);
  writeFloatImage(bad, 32, 24, 3, std::vector<float>(32 * 24 * 3, 0.5f));
  const std::string out = path("out");
  const test::RunResult r = validate("--images '" + cdir.string() + "'", out);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("32x24"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("64x48"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliImagesTest, TruncatedFileIsFailedAndTheRunGoesOn) {
  const fs::path cdir = copyTargets("trunc");
  const fs::path bad = cdir / "000003-000004.exr";
  fs::resize_file(bad, fs::file_size(bad) / 2);
  const std::string out = path("out");
  const test::RunResult r = validate("--images '" + cdir.string() + "'", out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto rows = parseCsv(test::readText(out + "/pairs.csv"));
  EXPECT_EQ(rows[3].at("status"), "failed");
  EXPECT_EQ(rows[3].at("image_psnr_db"), "");
  EXPECT_EQ(rows[0].at("status"), "ok");
  const nlohmann::json j = nlohmann::json::parse(test::readText(out + "/results.json"));
  EXPECT_NE(j["pairs"][3]["message"].get<std::string>().find(bad.string()), std::string::npos);
  EXPECT_EQ(j["summary"]["failed"], 1);
  EXPECT_EQ(validate("--images '" + cdir.string() + "' --require-all", path("out2")).exitCode, 1);
}

TEST_F(CliImagesTest, TwoImagesForOnePairAreAnInputErrorNamingBoth) {
  const fs::path cdir = copyTargets("two");
  writeImage8((cdir / "000000-000001.png").string(), 64, 48, 3,
              std::vector<uint8_t>(64 * 48 * 3, 9).data());
  const test::RunResult r = validate("--images '" + cdir.string() + "'", path("out"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("000000-000001.exr"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("000000-000001.png"), std::string::npos) << r.err;
}

TEST_F(CliImagesTest, GatesTakeImageStatisticsAndListThem) {
  const fs::path cdir =
      writeCandidates("gate", [](const fs::path& f, const Frame&, const Frame& b) {
        writeFloatImage(f, b.width, b.height, 3, b.rgb);
      });
  const std::string c = "--images '" + cdir.string() + "'";
  test::RunResult r = validate(c + " --fail-below image_psnr_db=30", path("out1"));
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("image_psnr_db < 30"), std::string::npos) << r.err;
  EXPECT_EQ(
      validate(c + " --fail-below image_psnr_db=1 --fail-above image_hole_frac=0", path("out2"))
          .exitCode,
      0);
  r = validate(c + " --fail-below image_psnr=30", path("out3"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("image_ssim_disoccluded"), std::string::npos) << r.err;
  r = validate(c + " --fail-above noc_mean_px=1", path("out4"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("a flow statistic"), std::string::npos) << r.err;
  r = validate(c + " --model di", path("out5"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("exactly one of"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--images CDIR"), std::string::npos) << r.err;
}

TEST_F(CliImagesTest, UnloadableSceneIsExitTwoNamingItAndSceneOverridesIt) {
  // A copy of the dataset whose recorded scene file does not exist.
  const fs::path copy = dir_ / "moved";
  fs::copy(datasetDir(), copy, fs::copy_options::recursive);
  nlohmann::json j = nlohmann::json::parse(test::readText(copy / "dataset.json"));
  j["scene"]["file"] = "no-such-scene.json";
  test::writeText(copy / "dataset.json", j.dump(1));
  const fs::path cdir = copyTargets("targets");
  test::RunResult r = test::runWarpcheck("validate '" + copy.string() + "' --images '" +
                                             cdir.string() + "' --out '" + path("o1") + "'",
                                         dir_);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("no-such-scene.json"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("o1")));
  r = test::runWarpcheck("validate '" + copy.string() + "' --images '" + cdir.string() +
                             "' --scene '" + (*root_ / "scene.json").string() + "' --out '" +
                             path("o2") + "'",
                         dir_);
  EXPECT_EQ(r.exitCode, 0) << r.err;
}

TEST_F(CliImagesTest, ResultsAreIdenticalForOneAndTwoThreads) {
  const fs::path cdir = writeCandidates("det", [](const fs::path& f, const Frame&, const Frame& b) {
    writeFloatImage(f, b.width, b.height, 3, b.rgb);
  });
  const std::string c = "--images '" + cdir.string() + "'";
  for (const char* threads : {"1", "2"}) {
    const test::RunResult r =
        test::runWarpcheck(fmt::format("--threads {} validate '{}' {} --out '{}'", threads,
                                       datasetDir(), c, path(std::string("t") + threads)),
                           dir_);
    ASSERT_EQ(r.exitCode, 0) << r.err;
  }
  EXPECT_EQ(test::readText(path("t1") + "/pairs.csv"), test::readText(path("t2") + "/pairs.csv"));
  EXPECT_EQ(test::readText(path("t1") + "/results.json"),
            test::readText(path("t2") + "/results.json"));
}

TEST_F(CliImagesTest, CovisiblePixelsNoBaseCentreReachesAreCounted) {
  // A perfect nearest-pixel splat of the base colour, written here independently: every base
  // pixel centre moved to the target (depth, poses) lands in pixel (floor u, floor v); where
  // nothing lands is a hole. Its covisible holes are exactly results.json's `unreached`.
  const DatasetIndex ds = index();
  const Intrinsics& in = ds.intrinsics;
  const fs::path cdir = dir_ / "splat";
  fs::create_directories(cdir);
  std::vector<size_t> expected;
  for (const DatasetPair& p : ds.pairs) {
    const Frame b = frame(ds, p.base);
    const glm::dmat4 tb = glm::inverse(ds.frames[size_t(p.target)].worldFromCamera) *
                          ds.frames[size_t(p.base)].worldFromCamera;
    std::vector<float> rgba(size_t(in.width * in.height * 4), 0.0f);
    for (int j = 0; j < in.height; ++j) {
      for (int i = 0; i < in.width; ++i) {
        const size_t k = size_t(j * in.width + i);
        const double z = b.depth[k];
        const glm::dvec3 d((i + 0.5 - in.cx) / in.fx, (j + 0.5 - in.cy) / in.fy, 1.0);
        const glm::dvec3 q = std::isinf(z) ? glm::dmat3(tb) * d
                                           : glm::dvec3(tb * glm::dvec4(z * d, 1.0));
        if (!(q.z > 0)) continue;
        const double u = in.fx * q.x / q.z + in.cx, v = in.fy * q.y / q.z + in.cy;
        if (!(u >= 0 && v >= 0 && u < in.width && v < in.height)) continue;
        const size_t t = size_t(int(v) * in.width + int(u));
        for (size_t c = 0; c < 3; ++c) rgba[4 * t + c] = b.rgb[3 * k + c];
        rgba[4 * t + 3] = 1.0f;
      }
    }
    writeFloatImage(cdir / fmt::format("{:06d}-{:06d}.exr", p.base, p.target), in.width,
                    in.height, 4, rgba);
  }
  const std::string out = path("out");
  ASSERT_EQ(validate("--images '" + cdir.string() + "'", out).exitCode, 0);
  const nlohmann::json j = nlohmann::json::parse(test::readText(out + "/results.json"));
  size_t total = 0;
  for (const auto& pair : j["pairs"]) {
    const auto& cov = pair["image_sets"]["covisible"];
    EXPECT_EQ(cov["unreached"].get<size_t>(), cov["holes"].get<size_t>());
    EXPECT_LT(cov["unreached"].get<size_t>(), cov["pixels"].get<size_t>() / 10);
    total += cov["unreached"].get<size_t>();
  }
  EXPECT_GT(total, 0u);  // the flight over trees leaves sub-pixel gaps
}

}  // namespace
}  // namespace warpcheck
