// Flow file I/O (docs/design.md §5, §8): round trips of every format through real files, unknown-flow
// handling, the flow EXR contract, and malformed headers rejected with an InputError naming the
// file — before any large allocation (checked with a counting global operator new).
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include "test_files.h"
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/input_error.h>

// ---- largest single allocation, to prove headers are checked before allocating ---------------

namespace {
std::atomic<size_t> gLargestAllocation{0};
}  // namespace

void* operator new(size_t size) {
  size_t seen = gLargestAllocation.load(std::memory_order_relaxed);
  while (size > seen && !gLargestAllocation.compare_exchange_weak(seen, size)) {
  }
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t size) { return operator new(size); }
// noinline: GCC otherwise sees free() paired with operator new and warns (-Wmismatched-new-delete).
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, size_t) noexcept { std::free(p); }

// OpenImageIO 2.4's PNG read callback builds an error string with ImageInput::geterror() and
// libpng then longjmps over its destructor: one short string leaks inside the library per
// truncated PNG. Not ours to fix; suppressed for LeakSanitizer (asan preset) in this binary.
// (Without frame pointers in the library the leak's stack ends at geterror, hence this frame.)
extern "C" const char* __lsan_default_suppressions() {
  return "leak:OpenImageIO_v2_4::ImageInput::geterror\n";
}

namespace warpcheck {
namespace {

namespace fs = std::filesystem;

/// A rejected header may allocate its message, the header prefix (≤ 64 KiB + 12 for .npy) and
/// library bookkeeping, never a pixel buffer: 1 MiB is far below the smallest image in these
/// tests that claims ≥ 2^32 pixels, and above any header prefix.
constexpr size_t kMaxAllocationOnReject = size_t(1) << 20;
/// KITTI stores flow·64 rounded to the nearest integer: error ≤ 1/128 px (+ float rounding).
constexpr double kKittiTol = 1.0 / 128 + 1e-6;

class FlowIoTest : public test::ScratchDirTest {
 protected:
  FlowIoTest() : ScratchDirTest("flow_io") {}
};

/// Deterministic flow with fractional, negative and tiny values (and -0) to exercise bit-exactness.
FlowField makeFlow(int width, int height, bool withMask) {
  FlowField flow;
  flow.allocate(width, height, withMask ? WithMask::kYes : WithMask::kNo);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const size_t k = size_t(j) * width + i;
      flow.u[k] = 0.37f * float(i) - 3.3f + 1e-3f * float(j);
      flow.v[k] = -0.61f * float(j) + 1.0f / float(3 + i);
      if (withMask) flow.mask[k] = uint8_t(k % 5);
    }
  if (flow.pixelCount() > 2) {
    flow.u[1] = -0.0f;
    flow.v[2] = 1e-38f;  // subnormal-adjacent: bit-exactness, not just value equality
  }
  return flow;
}

uint32_t bits(float f) { return std::bit_cast<uint32_t>(f); }

void expectBitExact(const FlowField& expected, const FlowField& actual) {
  ASSERT_EQ(expected.width, actual.width);
  ASSERT_EQ(expected.height, actual.height);
  ASSERT_EQ(actual.u.size(), expected.pixelCount());
  ASSERT_EQ(actual.v.size(), expected.pixelCount());
  for (size_t k = 0; k < expected.pixelCount(); ++k) {
    ASSERT_EQ(bits(expected.u[k]), bits(actual.u[k])) << "u at " << k;
    ASSERT_EQ(bits(expected.v[k]), bits(actual.v[k])) << "v at " << k;
  }
}

std::vector<uint8_t> fileBytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}
void putBytes(const std::string& p, const std::vector<uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}
void putText(const std::string& p, const std::string& text) {
  putBytes(p, std::vector<uint8_t>(text.begin(), text.end()));
}
void putU32LE(std::vector<uint8_t>& b, size_t at, uint32_t x) {
  for (int k = 0; k < 4; ++k) b[at + k] = uint8_t(x >> (8 * k));
}

