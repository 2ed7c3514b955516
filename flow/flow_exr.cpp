// The warpcheck flow EXR (docs/design.md §5) on top of the shared EXR code (raytrace/io/exr_io.h), so
// flow and frame EXRs share one reader and writer: the same size caps, corrupt-file handling and
// atomic writes. What is flow-specific lives here: the channel and attribute names, model
// channels and the mask classes.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <set>
#include <stdexcept>

#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/flow/flow_formats.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck::flowio {

namespace {

void checkModelName(const std::string& name, const std::string& path) {
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  if (!ok)
    throw std::invalid_argument(
        fmt::format("{}: flow model name '{}' must be non-empty [A-Za-z0-9_-]", path, name));
}

std::string modelChannel(const std::string& model, char component) {
  return fmt::format("flow.{}.{}", model, component);
}

void requireFlowChannel(const ExrReader& exr, const std::string& channel) {
  const std::optional<ExrChannelInfo> c = exr.findChannel(channel);
  if (!c)
    throw InputError(
        exr.path(), "channels",
        fmt::format("missing channel '{}' (flow EXR contract, docs/design.md §5)", channel));
  if (c->type == ExrSampleType::Uint)
    throw InputError(exr.path(), "channels/" + channel, "must be FLOAT (or HALF), found UINT");
  if (c->subsampled)
    throw InputError(exr.path(), "channels/" + channel, "subsampled channels are not supported");
}

template <class T>
T requireAttribute(const std::optional<T>& value, const ExrReader& exr, const char* attr,
                   const char* type) {
  if (!value)
    throw InputError(
        exr.path(), attr,
        fmt::format("missing {} header attribute (flow EXR contract, docs/design.md §5)", type));
  return *value;
}

/// Model names from `flow.<model>.u/.v` channels; an unpaired component is an error.
std::vector<std::string> listModels(const ExrReader& exr) {
  std::vector<std::string> models;
  for (const std::string& channel : exr.channelNames()) {
    if (channel.size() <= 7 || channel.rfind("flow.", 0) != 0) continue;
    const char component = channel.back();
    if (channel[channel.size() - 2] != '.' || (component != 'u' && component != 'v')) continue;
    const std::string model = channel.substr(5, channel.size() - 7);
    const std::string other = modelChannel(model, component == 'u' ? 'v' : 'u');
    if (!exr.hasChannel(other))
      throw InputError(exr.path(), "channels",
                       fmt::format("channel '{}' has no partner '{}'", channel, other));
    if (component == 'u') models.push_back(model);
  }
  return models;
}

/// The object channel of a field without one: 0xFFFFFFFF where the mask says Sky, else 0.
std::vector<uint32_t> objectFromMask(const FlowField& gt) {
  std::vector<uint32_t> object(gt.pixelCount(), 0u);
  for (size_t k = 0; k < gt.mask.size(); ++k)
    if (gt.mask[k] == uint8_t(PixelClass::Sky)) object[k] = 0xFFFFFFFFu;
  return object;
}

}  // namespace

