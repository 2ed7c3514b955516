#include <warpcheck/raytrace/io/exr_io.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>

#include <warpcheck/raytrace/io/atomic_file.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/input_file.h>

namespace warpcheck {

namespace {

// Attribute names of the frame EXR contract (documented in exr_io.h).
constexpr const char* kFx = "intrinsics.fx";
constexpr const char* kFy = "intrinsics.fy";
constexpr const char* kCx = "intrinsics.cx";
constexpr const char* kCy = "intrinsics.cy";
constexpr const char* kWorldFromCamera = "worldFromCamera";
constexpr const char* kConventions = "conventions";
constexpr const char* kSceneName = "sceneName";
constexpr const char* kSceneSeed = "sceneSeed";
constexpr const char* kVersion = "warpcheckVersion";
constexpr const char* kFrameIndex = "frameIndex";
constexpr const char* kTimeS = "timeS";

/// OpenEXR's own header sanity check then rejects oversized data windows while the file is
/// opened, before it sizes any table from them (docs/design.md §8: no allocation from an unchecked
/// header size). The limit is process-wide; every warpcheck reader uses the same caps.
void installSizeLimits() {
  static std::once_flag once;
  std::call_once(once, [] {
    Imf::Header::setMaxImageSize(kMaxImageSide, kMaxImageSide);
    Imf::Header::setMaxTileSize(kMaxImageSide, kMaxImageSide);
  });
}

Imf::PixelType toImf(ExrSampleType t) {
  switch (t) {
    case ExrSampleType::Half:
      return Imf::HALF;
    case ExrSampleType::Float:
      return Imf::FLOAT;
    case ExrSampleType::Uint:
      return Imf::UINT;
  }
  return Imf::FLOAT;
}

const char* typeName(Imf::PixelType t) {
  switch (t) {
    case Imf::HALF:
      return "HALF";
    case Imf::FLOAT:
      return "FLOAT";
    case Imf::UINT:
      return "UINT";
    default:
      return "unknown";
  }
}

Imath::M44d toImath(const glm::dmat4& m) {
  Imath::M44d out;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out[c][r] = m[c][r];
  return out;
}

glm::dmat4 fromImath(const Imath::M44d& m) {
  glm::dmat4 out(1.0);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out[c][r] = m[c][r];
  return out;
}

/// The same rule as camera JSON poses (parseRigidRows): finite, last row (0,0,0,1), upper 3x3
/// orthonormal to 1e-6 with determinant +1.
bool isRigid(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1) return false;
  const glm::dmat3 rot(m);
  const glm::dmat3 e = glm::transpose(rot) * rot - glm::dmat3(1.0);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (std::abs(e[c][r]) > 1e-6) return false;
  return glm::determinant(rot) > 0;
}

void checkFrameBuffers(const Frame& f, const FrameMetadata& meta) {
  const size_t n = f.pixelCount();
  auto bad = [](const char* what) { throw RuntimeFailure(fmt::format("writeFrameExr: {}", what)); };
  if (f.width < 1 || f.height < 1) bad("empty frame");
  if (f.depth.size() != n) bad("depth buffer size does not match width x height");
  if (!f.rgb.empty() && f.rgb.size() != 3 * n) bad("rgb buffer size is not 3 x width x height");
  if (!f.normal.empty() && f.normal.size() != 3 * n) bad("normal buffer size is not 3 x pixels");
  if (!f.geomId.empty() && f.geomId.size() != n) bad("geomId buffer size does not match");
  if (!f.object.empty() && f.object.size() != n) bad("object buffer size does not match");
  if (f.mvU.size() != f.mvV.size() || (!f.mvU.empty() && f.mvU.size() != n))
    bad("motion vector buffer sizes do not match");
  if (meta.camera.intrinsics.width != f.width || meta.camera.intrinsics.height != f.height) {
    bad("frame size differs from the camera intrinsics");
  }
}

}  // namespace

std::vector<uint32_t> objectFromDepth(std::span<const float> depth) {
  std::vector<uint32_t> object(depth.size());
  for (size_t k = 0; k < depth.size(); ++k)
    object[k] = depth[k] == std::numeric_limits<float>::infinity() ? kNoGeometry : 0u;
  return object;
}

// ---- writing -------------------------------------------------------------------------------