/// magic + version + header length + space-padded dict + '\n' (numpy's layout, 64-byte aligned),
/// followed by `bodyBytes` zero bytes. Built as one string (vector::insert trips a GCC 12
/// -Warray-bounds false positive).
std::vector<uint8_t> npyBytes(int major, std::string dict, uint64_t bodyBytes) {
  const size_t prefix = major == 1 ? 10 : 12;
  dict.append(64 - (prefix + dict.size() + 1) % 64, ' ');
  dict += '\n';
  std::string all = std::string("\x93NUMPY", 6) + char(major) + '\0';
  for (size_t b = 0; b < prefix - 8; ++b) all += char((dict.size() >> (8 * b)) & 0xFF);
  all += dict;
  all.append(bodyBytes, '\0');
  return std::vector<uint8_t>(all.begin(), all.end());
}

/// Runs `read`, expects an InputError naming `file` whose message contains every `needle`, and
/// checks that nothing large was allocated on the way.
template <class Read>
void expectRejected(const std::string& file, Read read, std::vector<std::string> needles) {
  gLargestAllocation = 0;
  try {
    read();
    ADD_FAILURE() << "no InputError for " << file;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    const std::string message = e.what();
    EXPECT_NE(message.find(file), std::string::npos) << message;
    for (const std::string& needle : needles)
      EXPECT_NE(message.find(needle), std::string::npos) << "'" << needle << "' not in: " << message;
  }
  EXPECT_LT(gLargestAllocation.load(), kMaxAllocationOnReject) << file;
}

std::vector<std::string> dirEntries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// ---- round trips ---------------------------------------------------------------------------------

TEST_F(FlowIoTest, FloRoundTripIsBitExact) {
  const FlowField flow = makeFlow(7, 5, false);
  writeFlo(path("a.flo"), flow);
  expectBitExact(flow, readFlo(path("a.flo")));
  expectBitExact(flow, readFlowFile(path("a.flo")));
  EXPECT_EQ(fileBytes(path("a.flo")).size(), 12u + 7 * 5 * 8);
  EXPECT_EQ(dirEntries(dir_), std::vector<std::string>{"a.flo"});  // no temp file left behind
}

TEST_F(FlowIoTest, FloHeaderBytesAreMiddlebury) {
  const std::vector<uint8_t> bytes = encodeFlo(makeFlow(3, 2, false));
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "PIEH");
  EXPECT_EQ(bytes[4], 3);  // int32 width, little-endian
  EXPECT_EQ(bytes[8], 2);  // int32 height
}

TEST_F(FlowIoTest, FloUnknownFlowIsNanInMemoryAnd1e10OnDisk) {
  FlowField flow = makeFlow(4, 3, false);
  flow.u[0] = NAN;                       // only u unknown: the whole pixel is unknown
  flow.v[5] = INFINITY;
  flow.u[7] = 2e9f;                      // above the 1e9 threshold
  const std::vector<uint8_t> bytes = encodeFlo(flow);
  for (const size_t k : {0u, 5u, 7u}) {
    float u, v;
    std::memcpy(&u, bytes.data() + 12 + 8 * k, 4);
    std::memcpy(&v, bytes.data() + 12 + 8 * k + 4, 4);
    EXPECT_EQ(u, kFloUnknownValue) << k;
    EXPECT_EQ(v, kFloUnknownValue) << k;
  }
  writeFlo(path("u.flo"), flow);
  const FlowField back = readFlo(path("u.flo"));
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    const bool unknown = k == 0 || k == 5 || k == 7;
    EXPECT_EQ(std::isnan(back.u[k]), unknown) << k;
    EXPECT_EQ(std::isnan(back.v[k]), unknown) << k;
    if (!unknown) {
      EXPECT_EQ(bits(back.u[k]), bits(flow.u[k]));
    }
  }
}

TEST_F(FlowIoTest, FloReaderTreatsLargeValuesFromOtherWritersAsUnknown) {
  std::vector<uint8_t> bytes = encodeFlo(makeFlow(2, 1, false));
  putU32LE(bytes, 12 + 8 + 4, bits(-1.5e9f));  // v of pixel 1, below −1e9
  const FlowField flow = parseFlo(bytes, "mem.flo");
  EXPECT_FALSE(std::isnan(flow.u[0]));
  EXPECT_TRUE(std::isnan(flow.u[1]));
  EXPECT_TRUE(std::isnan(flow.v[1]));
}

