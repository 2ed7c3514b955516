// One reader of warped images for every form (validate/warps/image_warp.h readWarpedImage,
// docs/validate-your-warp.md "Warped images"; issues 24 item 1, 25.1, 25.2, 25.13, 24 item 5):
// the same file judged through `--images` and through `--command 'cp FILE {out}' --out-kind
// image` gives the same numbers, for 8-bit sRGB TIFF, JPEG and PNG, 16-bit and signed 16-bit
// TIFF, partial alpha (PNG and float TIFF) and a Netpbm PPM; a header of another size is refused
// from the header alone, with one rule per form; the product of a program is explicit.
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <warpcheck/flow/camera_path.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/scene/scene.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "test_files.h"
#include "tiny_scene.h"

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

double srgbEncode(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

/// ITU-R BT.709 OETF (the curve Netpbm's PPM and OpenImageIO's "Rec709" name).
double rec709Encode(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  return c < 0.018 ? 4.5 * c : 1.099 * std::pow(c, 0.45) - 0.099;
}

/// `rgb` (3 floats per pixel) through `encode` as `type` samples, with an alpha channel of
/// `alpha` when it is ≥ 0 (written unassociated: the colours as given).
void writeEncoded(const fs::path& file, int w, int h, const std::vector<float>& rgb,
                  OIIO::TypeDesc type, const std::function<double(double)>& encode,
                  float alpha = -1) {
  const int channels = alpha >= 0 ? 4 : 3;
  std::vector<float> samples;
  for (size_t k = 0; k < rgb.size() / 3; ++k) {
    for (size_t c = 0; c < 3; ++c) samples.push_back(float(encode(rgb[3 * k + c])));
    if (alpha >= 0) samples.push_back(alpha);
  }
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out) << file;
  OIIO::ImageSpec spec(w, h, channels, type);
  if (alpha >= 0) {
    spec.alpha_channel = 3;
    spec.attribute("oiio:UnassociatedAlpha", 1);
  }
  spec.attribute("CompressionQuality", 100);
  ASSERT_TRUE(out->open(file.string(), spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, samples.data())) << out->geterror();
  ASSERT_TRUE(out->close());
}

