// Round trips of frame EXRs through real files (docs/design.md §5) and rejection of corrupt ones
// (docs/design.md §8); the PNG preview is opened with OpenImageIO.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "test_files.h"
#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

constexpr float kInf = std::numeric_limits<float>::infinity();
/// Half precision has an 11-bit significand: round to nearest is within 2^-11 relative.
constexpr double kHalfRelTol = 1.0 / 2048.0;

class ExrIoTest : public test::ScratchDirTest {
 protected:
  ExrIoTest() : ScratchDirTest("test_exr_io") {}
  /// Files in the directory, so tests can check that no temporary file is left behind.
  size_t fileCount() const {
    return size_t(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
};

/// A frame with distinct, non-trivial values in every buffer, including sky pixels.
Frame makeFrame(int w, int h, bool shading) {
  Frame f;
  f.allocate(w, h, shading);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const size_t k = size_t(j) * w + i;
      const bool sky = (i + j) % 7 == 0;
      f.depth[k] = sky ? kInf : 1.0f + 0.37f * float(i) + 1e-3f * float(j) + 1e-7f * float(k);
      f.geomId[k] = sky ? kNoGeometry : uint32_t(k * 2654435761u);
      f.object[k] = sky ? 0xFFFFFFFFu : uint32_t(k % 5);  // 0 terrain, 1-4 objects
      if (shading) {
        for (int c = 0; c < 3; ++c) {
          f.rgb[3 * k + c] = 0.001f + 0.013f * float(i + 3 * c) + 0.0071f * float(j);
          f.normal[3 * k + c] = sky ? 0.0f : std::sin(0.1f * float(k) + float(c));
        }
      }
    }
  }
  return f;
}

FrameMetadata makeMeta(int w, int h) {
  FrameMetadata m;
  m.camera.intrinsics = Intrinsics::fromHfov(w, h, 60.0);
  m.camera.intrinsics.cx = 0.5 * w + 0.25;
  m.camera.intrinsics.cy = 0.5 * h - 0.125;
  m.camera.worldFromCamera = poseFromHeadingPitchRoll({12.5, -3.25, 101.0}, 33.0, -12.0, 4.0);
  m.sceneName = "test scene";
  m.sceneSeed = 0xFEDCBA9876543210ull;  // above 2^63: must survive as a string
  m.frameIndex = 42;
  m.timeS = 1.0 / 3.0;
  return m;
}

TEST_F(ExrIoTest, FrameRoundTripEveryChannelAndAttribute) {
  const Frame in = makeFrame(17, 11, true);
  const FrameMetadata meta = makeMeta(17, 11);
  writeFrameExr(path("f.exr"), in, meta);
  EXPECT_EQ(fileCount(), 1u) << "temporary file left behind";

  FrameMetadata got;
  const Frame out = readFrameExr(path("f.exr"), &got);
  ASSERT_EQ(out.width, 17);
  ASSERT_EQ(out.height, 11);
  ASSERT_EQ(out.depth.size(), in.depth.size());
  for (size_t k = 0; k < in.depth.size(); ++k) {
    // FLOAT channels are bit-exact; +inf (sky) is preserved.
    EXPECT_EQ(std::bit_cast<uint32_t>(out.depth[k]), std::bit_cast<uint32_t>(in.depth[k])) << k;
    EXPECT_EQ(out.geomId[k], in.geomId[k]) << k;
    EXPECT_EQ(out.object[k], in.object[k]) << k;
  }
  ASSERT_EQ(out.normal.size(), in.normal.size());
  for (size_t k = 0; k < in.normal.size(); ++k) {
    EXPECT_EQ(std::bit_cast<uint32_t>(out.normal[k]), std::bit_cast<uint32_t>(in.normal[k])) << k;
  }
  ASSERT_EQ(out.rgb.size(), in.rgb.size());
  for (size_t k = 0; k < in.rgb.size(); ++k) {
    EXPECT_NEAR(out.rgb[k], in.rgb[k], kHalfRelTol * in.rgb[k]) << k;
  }
  EXPECT_EQ(got.camera.intrinsics.width, 17);
  EXPECT_EQ(got.camera.intrinsics.height, 11);
  EXPECT_EQ(got.camera.intrinsics.fx, meta.camera.intrinsics.fx);
  EXPECT_EQ(got.camera.intrinsics.fy, meta.camera.intrinsics.fy);
  EXPECT_EQ(got.camera.intrinsics.cx, meta.camera.intrinsics.cx);
  EXPECT_EQ(got.camera.intrinsics.cy, meta.camera.intrinsics.cy);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_EQ(got.camera.worldFromCamera[c][r], meta.camera.worldFromCamera[c][r]);
  EXPECT_EQ(got.sceneName, meta.sceneName);
  EXPECT_EQ(got.sceneSeed, meta.sceneSeed);
  EXPECT_EQ(got.frameIndex, 42);
  EXPECT_EQ(got.timeS, meta.timeS);

  ExrReader exr(path("f.exr"));
  EXPECT_EQ(exr.requireString("conventions"), conventionsText());
  EXPECT_EQ(exr.requireString("warpcheckVersion"), WARPCHECK_VERSION);
  // The translation sits in Imath's row 3 (row-vector layout) = glm's column 3.
  EXPECT_EQ(exr.requireMatrix("worldFromCamera")[3][0], 12.5);
}