namespace {

/// The moving-objects channels (scene flow, backward flow and its mask) when set; returns the
/// backward mask widened to UINT, which `channels` points into.
std::vector<uint32_t> addMotionChannels(const FlowExrContent& content, const std::string& path,
                                        std::vector<ExrChannelOut>& channels) {
  const size_t n = content.gt.pixelCount();
  const std::vector<float>* sceneFlow[3] = {&content.sceneFlowX, &content.sceneFlowY,
                                            &content.sceneFlowZ};
  if (!content.sceneFlowX.empty()) {
    for (int k = 0; k < 3; ++k) {
      if (sceneFlow[k]->size() != n)
        throw std::invalid_argument(fmt::format("{}: scene flow has {} values for {} pixels", path,
                                                sceneFlow[k]->size(), n));
      channels.push_back({kSceneFlowChannels[k], ExrSampleType::Float, sceneFlow[k]->data()});
    }
  }
  const FlowField& b = content.backward;
  if (b.u.empty()) return {};
  if (b.u.size() != n || b.v.size() != n || b.mask.size() != n)
    throw std::invalid_argument(fmt::format("{}: backward flow is {}x{}, ground truth {}x{}",
                                            path, b.width, b.height, content.gt.width,
                                            content.gt.height));
  channels.push_back({kBackwardU, ExrSampleType::Float, b.u.data()});
  channels.push_back({kBackwardV, ExrSampleType::Float, b.v.data()});
  std::vector<uint32_t> mask32(b.mask.begin(), b.mask.end());
  channels.push_back({kBackwardMask, ExrSampleType::Uint, nullptr, mask32.data()});
  return mask32;
}

/// Reads the moving-objects channels present in `exr` into `content` (gt already sized).
void readMotionChannels(ExrReader& exr, const std::string& path, FlowExrContent& content) {
  const FlowField& gt = content.gt;
  const size_t n = gt.pixelCount();
  std::vector<ExrChannelIn> channels;
  if (exr.hasChannel(kSceneFlowChannels[0])) {
    std::vector<float>* sceneFlow[3] = {&content.sceneFlowX, &content.sceneFlowY,
                                        &content.sceneFlowZ};
    for (int k = 0; k < 3; ++k) {
      requireFlowChannel(exr, kSceneFlowChannels[k]);
      sceneFlow[k]->assign(n, 0.0f);
      channels.push_back({kSceneFlowChannels[k], sceneFlow[k]->data()});
    }
  }
  std::vector<uint32_t> mask32;
  const bool backward = exr.hasChannel(kBackwardU);
  if (backward) {
    requireFlowChannel(exr, kBackwardU);
    requireFlowChannel(exr, kBackwardV);
    const std::optional<ExrChannelInfo> mask = exr.findChannel(kBackwardMask);
    if (!mask || mask->type != ExrSampleType::Uint || mask->subsampled)
      throw InputError(path, std::string("channels/") + kBackwardMask,
                       "must be a full-resolution UINT channel beside backward.u/.v");
    content.backward.allocate(gt.width, gt.height, WithMask::kYes);
    mask32.assign(n, 0);
    channels.push_back({kBackwardU, content.backward.u.data()});
    channels.push_back({kBackwardV, content.backward.v.data()});
    channels.push_back({kBackwardMask, nullptr, mask32.data()});
  }
  if (channels.empty()) return;
  exr.read(channels);
  for (size_t k = 0; k < mask32.size(); ++k) {
    if (mask32[k] > uint32_t(PixelClass::Sky))
      throw InputError(path, kBackwardMask,
                       fmt::format("pixel ({}, {}) has class {}; classes are 0..4 (docs/design.md §5)",
                                   k % gt.width, k / gt.width, mask32[k]));
    content.backward.mask[k] = uint8_t(mask32[k]);
  }
}

}  // namespace

void writeFlowExr(const std::string& path, const FlowExrContent& content, FlowExrMotion motion) {
  const FlowField& gt = content.gt;
  checkWritable(gt, path);
  ExrAttributes attributes;
  attributes.strings = {{kAttrConventions, conventionsText()}, {kAttrVersion, WARPCHECK_VERSION}};
  if (motion == FlowExrMotion::Write) {
    // OpenEXR has no six-double attribute: p and p0 are stored as T and Omega halves (flow_io.h).
    const auto& p = content.p;
    const auto& p0 = content.p0;
    attributes.ints = {{kAttrBaseFrame, content.base}, {kAttrTargetFrame, content.target}};
    attributes.vectors = {{kAttrPT, {p[0], p[1], p[2]}},
                          {kAttrPOmega, {p[3], p[4], p[5]}},
                          {kAttrP0T, {p0[0], p0[1], p0[2]}},
                          {kAttrP0Omega, {p0[3], p0[4], p0[5]}}};
  }
  std::vector<ExrChannelOut> channels{{kFlowChannelU, ExrSampleType::Float, gt.u.data()},
                                      {kFlowChannelV, ExrSampleType::Float, gt.v.data()}};
  const std::vector<uint32_t> mask32(gt.mask.begin(), gt.mask.end());
  if (!mask32.empty()) {
    channels.push_back({kMaskChannel, ExrSampleType::Uint, nullptr, mask32.data()});
  }
  // Ground truth (with its motion) always carries `object`; a bare flow file only if given.
  if (!content.object.empty() && content.object.size() != gt.pixelCount())
    throw std::invalid_argument(fmt::format("{}: object channel has {} values for {} pixels", path,
                                            content.object.size(), gt.pixelCount()));
  const std::vector<uint32_t> derived =
      content.object.empty() && motion == FlowExrMotion::Write ? objectFromMask(gt)
                                                               : std::vector<uint32_t>{};
  const uint32_t* object = content.object.empty() ? derived.data() : content.object.data();
  if (!content.object.empty() || motion == FlowExrMotion::Write)
    channels.push_back({kFlowObjectChannel, ExrSampleType::Uint, nullptr, object});
  const std::vector<uint32_t> backwardMask32 = addMotionChannels(content, path, channels);
  std::set<std::string> seen;
  for (const auto& [model, field] : content.models) {
    checkModelName(model, path);
    if (field.width != gt.width || field.height != gt.height || field.u.size() != gt.pixelCount() ||
        field.v.size() != gt.pixelCount())
      throw std::invalid_argument(fmt::format("{}: flow model '{}' is {}x{}, ground truth {}x{}",
                                              path, model, field.width, field.height, gt.width,
                                              gt.height));
    // Model names cannot contain '.', so their channels never collide with flow.u/.v or mask.
    if (!seen.insert(model).second)
      throw std::invalid_argument(fmt::format("{}: flow model '{}' given twice", path, model));
    channels.push_back({modelChannel(model, 'u'), ExrSampleType::Float, field.u.data()});
    channels.push_back({modelChannel(model, 'v'), ExrSampleType::Float, field.v.data()});
  }
  writeExrChannels(path, gt.width, gt.height, attributes, channels);
}