uint32_t crc32(const std::string& bytes) {
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

/// A PNG whose header says `w` × `h` but that holds only the header (IHDR) and a few bytes of
/// data: any attempt to decode it fails, so only a header check can refuse it by size.
std::string pngHeaderOnly(uint32_t w, uint32_t h) {
  auto be32 = [](uint32_t v) {
    return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  };
  std::string ihdr = "IHDR" + be32(w) + be32(h) + std::string{8, 6, 0, 0, 0};  // 8-bit RGBA
  std::string idat = "IDAT" + std::string("\x78\x01\x00\x00", 4);
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + ihdr + be32(crc32(ihdr)) + be32(4) +
         idat + be32(crc32(idat));
}

class CliImageReaderTest : public test::ScratchDirTest {
 protected:
  CliImageReaderTest() : ScratchDirTest("test_cli_image_reader") {}

  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("warpcheck_test_cli_image_reader_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    test::writeText(*root_ / "scene.json", test::kTinySceneJson);
    test::writeText(*root_ / "path.json", test::kTinyPathJson);
    const Scene scene = Scene::load((*root_ / "scene.json").string());
    const std::string pathFile = (*root_ / "path.json").string();
    const CameraPath path =
        loadCameraPath(pathFile, [&](double x, double y) { return scene.terrainHeight(x, y); });
    DatasetOptions options;
    options.refresh = 3;
    options.models = {"gt"};
    exportDataset(scene, path, options, (*root_ / "ds").string(),
                  (*root_ / "scene.json").string(), pathFile);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static std::string datasetDir() { return (*root_ / "ds").string(); }

  test::RunResult validate(const std::string& args, const std::string& out) const {
    return test::runWarpcheck("validate '" + datasetDir() + "' " + args + " --out '" + out + "'",
                              dir_);
  }

  /// Pair 0's status and image_psnr_db as pairs.csv holds them ("inf" for +inf).
  static std::pair<std::string, std::string> pairZero(const std::string& out) {
    std::stringstream csv(test::readText(out + "/pairs.csv"));
    std::string header, row, cell;
    std::getline(csv, header);
    std::getline(csv, row);
    std::map<std::string, std::string> cells;
    std::stringstream h(header), r(row);
    std::string name;
    while (std::getline(h, name, ',')) {
      std::getline(r, cell, ',');
      cells[name] = cell;
    }
    return {cells["status"], cells["image_psnr_db"]};
  }

  static fs::path* root_;
};

fs::path* CliImageReaderTest::root_ = nullptr;

TEST_F(CliImageReaderTest, EveryEncodingIsJudgedAlikeThroughImagesAndCommand) {
  const DatasetIndex ds = readDatasetIndex(datasetDir());
  const DatasetPair& pair = ds.pairs[0];
  const Frame t = readFrameExr(ds.pathOf(ds.frames[size_t(pair.target)].image));
  const auto asIs = [](double v) { return v; };
  struct Case {
    const char* file;
    OIIO::TypeDesc type;
    std::function<double(double)> encode;
    float alpha;
    double minPsnr;  ///< what the encoding's quantisation allows; read wrongly it is ~12 dB
  };
  const std::vector<Case> cases = {
      {"srgb8.tif", OIIO::TypeDesc::UINT8, srgbEncode, -1, 40},
      {"srgb8.png", OIIO::TypeDesc::UINT8, srgbEncode, -1, 40},
      {"srgb8.jpg", OIIO::TypeDesc::UINT8, srgbEncode, -1, 30},
      {"srgb8-alpha200.png", OIIO::TypeDesc::UINT8, srgbEncode, 200.0f / 255.0f, 40},
      {"float-alpha078.tif", OIIO::TypeDesc::FLOAT, asIs, 0.78f, INFINITY},
      {"srgb16.tif", OIIO::TypeDesc::UINT16, srgbEncode, -1, 70},
      {"srgb-int16.tif", OIIO::TypeDesc::INT16, srgbEncode, -1, 70},
      {"rec709.ppm", OIIO::TypeDesc::UINT8, rec709Encode, -1, 38},
  };
  std::map<std::string, std::string> psnr;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const fs::path cdir = dir_ / fmt::format("in-{}", c.file);
    fs::create_directories(cdir);
    const std::string ext = fs::path(c.file).extension().string();
    const fs::path file = cdir / fmt::format("{:06d}-{:06d}{}", pair.base, pair.target, ext);
    writeEncoded(file, t.width, t.height, t.rgb, c.type, c.encode, c.alpha);
    const std::string outImages = path(fmt::format("images-{}", c.file));
    test::RunResult r = validate("--images '" + cdir.string() + "'", outImages);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::string outCommand = path(fmt::format("command-{}", c.file));
    r = validate(fmt::format("--command \"/bin/cp '{}' {{out}}\" --out-kind image --out-ext {}",
                             file.string(), ext),
                 outCommand);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto [imagesStatus, imagesPsnr] = pairZero(outImages);
    const auto [commandStatus, commandPsnr] = pairZero(outCommand);
    EXPECT_EQ(imagesStatus, "ok");
    EXPECT_EQ(commandStatus, "ok");
    EXPECT_EQ(imagesPsnr, commandPsnr);  // one reader: the same bytes
    const double value = imagesPsnr == "inf" ? INFINITY : std::stod(imagesPsnr);
    EXPECT_GE(value, c.minPsnr) << imagesPsnr;
    psnr[c.file] = imagesPsnr;
  }
  // Alpha 200 of 255 only says "not a hole": the colours are judged as stored.
  EXPECT_EQ(psnr["srgb8-alpha200.png"], psnr["srgb8.png"]);
}

TEST_F(CliImageReaderTest, AHeaderOfAnotherSizeIsRefusedBeforeDecodingInEveryForm) {
  for (const auto& [w, h] : {std::pair{8192u, 8192u}, std::pair{100000u, 100000u}}) {
    SCOPED_TRACE(fmt::format("{}x{}", w, h));
    const fs::path cdir = dir_ / fmt::format("big{}", w);
    fs::create_directories(cdir);
    const fs::path file = cdir / "000000-000001.png";
    test::writeText(file, pngHeaderOnly(w, h));
    const auto start = std::chrono::steady_clock::now();
    test::RunResult r = validate("--images '" + cdir.string() + "'", path("o"));
    EXPECT_EQ(r.exitCode, 2) << r.err;  // the rule of a wrong-sized file: exit 2
    EXPECT_NE(r.err.find(file.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(fmt::format("{}x{} does not match the dataset's 64x48", w, h)),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(path("o")));
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
    // A program's output of the wrong size fails its pair, named by the size from the header.
    r = validate(fmt::format("--command \"/bin/cp '{}' {{out}}\" --out-kind image --out-ext .png",
                             file.string()),
                 path("c"));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(test::readText(path("c") + "/results.json"));
    EXPECT_EQ(j["pairs"][0]["status"], "failed");
    EXPECT_EQ(j["pairs"][0]["message"],
              fmt::format("program wrote {}x{} but the dataset's frames are 64x48", w, h));
    fs::remove_all(path("c"));
  }
}

TEST_F(CliImageReaderTest, WhatAProgramWritesIsGivenByOutKindNotGuessedFromTheExtension) {
  const struct {
    const char* args;
    const char* message;
  } cases[] = {
      {"--command 'true {out}' --out-ext .tif", "for a warped image add --out-kind image"},
      {"--command 'true {out}' --out-kind image --out-ext .flo", "is not an image format"},
      {"--command 'true {out}' --out-kind picture", "--out-kind"},
      {"--model di --out-kind image", "apply to --command only"},
  };
  for (const auto& c : cases) {
    const test::RunResult r = validate(c.args, path("out"));
    EXPECT_EQ(r.exitCode, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(path("out"))) << c.args;
  }
  // A KITTI .png is a flow by default; with --out-kind image a .png is a picture (the run
  // judges the pair as an image: a 1×1 PNG fails it by size).
  const fs::path tiny = dir_ / "one.png";
  const uint8_t grey[3] = {9, 9, 9};
  writeImage8(tiny.string(), 1, 1, 3, grey);
  const test::RunResult r = validate(
      fmt::format("--command \"/bin/cp '{}' {{out}}\" --out-kind image --out-ext .png",
                  tiny.string()),
      path("png"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::readText(path("png") + "/results.json"));
  EXPECT_EQ(j["candidate"]["product"], "image");
  EXPECT_EQ(j["pairs"][0]["message"], "program wrote 1x1 but the dataset's frames are 64x48");
}

}  // namespace
}  // namespace warpcheck