void writeExrChannels(const std::string& path, int width, int height,
                      const ExrAttributes& attributes, std::span<const ExrChannelOut> channels) {
  if (width < 1 || height < 1) throw RuntimeFailure("writeExrChannels: empty image");
  AtomicOutput out(path);
  try {
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    // zlib level 1: on float channels (the worst-frame EXR's 17) deflate's deeper searches
    // find almost nothing: 10 % less CPU than OpenEXR's default level for 0.6 % more bytes
    // (docs/performance.md). Still ZIP, lossless, as docs/design.md specifies.
    header.zipCompressionLevel() = 1;
    for (const auto& [name, v] : attributes.doubles) header.insert(name, Imf::DoubleAttribute(v));
    for (const auto& [name, v] : attributes.ints) header.insert(name, Imf::IntAttribute(v));
    for (const auto& [name, v] : attributes.strings) header.insert(name, Imf::StringAttribute(v));
    for (const auto& [name, v] : attributes.matrices) {
      header.insert(name, Imf::M44dAttribute(toImath(v)));
    }
    for (const auto& [name, v] : attributes.vectors) {
      header.insert(name, Imf::V3dAttribute(Imath::V3d(v.x, v.y, v.z)));
    }
    Imf::FrameBuffer buffer;
    // OpenEXR does not convert FLOAT slices to HALF channels on write: convert here (Imath's
    // half(float) rounds to nearest even) into one contiguous plane per HALF channel.
    std::vector<std::vector<Imath::half>> halfPlanes;
    halfPlanes.reserve(channels.size());
    const size_t n = size_t(width) * size_t(height);
    for (const ExrChannelOut& c : channels) {
      header.channels().insert(c.name, Imf::Channel(toImf(c.fileType)));
      const bool isUint = c.fileType == ExrSampleType::Uint;
      const char* base =
          isUint ? reinterpret_cast<const char*>(c.uints) : reinterpret_cast<const char*>(c.floats);
      if (base == nullptr) {
        throw RuntimeFailure(fmt::format("writeExrChannels: no data for channel {}", c.name));
      }
      if (c.fileType == ExrSampleType::Half) {
        std::vector<Imath::half>& plane = halfPlanes.emplace_back(n);
        for (size_t k = 0; k < n; ++k) plane[k] = Imath::half(c.floats[k * c.stride]);
        buffer.insert(c.name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(plane.data()),
                                         sizeof(Imath::half), sizeof(Imath::half) * size_t(width)));
        continue;
      }
      const size_t sample = isUint ? sizeof(uint32_t) : sizeof(float);
      buffer.insert(c.name, Imf::Slice(isUint ? Imf::UINT : Imf::FLOAT, const_cast<char*>(base),
                                       sample * c.stride, sample * c.stride * size_t(width)));
    }
    {
      Imf::OutputFile file(out.tempPath().c_str(), header);
      file.setFrameBuffer(buffer);
      file.writePixels(height);
    }  // the destructor writes the line offset table: close before the rename
  } catch (const RuntimeFailure&) {
    throw;
  } catch (const std::exception& e) {
    throw RuntimeFailure(fmt::format("cannot write EXR {}: {}", path, e.what()));
  }
  out.commit();
}

void writeFrameExr(const std::string& path, const Frame& frame, const FrameMetadata& meta) {
  checkFrameBuffers(frame, meta);
  const Intrinsics& in = meta.camera.intrinsics;
  ExrAttributes attrs;
  attrs.doubles = {{kFx, in.fx}, {kFy, in.fy}, {kCx, in.cx}, {kCy, in.cy}, {kTimeS, meta.timeS}};
  attrs.ints = {{kFrameIndex, meta.frameIndex}};
  attrs.strings = {{kConventions, conventionsText()},
                   {kSceneName, meta.sceneName},
                   {kSceneSeed, std::to_string(meta.sceneSeed)},
                   {kVersion, WARPCHECK_VERSION}};
  attrs.matrices = {{kWorldFromCamera, meta.camera.worldFromCamera}};

  std::vector<ExrChannelOut> channels;
  channels.push_back({"Z", ExrSampleType::Float, frame.depth.data()});
  if (!frame.rgb.empty()) {
    for (int k = 0; k < 3; ++k) {
      channels.push_back(
          {std::string(1, "RGB"[k]), ExrSampleType::Half, frame.rgb.data() + k, nullptr, 3});
    }
  }
  if (!frame.normal.empty()) {
    for (int k = 0; k < 3; ++k) {
      channels.push_back({std::string("N.") + "XYZ"[k], ExrSampleType::Float,
                          frame.normal.data() + k, nullptr, 3});
    }
  }
  if (!frame.geomId.empty()) {
    channels.push_back({"id", ExrSampleType::Uint, nullptr, frame.geomId.data()});
  }
  // `object` is always written (docs/formats.md); a frame without the buffer (not from the
  // renderer) gets the terrain-only values from its depth.
  const std::vector<uint32_t> derived =
      frame.object.empty() ? objectFromDepth(frame.depth) : std::vector<uint32_t>{};
  channels.push_back({kObjectChannel, ExrSampleType::Uint, nullptr,
                      frame.object.empty() ? derived.data() : frame.object.data()});
  if (!frame.mvU.empty()) {
    channels.push_back({kMotionVectorU, ExrSampleType::Float, frame.mvU.data()});
    channels.push_back({kMotionVectorV, ExrSampleType::Float, frame.mvV.data()});
  }
  writeExrChannels(path, frame.width, frame.height, attrs, channels);
}