TEST_F(FlowIoTest, NpyRoundTripIsBitExactIncludingNan) {
  FlowField flow = makeFlow(6, 4, false);
  flow.u[3] = NAN;
  writeNpy(path("a.npy"), flow);
  expectBitExact(flow, readNpy(path("a.npy")));
  expectBitExact(flow, readFlowFile(path("a.npy")));
  const std::vector<uint8_t> bytes = fileBytes(path("a.npy"));
  const size_t headerLength = bytes[8] | bytes[9] << 8;
  EXPECT_EQ((10 + headerLength) % 64, 0u);  // numpy's alignment
  EXPECT_EQ(bytes.size(), 10 + headerLength + 6 * 4 * 8);
}

/// An .npy as numpy 2.0 format would store it (version 2.0: 4-byte header length), written here
/// by hand; also exercises key order and the missing trailing comma.
TEST_F(FlowIoTest, NpyVersion2AndOtherKeyOrderAreRead) {
  const FlowField flow = makeFlow(3, 2, false);
  std::vector<uint8_t> bytes =
      npyBytes(2, "{'shape': (2, 3, 2), 'fortran_order': False, 'descr': '<f4'}", 0);
  for (size_t k = 0; k < flow.pixelCount(); ++k)
    for (const float f : {flow.u[k], flow.v[k]})
      for (int b = 0; b < 4; ++b) bytes.push_back(uint8_t(bits(f) >> (8 * b)));
  putBytes(path("v2.npy"), bytes);
  expectBitExact(flow, readNpy(path("v2.npy")));
}

TEST_F(FlowIoTest, PfmRoundTripIsBitExactAndBottomToTop) {
  const FlowField flow = makeFlow(5, 3, false);
  writePfm(path("a.pfm"), flow);
  expectBitExact(flow, readPfm(path("a.pfm")));
  expectBitExact(flow, readFlowFile(path("a.pfm")));
  const std::vector<uint8_t> bytes = fileBytes(path("a.pfm"));
  const std::string header = "PF\n5 3\n-1\n";
  ASSERT_EQ(std::string(bytes.begin(), bytes.begin() + header.size()), header);
  // The first stored pixel is the bottom-left one: (0, 2) → index 10.
  float firstU;
  std::memcpy(&firstU, bytes.data() + header.size(), 4);
  EXPECT_EQ(bits(firstU), bits(flow.u[10]));
}

TEST_F(FlowIoTest, PfmBigEndianIsRead) {
  // 2x1, positive scale = big-endian; pixels (u, v, 0): (1.5, -2), (0.25, 8).
  std::string text = "PF\n2 1\n1.0\n";
  std::vector<uint8_t> bytes(text.begin(), text.end());
  for (const float f : {1.5f, -2.0f, 0.0f, 0.25f, 8.0f, 0.0f})
    for (int b = 3; b >= 0; --b) bytes.push_back(uint8_t(bits(f) >> (8 * b)));
  const FlowField flow = parsePfm(bytes, "be.pfm");
  ASSERT_EQ(flow.width, 2);
  EXPECT_EQ(flow.u[0], 1.5f);
  EXPECT_EQ(flow.v[0], -2.0f);
  EXPECT_EQ(flow.u[1], 0.25f);
  EXPECT_EQ(flow.v[1], 8.0f);
}