FlowExrContent readFlowExr(const std::string& path, const FlowExrRequest& request) {
  fileSizeOf(path);  // a clear message for a missing file
  // Flow EXRs may come from other tools: accept any data window origin and tiled files.
  ExrReadRules rules;
  rules.anyOrigin = true;
  rules.tiled = true;
  ExrReader exr(path, rules);

  FlowExrContent content;
  content.conventions = exr.findString(kAttrConventions).value_or("");
  content.version = exr.findString(kAttrVersion).value_or("");
  if (request.motion) {
    content.base = requireAttribute(exr.findInt(kAttrBaseFrame), exr, kAttrBaseFrame, "int");
    content.target = requireAttribute(exr.findInt(kAttrTargetFrame), exr, kAttrTargetFrame, "int");
    const auto sixFrom = [&](const char* tName, const char* omegaName) {
      const glm::dvec3 t = requireAttribute(exr.findVector(tName), exr, tName, "V3d");
      const glm::dvec3 w = requireAttribute(exr.findVector(omegaName), exr, omegaName, "V3d");
      return std::array<double, 6>{t.x, t.y, t.z, w.x, w.y, w.z};
    };
    content.p = sixFrom(kAttrPT, kAttrPOmega);
    content.p0 = sixFrom(kAttrP0T, kAttrP0Omega);
  }

  const bool gtChannels = request.model.empty();
  const std::string uName = gtChannels ? kFlowChannelU : modelChannel(request.model, 'u');
  const std::string vName = gtChannels ? kFlowChannelV : modelChannel(request.model, 'v');
  if (!gtChannels && !exr.hasChannel(uName)) {
    std::string available;
    for (const std::string& m : listModels(exr)) available += (available.empty() ? "" : ", ") + m;
    throw InputError(
        path, "channels",
        fmt::format("no flow model '{}' (channels '{}', '{}'); models in the file: {}",
                    request.model, uName, vName, available.empty() ? "none" : available));
  }
  requireFlowChannel(exr, uName);
  requireFlowChannel(exr, vName);
  const std::optional<ExrChannelInfo> mask =
      gtChannels ? exr.findChannel(kMaskChannel) : std::nullopt;
  if (mask && (mask->type != ExrSampleType::Uint || mask->subsampled))
    throw InputError(path, std::string("channels/") + kMaskChannel,
                     "must be a full-resolution UINT channel");
  const std::optional<ExrChannelInfo> object =
      gtChannels ? exr.findChannel(kFlowObjectChannel) : std::nullopt;
  if (object && (object->type != ExrSampleType::Uint || object->subsampled))
    throw InputError(path, std::string("channels/") + kFlowObjectChannel,
                     "must be a full-resolution UINT channel");
  std::vector<std::string> models;
  if (request.allModels) {
    models = listModels(exr);
    for (const std::string& m : models) {
      requireFlowChannel(exr, modelChannel(m, 'u'));
      requireFlowChannel(exr, modelChannel(m, 'v'));
    }
  }

  // All checks passed: allocate.
  FlowField& gt = content.gt;
  gt.allocate(exr.width(), exr.height(), WithMask::kNo);
  std::vector<ExrChannelIn> channels{{uName, gt.u.data()}, {vName, gt.v.data()}};
  std::vector<uint32_t> mask32;
  if (mask) {
    mask32.assign(gt.pixelCount(), 0);
    channels.push_back({kMaskChannel, nullptr, mask32.data()});
  }
  if (object) {
    content.object.assign(gt.pixelCount(), 0u);
    channels.push_back({kFlowObjectChannel, nullptr, content.object.data()});
  }
  content.models.reserve(models.size());
  for (const std::string& m : models) {
    FlowField& field = content.models.emplace_back(m, FlowField{}).second;
    field.allocate(exr.width(), exr.height(), WithMask::kNo);
    channels.push_back({modelChannel(m, 'u'), field.u.data()});
    channels.push_back({modelChannel(m, 'v'), field.v.data()});
  }
  exr.read(channels);

  if (mask) {
    gt.mask.resize(gt.pixelCount());
    for (size_t k = 0; k < mask32.size(); ++k) {
      if (mask32[k] > uint32_t(PixelClass::Sky))
        throw InputError(path, kMaskChannel,
                         fmt::format("pixel ({}, {}) has class {}; classes are 0..4 (docs/design.md §5)",
                                     k % gt.width, k / gt.width, mask32[k]));
      gt.mask[k] = uint8_t(mask32[k]);
    }
  }
  if (!object && gtChannels) content.object = objectFromMask(gt);
  if (gtChannels) readMotionChannels(exr, path, content);
  return content;
}

}  // namespace warpcheck::flowio