// ---- reading -------------------------------------------------------------------------------

struct ExrReader::Impl {
  std::string path;
  std::unique_ptr<Imf::InputFile> file;
  Imath::Box2i window;
  int width = 0, height = 0;

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(path, where, what);
  }

  template <typename Attr>
  const Attr* find(const std::string& name, const char* expected) const {
    const Imf::Header& h = file->header();
    const auto it = h.find(name);
    if (it == h.end()) return nullptr;
    const Imf::Attribute* a = &it.attribute();
    const Attr* typed = dynamic_cast<const Attr*>(a);
    if (typed == nullptr) {
      fail("attribute " + name, fmt::format("has type {}, expected {}", a->typeName(), expected));
    }
    return typed;
  }
};

ExrReader::ExrReader(const std::string& path, ExrReadRules rules)
    : impl_(std::make_unique<Impl>()) {
  installSizeLimits();
  impl_->path = path;
  // Headers are checked before anything is allocated, so no size cap; but a FIFO or device
  // must not reach OpenEXR (raytrace/io/input_file.h).
  if (const auto problem = inputFileProblem(path, kNoFileSizeCap)) impl_->fail("", *problem);
  try {
    impl_->file = std::make_unique<Imf::InputFile>(path.c_str());
  } catch (const std::exception& e) {
    impl_->fail("", fmt::format("cannot read EXR: {}", e.what()));
  }
  const Imf::Header& h = impl_->file->header();
  if (h.hasTileDescription() && !rules.tiled) {
    impl_->fail("header", "tiled EXR files are not supported");
  }
  // isComplete() is false when pixel data is missing (a truncated file).
  if (!impl_->file->isComplete()) impl_->fail("", "EXR file is incomplete (truncated pixel data)");
  const Imath::Box2i dw = h.dataWindow();
  if ((dw.min.x != 0 || dw.min.y != 0) && !rules.anyOrigin) {
    impl_->fail("dataWindow", fmt::format("origin ({}, {}) must be (0, 0)", dw.min.x, dw.min.y));
  }
  const long long w = (long long)dw.max.x - dw.min.x + 1;
  const long long hgt = (long long)dw.max.y - dw.min.y + 1;
  checkImageSize(path, "dataWindow width", w, "dataWindow height", hgt);
  impl_->window = dw;
  impl_->width = int(w);
  impl_->height = int(hgt);
}

ExrReader::ExrReader(ExrReader&&) noexcept = default;
ExrReader& ExrReader::operator=(ExrReader&&) noexcept = default;
ExrReader::~ExrReader() = default;

const std::string& ExrReader::path() const { return impl_->path; }
int ExrReader::width() const { return impl_->width; }
int ExrReader::height() const { return impl_->height; }

bool ExrReader::hasChannel(std::string_view name) const {
  return impl_->file->header().channels().findChannel(std::string(name)) != nullptr;
}

std::optional<ExrChannelInfo> ExrReader::findChannel(std::string_view name) const {
  const Imf::Channel* ch = impl_->file->header().channels().findChannel(std::string(name));
  if (ch == nullptr) return std::nullopt;
  ExrChannelInfo info;
  info.type = ch->type == Imf::UINT   ? ExrSampleType::Uint
              : ch->type == Imf::HALF ? ExrSampleType::Half
                                      : ExrSampleType::Float;
  info.subsampled = ch->xSampling != 1 || ch->ySampling != 1;
  return info;
}