TEST_F(FlowIoTest, KittiRoundTripWithinQuantisation) {
  FlowField flow = makeFlow(9, 4, false);
  flow.u[4] = NAN;   // invalid pixel
  flow.v[6] = -INFINITY;
  writeKittiPng(path("a.png"), flow);
  const FlowField back = readKittiPng(path("a.png"));
  ASSERT_EQ(back.width, 9);
  ASSERT_EQ(back.height, 4);
  EXPECT_TRUE(back.mask.empty());
  for (size_t k = 0; k < flow.pixelCount(); ++k) {
    if (k == 4 || k == 6) {
      EXPECT_TRUE(std::isnan(back.u[k]) && std::isnan(back.v[k])) << k;
      continue;
    }
    EXPECT_NEAR(back.u[k], flow.u[k], kKittiTol) << k;
    EXPECT_NEAR(back.v[k], flow.v[k], kKittiTol) << k;
    // Decoded values lie exactly on the 1/64 grid.
    EXPECT_EQ(back.u[k] * 64.0f, std::round(back.u[k] * 64.0f));
  }
  expectBitExact(back, readFlowFile(path("a.png")));
  EXPECT_EQ(dirEntries(dir_), std::vector<std::string>{"a.png"});
}

TEST_F(FlowIoTest, KittiChannelOrderIsUThenVThenValid) {
  FlowField flow;
  flow.allocate(2, 1, WithMask::kNo);
  flow.u = {1.0f, NAN};
  flow.v = {-0.5f, 0.0f};
  writeKittiPng(path("c.png"), flow);
  auto in = OIIO::ImageInput::open(path("c.png"));
  ASSERT_TRUE(in);
  std::vector<uint16_t> px(6);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT16, px.data()));
  EXPECT_EQ(px[0], 32768 + 64);  // R = u·64 + 2^15 (KITTI devkit)
  EXPECT_EQ(px[1], 32768 - 32);  // G = v
  EXPECT_EQ(px[2], 1);           // B = valid
  EXPECT_EQ(px[5], 0);           // invalid pixel
}

TEST_F(FlowIoTest, KittiClampsToRepresentableRange) {
  FlowField flow;
  flow.allocate(2, 1, WithMask::kNo);
  flow.u = {600.0f, -600.0f};
  flow.v = {511.99f, -512.0f};
  writeKittiPng(path("clamp.png"), flow);
  const FlowField back = readKittiPng(path("clamp.png"));
  EXPECT_EQ(back.u[0], 511.984375f);  // (65535 − 32768) / 64
  EXPECT_EQ(back.u[1], -512.0f);
  EXPECT_EQ(back.v[0], 511.984375f);
  EXPECT_EQ(back.v[1], -512.0f);
}

TEST_F(FlowIoTest, FlowExrContentRoundTrip) {
  FlowExrContent content;
  content.gt = makeFlow(8, 6, true);
  content.gt.u[9] = NAN;
  FlowField di = makeFlow(8, 6, false), lf = makeFlow(8, 6, false);
  for (float& x : di.u) x += 0.125f;
  for (float& x : lf.v) x -= 2.5f;
  content.models = {{"di", di}, {"lf-incremental", lf}};
  content.base = 12;
  content.target = 17;
  content.p = {0.1, -0.2, -3.5, 1e-3, -2e-4, 7e-5};
  content.p0 = {0.05, -0.1, -1.75, 5e-4, -1e-4, 3.5e-5};
  writeFlowExr(path("f.exr"), content);
  EXPECT_EQ(dirEntries(dir_), std::vector<std::string>{"f.exr"});

  const FlowExrContent back = readFlowExr(path("f.exr"));
  expectBitExact(content.gt, back.gt);
  EXPECT_EQ(back.gt.mask, content.gt.mask);
  ASSERT_EQ(back.models.size(), 2u);
  EXPECT_EQ(back.models[0].first, "di");
  EXPECT_EQ(back.models[1].first, "lf-incremental");
  expectBitExact(di, back.models[0].second);
  expectBitExact(lf, back.models[1].second);
  EXPECT_EQ(back.base, 12);
  EXPECT_EQ(back.target, 17);
  EXPECT_EQ(back.p, content.p);    // doubles stored as V3d: exact
  EXPECT_EQ(back.p0, content.p0);
  EXPECT_EQ(back.conventions, conventionsText());
  EXPECT_EQ(back.version, WARPCHECK_VERSION);

  const FlowField gtOnly = readFlowFile(path("f.exr"));
  expectBitExact(content.gt, gtOnly);
  EXPECT_EQ(gtOnly.mask, content.gt.mask);
  const FlowField diOnly = readFlowFile(path("f.exr"), "di");
  expectBitExact(di, diOnly);
  EXPECT_TRUE(diOnly.mask.empty());
}

