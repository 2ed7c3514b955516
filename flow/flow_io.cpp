// Flow file I/O: the dispatcher. Each format lives in its own file (flow_exr.cpp, flow_flo.cpp,
// flow_kitti.cpp, flow_npy.cpp, flow_pfm.cpp); this file only chooses one by extension.
#include <warpcheck/flow/flow_io.h>

#include <fmt/format.h>

#include <warpcheck/raytrace/io/file_extension.h>
#include <warpcheck/flow/flow_formats.h>
#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

[[noreturn]] void unsupportedExtension(const std::string& path, const std::string& ext) {
  throw InputError(
      path, "extension",
      fmt::format("unsupported flow format '{}'; expected .exr, .flo, .png (KITTI), .npy or .pfm",
                  ext));
}

}  // namespace

void writeFlowExr(const std::string& path, const FlowExrContent& content) {
  flowio::writeFlowExr(path, content, flowio::FlowExrMotion::Write);
}

FlowExrContent readFlowExr(const std::string& path) {
  flowio::FlowExrRequest request;
  request.allModels = true;
  request.motion = true;
  return flowio::readFlowExr(path, request);
}

FlowField readFlowFile(const std::string& path, const std::string& exrModel) {
  const std::string ext = lowerExtension(path);
  if (ext == ".exr") {
    flowio::FlowExrRequest request;
    request.model = exrModel;
    return flowio::readFlowExr(path, request).gt;
  }
  if (!exrModel.empty())
    throw InputError(path, "model",
                     fmt::format("model '{}' can only be chosen in a flow EXR", exrModel));
  if (ext == ".flo") return readFlo(path);
  if (ext == ".png") return readKittiPng(path);
  if (ext == ".npy") return readNpy(path);
  if (ext == ".pfm") return readPfm(path);
  unsupportedExtension(path, ext);
}

void writeFlowFile(const std::string& path, const FlowField& flow) {
  const std::string ext = lowerExtension(path);
  if (ext == ".exr") {
    FlowExrContent content;
    content.gt = flow;
    flowio::writeFlowExr(path, content, flowio::FlowExrMotion::Omit);
  } else if (ext == ".flo") {
    writeFlo(path, flow);
  } else if (ext == ".png") {
    writeKittiPng(path, flow);
  } else if (ext == ".npy") {
    writeNpy(path, flow);
  } else if (ext == ".pfm") {
    writePfm(path, flow);
  } else {
    unsupportedExtension(path, ext);
  }
}

}  // namespace warpcheck