TEST_F(ExrIoTest, DepthOnlyFrameHasNoRgbOrNormals) {
  Frame in = makeFrame(8, 5, false);
  writeFrameExr(path("d.exr"), in, makeMeta(8, 5));
  const Frame out = readFrameExr(path("d.exr"));
  EXPECT_TRUE(out.rgb.empty());
  EXPECT_TRUE(out.normal.empty());
  ExrReader exr(path("d.exr"));
  EXPECT_FALSE(exr.hasChannel("R"));
  EXPECT_TRUE(exr.hasChannel("Z"));
  EXPECT_TRUE(exr.hasChannel("id"));
  EXPECT_TRUE(exr.hasChannel("object"));  // depth-only frames carry it too
  for (size_t k = 0; k < in.depth.size(); ++k) EXPECT_EQ(out.depth[k], in.depth[k]);
  EXPECT_EQ(out.object, in.object);
}

// A frame without an object buffer (not from the renderer) is written with the terrain-only
// values (0 where there is depth, 0xFFFFFFFF on the sky), and read back as such.
TEST_F(ExrIoTest, ObjectChannelIsAlwaysWritten) {
  Frame in = makeFrame(9, 4, false);
  in.object.clear();
  writeFrameExr(path("o.exr"), in, makeMeta(9, 4));
  const Frame out = readFrameExr(path("o.exr"));
  ASSERT_EQ(out.object.size(), in.depth.size());
  for (size_t k = 0; k < in.depth.size(); ++k)
    EXPECT_EQ(out.object[k], std::isinf(in.depth[k]) ? 0xFFFFFFFFu : 0u) << k;
}

TEST_F(ExrIoTest, TruncatedFileIsInputError) {
  writeFrameExr(path("f.exr"), makeFrame(64, 48, true), makeMeta(64, 48));
  const auto size = fs::file_size(path("f.exr"));
  for (double keep : {0.0, 0.01, 0.3, 0.6, 0.95}) {
    fs::copy_file(path("f.exr"), path("t.exr"), fs::copy_options::overwrite_existing);
    fs::resize_file(path("t.exr"), uintmax_t(keep * double(size)));
    try {
      readFrameExr(path("t.exr"));
      ADD_FAILURE() << "truncated to " << keep << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path("t.exr"));
    }
  }
}