TEST_F(FlowIoTest, FlowExrWithoutMaskOrMotionAttributes) {
  const FlowField flow = makeFlow(4, 4, false);
  writeFlowFile(path("plain.exr"), flow);
  const FlowField back = readFlowFile(path("plain.exr"));
  expectBitExact(flow, back);
  EXPECT_TRUE(back.mask.empty());
  // The full contract reader requires the frame/motion attributes and names the missing one.
  expectRejected(path("plain.exr"), [&] { readFlowExr(path("plain.exr")); }, {kAttrBaseFrame, "missing"});
  expectRejected(path("plain.exr"), [&] { readFlowFile(path("plain.exr"), "candidate"); },
                 {"no flow model 'candidate'", "none"});
}

TEST_F(FlowIoTest, WriteFlowFileDispatchesOnExtension) {
  const FlowField flow = makeFlow(3, 3, false);
  for (const std::string name : {"x.flo", "x.npy", "x.pfm", "X.FLO"}) {
    writeFlowFile(path(name), flow);
    expectBitExact(flow, readFlowFile(path(name)));
  }
  expectRejected(path("x.tiff"), [&] { writeFlowFile(path("x.tiff"), flow); }, {"extension", ".tiff"});
  putText(path("x.txt"), "hello");
  expectRejected(path("x.txt"), [&] { readFlowFile(path("x.txt")); }, {"unsupported flow format"});
  expectRejected(path("missing.flo"), [&] { readFlowFile(path("missing.flo")); },
                 {"does not exist"});
}

// ---- malformed input -----------------------------------------------------------------------------

std::vector<uint8_t> floHeader(uint32_t width, uint32_t height) {
  std::vector<uint8_t> bytes(12);
  putU32LE(bytes, 0, bits(kFloMagic));
  putU32LE(bytes, 4, width);
  putU32LE(bytes, 8, height);
  return bytes;
}

TEST_F(FlowIoTest, FloMalformedHeadersAreRejected) {
  const std::string p = path("bad.flo");
  const auto reject = [&](const std::vector<uint8_t>& bytes, std::vector<std::string> needles) {
    putBytes(p, bytes);
    expectRejected(p, [&] { readFlo(p); }, needles);
    expectRejected(p, [&] { parseFlo(bytes, p); }, needles);
  };
  std::vector<uint8_t> badMagic = encodeFlo(makeFlow(2, 2, false));
  badMagic[0] = 'X';
  reject(badMagic, {"magic", "PIEH"});
  reject(floHeader(0, 4), {"width", "value 0"});
  reject(floHeader(4, uint32_t(-3)), {"height", "-3"});
  reject(floHeader(1u << 30, 1u << 30), {"width", "1073741824"});
  reject(floHeader(16384, 16384), {"width*height", "268435456"});
  std::vector<uint8_t> truncated = encodeFlo(makeFlow(3, 2, false));
  truncated.resize(truncated.size() - 5);
  reject(truncated, {"body", "expected 48 bytes", "found 43", "truncated"});
  std::vector<uint8_t> trailing = encodeFlo(makeFlow(3, 2, false));
  trailing.push_back(0);
  reject(trailing, {"body", "trailing"});
  reject({'P', 'I'}, {"header", "needs 12"});
  reject({}, {"header"});
}

/// Header claiming 2^30 × 2^30 pixels (and a 4-byte body): rejected on the header, nothing large
/// allocated, for every format that has such a header.
TEST_F(FlowIoTest, HugeSizesAreRejectedBeforeAllocation) {
  const std::string pfm = path("huge.pfm");
  putText(pfm, "PF\n1073741824 1073741824\n-1\n\1\2\3\4");
  expectRejected(pfm, [&] { readPfm(pfm); }, {"width", "1073741824"});
  const std::string npy = path("huge.npy");
  putBytes(npy, npyBytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (1073741824, 1073741824, 2), }", 4));
  expectRejected(npy, [&] { readNpy(npy); }, {"shape", "1073741824"});
  // 99999999999999999999 overflows every integer type: still a clean rejection.
  putText(pfm, "PF\n99999999999999999999 1\n-1\n");
  expectRejected(pfm, [&] { readPfm(pfm); }, {"width"});
}