std::vector<std::string> ExrReader::channelNames() const {
  std::vector<std::string> names;
  const Imf::ChannelList& list = impl_->file->header().channels();
  for (auto it = list.begin(); it != list.end(); ++it) names.emplace_back(it.name());
  return names;
}

void ExrReader::read(std::span<const ExrChannelIn> channels) {
  const Imf::ChannelList& list = impl_->file->header().channels();
  Imf::FrameBuffer buffer;
  for (const ExrChannelIn& c : channels) {
    const Imf::Channel* ch = list.findChannel(c.name);
    if (ch == nullptr) impl_->fail("channel " + c.name, "missing required channel");
    if (ch->xSampling != 1 || ch->ySampling != 1) {
      impl_->fail("channel " + c.name, "subsampled channels are not supported");
    }
    const bool wantUint = c.uints != nullptr;
    if (wantUint != (ch->type == Imf::UINT)) {
      impl_->fail("channel " + c.name, fmt::format("has type {}, expected {}", typeName(ch->type),
                                                   wantUint ? "UINT" : "HALF or FLOAT"));
    }
    char* base = wantUint ? reinterpret_cast<char*>(c.uints) : reinterpret_cast<char*>(c.floats);
    if (base == nullptr) throw RuntimeFailure("ExrReader::read: no destination for " + c.name);
    const size_t sample = wantUint ? sizeof(uint32_t) : sizeof(float);
    // Slice::Make offsets the base pointer so that the data window's origin lands on sample 0.
    buffer.insert(c.name,
                  Imf::Slice::Make(wantUint ? Imf::UINT : Imf::FLOAT, base, impl_->window,
                                   sample * c.stride, sample * c.stride * size_t(impl_->width)));
  }
  try {
    impl_->file->setFrameBuffer(buffer);
    impl_->file->readPixels(impl_->window.min.y, impl_->window.max.y);
  } catch (const std::exception& e) {
    impl_->fail("", fmt::format("corrupt or truncated EXR pixel data: {}", e.what()));
  }
}

std::optional<double> ExrReader::findDouble(const std::string& name) const {
  // Accept float attributes too: other tools often write single precision.
  if (const auto* a = impl_->file->header().findTypedAttribute<Imf::FloatAttribute>(name)) {
    return double(a->value());
  }
  const auto* a = impl_->find<Imf::DoubleAttribute>(name, "double");
  if (a == nullptr) return std::nullopt;
  return a->value();
}

std::optional<int> ExrReader::findInt(const std::string& name) const {
  const auto* a = impl_->find<Imf::IntAttribute>(name, "int");
  if (a == nullptr) return std::nullopt;
  return a->value();
}

std::optional<std::string> ExrReader::findString(const std::string& name) const {
  const auto* a = impl_->find<Imf::StringAttribute>(name, "string");
  if (a == nullptr) return std::nullopt;
  return a->value();
}

std::optional<glm::dmat4> ExrReader::findMatrix(const std::string& name) const {
  const auto* a = impl_->find<Imf::M44dAttribute>(name, "m44d");
  if (a == nullptr) return std::nullopt;
  return fromImath(a->value());
}

std::optional<glm::dvec3> ExrReader::findVector(const std::string& name) const {
  const auto* a = impl_->find<Imf::V3dAttribute>(name, "v3d");
  if (a == nullptr) return std::nullopt;
  const Imath::V3d& v = a->value();
  return glm::dvec3(v.x, v.y, v.z);
}

namespace {
template <typename T>
T required(const std::optional<T>& v, const std::string& path, const std::string& name) {
  if (!v) throw InputError(path, "attribute " + name, "missing required attribute");
  return *v;
}
}  // namespace

double ExrReader::requireDouble(const std::string& name) const {
  return required(findDouble(name), path(), name);
}
int ExrReader::requireInt(const std::string& name) const {
  return required(findInt(name), path(), name);
}
std::string ExrReader::requireString(const std::string& name) const {
  return required(findString(name), path(), name);
}
glm::dmat4 ExrReader::requireMatrix(const std::string& name) const {
  return required(findMatrix(name), path(), name);
}
glm::dvec3 ExrReader::requireVector(const std::string& name) const {
  return required(findVector(name), path(), name);
}

// ---- frame reading -------------------------------------------------------------------------