TEST_F(ExrIoTest, CorruptPixelDataIsInputError) {
  writeFrameExr(path("f.exr"), makeFrame(64, 48, true), makeMeta(64, 48));
  std::string bytes;
  {
    std::ifstream in(path("f.exr"), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Overwrite the second half (compressed pixel data) with garbage.
  for (size_t k = bytes.size() / 2; k < bytes.size(); ++k) bytes[k] = char(k * 131 + 7);
  writeFileAtomically(path("c.exr"), bytes);
  EXPECT_THROW(readFrameExr(path("c.exr")), InputError);
}

TEST_F(ExrIoTest, NotAnExrAndMissingFileAreInputErrors) {
  writeFileAtomically(path("text.exr"), "this is not an EXR file");
  EXPECT_THROW(readFrameExr(path("text.exr")), InputError);
  EXPECT_THROW(readFrameExr(path("missing.exr")), InputError);
}

TEST_F(ExrIoTest, MissingZIsInputErrorNamingTheChannel) {
  const std::vector<float> u(6, 1.0f);
  const ExrChannelOut channel{"flow.u", ExrSampleType::Float, u.data()};
  writeExrChannels(path("noz.exr"), 3, 2, {}, std::span(&channel, 1));
  try {
    readFrameExr(path("noz.exr"));
    FAIL() << "EXR without Z accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "channel Z");
  }
}

TEST_F(ExrIoTest, MetadataRequiredWhenAskedFor) {
  const std::vector<float> z(6, 2.0f);
  const ExrChannelOut channel{"Z", ExrSampleType::Float, z.data()};
  writeExrChannels(path("bare.exr"), 3, 2, {}, std::span(&channel, 1));
  EXPECT_NO_THROW(readFrameExr(path("bare.exr")));
  FrameMetadata meta;
  try {
    readFrameExr(path("bare.exr"), &meta);
    FAIL() << "frame without intrinsics accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "attribute intrinsics.fx");
  }
}

TEST_F(ExrIoTest, GenericChannelsAndAttributesRoundTrip) {
  const int w = 5, h = 3;
  std::vector<float> u(w * h), v(w * h);
  std::vector<uint32_t> mask(w * h);
  for (int k = 0; k < w * h; ++k) {
    u[k] = -1.5f * float(k);
    v[k] = std::nextafter(float(k), 100.0f);
    mask[k] = uint32_t(k % 5);
  }
  ExrAttributes attrs;
  attrs.ints["baseFrame"] = 3;
  attrs.doubles["p.Tz"] = -0.125;
  attrs.strings["note"] = "x";
  const std::vector<ExrChannelOut> out{{"flow.u", ExrSampleType::Float, u.data()},
                                       {"flow.v", ExrSampleType::Float, v.data()},
                                       {"mask", ExrSampleType::Uint, nullptr, mask.data()}};
  writeExrChannels(path("g.exr"), w, h, attrs, out);
  ExrReader exr(path("g.exr"));
  EXPECT_EQ(exr.width(), w);
  EXPECT_EQ(exr.height(), h);
  EXPECT_EQ(exr.requireInt("baseFrame"), 3);
  EXPECT_EQ(exr.requireDouble("p.Tz"), -0.125);
  EXPECT_FALSE(exr.findDouble("absent").has_value());
  EXPECT_THROW(exr.findInt("note"), InputError);  // present with another type
  std::vector<float> u2(w * h), v2(w * h);
  std::vector<uint32_t> m2(w * h);
  const std::vector<ExrChannelIn> in{
      {"flow.u", u2.data()}, {"flow.v", v2.data()}, {"mask", nullptr, m2.data()}};
  exr.read(in);
  EXPECT_EQ(u2, u);
  EXPECT_EQ(v2, v);
  EXPECT_EQ(m2, mask);
  const ExrChannelIn wrongType{"mask", u2.data()};
  EXPECT_THROW(exr.read(std::span(&wrongType, 1)), InputError);
}

TEST_F(ExrIoTest, PngPreviewOpensWithOpenImageIo) {
  for (bool shading : {true, false}) {
    const Frame f = makeFrame(20, 10, shading);
    writePngPreview(path("p.png"), f);
    auto in = OIIO::ImageInput::open(path("p.png"));
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.width, 20);
    EXPECT_EQ(spec.height, 10);
    EXPECT_EQ(spec.nchannels, 3);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::UINT8);
    in->close();
    EXPECT_EQ(fileCount(), 1u);
  }
}

TEST_F(ExrIoTest, UnwritableOutputIsInputErrorAndLeavesNothing) {
  const Frame f = makeFrame(4, 4, false);
  EXPECT_THROW(writeFrameExr(path("no_such_dir/f.exr"), f, makeMeta(4, 4)), InputError);
  EXPECT_THROW(writePngPreview(path("no_such_dir/f.png"), f), InputError);
  EXPECT_EQ(fileCount(), 0u);
}

TEST_F(ExrIoTest, AtomicOutputRemovesTemporaryWithoutCommit) {
  std::string temp;
  {
    AtomicOutput out(path("a.txt"));
    temp = out.tempPath();
    std::ofstream(temp) << "partial";
    EXPECT_TRUE(fs::exists(temp));
    EXPECT_EQ(fs::path(temp).parent_path(), dir_);
    EXPECT_EQ(fs::path(temp).extension(), ".txt");
  }
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_FALSE(fs::exists(path("a.txt")));
  writeFileAtomically(path("a.txt"), "complete");
  std::ifstream in(path("a.txt"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "complete");
  EXPECT_EQ(fileCount(), 1u);
}

}  // namespace
}  // namespace warpcheck