std::vector<uint8_t> npyWithDict(const std::string& dict, uint64_t bodyBytes) {
  return npyBytes(1, dict, bodyBytes);
}

TEST_F(FlowIoTest, NpyMalformedHeadersAreRejected) {
  const std::string p = path("bad.npy");
  const auto reject = [&](const std::vector<uint8_t>& bytes, std::vector<std::string> needles) {
    putBytes(p, bytes);
    expectRejected(p, [&] { readNpy(p); }, needles);
    expectRejected(p, [&] { parseNpy(bytes, p); }, needles);
  };
  const auto dict = [](const std::string& descr, const std::string& order, const std::string& shape) {
    return "{'descr': '" + descr + "', 'fortran_order': " + order + ", 'shape': " + shape + ", }";
  };
  reject(npyWithDict(dict("<f8", "False", "(2, 3, 2)"), 2 * 3 * 2 * 8), {"header/descr", "<f8"});
  reject(npyWithDict(dict(">f4", "False", "(2, 3, 2)"), 96), {"header/descr", ">f4"});
  reject(npyWithDict(dict("<f4", "True", "(2, 3, 2)"), 48), {"header/fortran_order", "Fortran"});
  reject(npyWithDict(dict("<f4", "False", "(2, 3, 3)"), 72), {"header/shape", "(2, 3, 3)"});
  reject(npyWithDict(dict("<f4", "False", "(6, 2)"), 48), {"header/shape", "(6, 2)"});
  reject(npyWithDict(dict("<f4", "False", "(0, 3, 2)"), 0), {"height", "value 0"});
  reject(npyWithDict(dict("<f4", "False", "(2, 3, 2)"), 47), {"body", "expected 48", "truncated"});
  reject(npyWithDict("{'descr': '<f4', 'shape': (2, 3, 2), }", 48), {"fortran_order"});
  reject(npyWithDict("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 2), 'x': 1}", 48),
         {"unexpected or repeated key 'x'"});
  reject(npyWithDict("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 2)}", 48),
         {"repeated"});
  reject(npyWithDict("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 2)} junk", 48), {"after"});
  reject(npyWithDict("{'descr': '<f4", 48), {"unterminated"});
  std::vector<uint8_t> wrongMagic = encodeNpy(makeFlow(2, 2, false));
  wrongMagic[1] = 'X';
  reject(wrongMagic, {"magic"});
  std::vector<uint8_t> v3 = encodeNpy(makeFlow(2, 2, false));
  v3[6] = 3;
  reject(v3, {"version", "3.0"});
  std::vector<uint8_t> longHeader = {0x93, 'N', 'U', 'M', 'P', 'Y', 2, 0, 0, 0, 0, 0x40};
  reject(longHeader, {"header length", "exceeds"});  // 1 GiB header length claimed
  std::vector<uint8_t> shortHeader = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, 100, 0, '{'};
  reject(shortHeader, {"truncated header"});
}

TEST_F(FlowIoTest, PfmMalformedHeadersAreRejected) {
  const std::string p = path("bad.pfm");
  const auto reject = [&](const std::string& text, std::vector<std::string> needles) {
    putText(p, text);
    expectRejected(p, [&] { readPfm(p); }, needles);
    const std::vector<uint8_t> bytes(text.begin(), text.end());
    expectRejected(p, [&] { parsePfm(bytes, p); }, needles);
  };
  reject("P6\n2 2\n255\n", {"identifier"});
  reject("garbage", {"identifier"});
  reject("Pf\n2 2\n-1\n" + std::string(16, '\0'), {"1-channel"});
  reject("PF\n0 2\n-1\n", {"width", "value 0"});
  reject("PF\n2 -2\n-1\n", {"height"});
  reject("PF\n2x 2\n-1\n", {"width", "'2x' is not an integer"});
  reject("PF\n2 2\n0\n" + std::string(48, '\0'), {"scale"});
  reject("PF\n2 2\nnan\n" + std::string(48, '\0'), {"scale"});
  reject("PF\n2 2\n-1\n" + std::string(47, '\0'), {"body", "expected 48", "found 47"});
  reject("PF\n2 2", {"height", "truncated"});
  reject("PF\n" + std::string(300, ' ') + "2 2\n-1\n", {"width", "256"});
}