namespace {

FrameMetadata readFrameMetadata(const ExrReader& exr) {
  FrameMetadata meta;
  Intrinsics& in = meta.camera.intrinsics;
  in.width = exr.width();
  in.height = exr.height();
  auto focal = [&](const char* name) {
    const double f = exr.requireDouble(name);
    if (!std::isfinite(f) || !(f > 0)) {
      throw InputError(exr.path(), std::string("attribute ") + name,
                       fmt::format("{} must be a positive finite focal length", f));
    }
    return f;
  };
  auto finite = [&](const char* name) {
    const double v = exr.requireDouble(name);
    if (!std::isfinite(v)) {
      throw InputError(exr.path(), std::string("attribute ") + name, "value is not finite");
    }
    return v;
  };
  in.fx = focal(kFx);
  in.fy = focal(kFy);
  in.cx = finite(kCx);
  in.cy = finite(kCy);
  meta.camera.worldFromCamera = exr.requireMatrix(kWorldFromCamera);
  if (!isRigid(meta.camera.worldFromCamera)) {
    throw InputError(exr.path(), std::string("attribute ") + kWorldFromCamera,
                     "must be a finite rigid transform (rotation orthonormal to 1e-6, det +1, "
                     "last column (0, 0, 0, 1))");
  }
  meta.sceneName = exr.findString(kSceneName).value_or("");
  if (const auto seed = exr.findString(kSceneSeed)) {
    const char* end = seed->data() + seed->size();
    const auto [ptr, ec] = std::from_chars(seed->data(), end, meta.sceneSeed);
    if (ec != std::errc() || ptr != end || seed->empty()) {
      throw InputError(exr.path(), std::string("attribute ") + kSceneSeed,
                       fmt::format("\"{}\" is not an unsigned 64-bit decimal integer", *seed));
    }
  }
  meta.frameIndex = exr.findInt(kFrameIndex).value_or(-1);
  meta.timeS = exr.findDouble(kTimeS).value_or(0.0);
  return meta;
}

/// Both or none of a channel triple (R,G,B or N.X,N.Y,N.Z).
bool hasTriple(const ExrReader& exr, const char* a, const char* b, const char* c) {
  const int count = int(exr.hasChannel(a)) + int(exr.hasChannel(b)) + int(exr.hasChannel(c));
  if (count != 0 && count != 3) {
    throw InputError(exr.path(), fmt::format("channels {},{},{}", a, b, c),
                     "give all three channels or none");
  }
  return count == 3;
}

}  // namespace

Frame readFrameExr(const std::string& path, FrameMetadata* meta) {
  ExrReader exr(path);
  if (!exr.hasChannel("Z")) throw InputError(path, "channel Z", "missing required depth channel");
  // Validate everything in the header before allocating the pixel buffers.
  FrameMetadata parsed;
  if (meta != nullptr) parsed = readFrameMetadata(exr);
  const bool hasRgb = hasTriple(exr, "R", "G", "B");
  const bool hasNormal = hasTriple(exr, "N.X", "N.Y", "N.Z");
  const bool hasId = exr.hasChannel("id");
  const bool hasObject = exr.hasChannel(kObjectChannel);

  Frame frame;
  frame.width = exr.width();
  frame.height = exr.height();
  const size_t n = frame.pixelCount();
  frame.depth.resize(n);
  frame.geomId.assign(n, kNoGeometry);
  std::vector<ExrChannelIn> channels{{"Z", frame.depth.data()}};
  if (hasRgb) {
    frame.rgb.resize(3 * n);
    for (int k = 0; k < 3; ++k)
      channels.push_back({std::string(1, "RGB"[k]), frame.rgb.data() + k, nullptr, 3});
  }
  if (hasNormal) {
    frame.normal.resize(3 * n);
    for (int k = 0; k < 3; ++k) {
      channels.push_back({std::string("N.") + "XYZ"[k], frame.normal.data() + k, nullptr, 3});
    }
  }
  if (hasId) channels.push_back({"id", nullptr, frame.geomId.data()});
  if (hasObject) {
    frame.object.resize(n);
    channels.push_back({kObjectChannel, nullptr, frame.object.data()});
  }
  if (exr.hasChannel(kMotionVectorU) || exr.hasChannel(kMotionVectorV)) {
    frame.mvU.resize(n);
    frame.mvV.resize(n);
    channels.push_back({kMotionVectorU, frame.mvU.data()});
    channels.push_back({kMotionVectorV, frame.mvV.data()});
  }
  exr.read(channels);
  if (!hasObject) frame.object = objectFromDepth(frame.depth);
  if (meta != nullptr) *meta = std::move(parsed);
  return frame;
}

}  // namespace warpcheck