TEST_F(FlowIoTest, KittiMalformedFilesAreRejected) {
  const auto writePng = [&](const std::string& p, int channels, OIIO::TypeDesc type) {
    auto out = OIIO::ImageOutput::create(p);
    ASSERT_TRUE(out);
    std::vector<uint16_t> px(size_t(4 * 3 * channels), 0);
    ASSERT_TRUE(out->open(p, OIIO::ImageSpec(4, 3, channels, type)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, px.data()));
    out->close();
  };
  writePng(path("8bit.png"), 3, OIIO::TypeDesc::UINT8);
  expectRejected(path("8bit.png"), [&] { readKittiPng(path("8bit.png")); }, {"bit depth", "16-bit"});
  writePng(path("rgba.png"), 4, OIIO::TypeDesc::UINT16);
  expectRejected(path("rgba.png"), [&] { readKittiPng(path("rgba.png")); }, {"channels", "4"});

  writeKittiPng(path("t.png"), makeFlow(64, 64, false));
  std::vector<uint8_t> bytes = fileBytes(path("t.png"));
  bytes.resize(bytes.size() / 2);
  putBytes(path("t.png"), bytes);
  expectRejected(path("t.png"), [&] { readKittiPng(path("t.png")); }, {});
  putText(path("g.png"), "not a png at all");
  expectRejected(path("g.png"), [&] { readFlowFile(path("g.png")); }, {});
}

TEST_F(FlowIoTest, ExrMalformedFilesAreRejected) {
  FlowExrContent content;
  content.gt = makeFlow(32, 32, true);
  writeFlowExr(path("ok.exr"), content);
  std::vector<uint8_t> bytes = fileBytes(path("ok.exr"));

  std::vector<uint8_t> truncated(bytes.begin(), bytes.begin() + bytes.size() / 2);
  putBytes(path("trunc.exr"), truncated);
  expectRejected(path("trunc.exr"), [&] { readFlowExr(path("trunc.exr")); }, {});
  putText(path("garbage.exr"), "this is not an EXR file at all");
  expectRejected(path("garbage.exr"), [&] { readFlowFile(path("garbage.exr")); }, {"EXR"});

  // Patch the dataWindow attribute to claim 2^30 rows: rejected before OpenEXR or we allocate.
  const std::string key = std::string("dataWindow") + '\0' + "box2i" + '\0';
  const auto at = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
  ASSERT_NE(at, bytes.end());
  const size_t maxY = size_t(at - bytes.begin()) + key.size() + 4 + 12;  // size, then xMin yMin xMax
  putU32LE(bytes, maxY, 1u << 30);
  putBytes(path("huge.exr"), bytes);
  expectRejected(path("huge.exr"), [&] { readFlowExr(path("huge.exr")); }, {});
}

TEST_F(FlowIoTest, ExrMaskOutsideClassesIsRejected) {
  const std::string p = path("mask.exr");
  Imf::Header header(2, 1);
  for (const char* c : {kFlowChannelU, kFlowChannelV}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  header.channels().insert(kMaskChannel, Imf::Channel(Imf::UINT));
  std::vector<float> u = {0, 0}, v = {0, 0};
  std::vector<uint32_t> mask = {4, 7};
  Imf::FrameBuffer fb;
  fb.insert(kFlowChannelU, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(u.data()), 4, 8));
  fb.insert(kFlowChannelV, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(v.data()), 4, 8));
  fb.insert(kMaskChannel, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(mask.data()), 4, 8));
  {
    Imf::OutputFile file(p.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(1);
  }
  expectRejected(p, [&] { readFlowFile(p); }, {"mask", "pixel (1, 0)", "class 7"});
}

}  // namespace
}  // namespace warpcheck
