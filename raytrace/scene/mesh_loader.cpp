#include <warpcheck/raytrace/scene/mesh_loader.h>

#include <assimp/DefaultLogger.hpp>
#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string_view>
#include <unordered_map>

#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/library_stderr.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/scene/mesh_file_access.h>

namespace warpcheck {

namespace {

namespace fs = std::filesystem;

/// The loader's one kind of failure; loadMesh turns it into the InputError naming the scene
/// file and the object's JSON path.
struct MeshProblem {
  std::string what;
};

[[noreturn]] void problem(std::string what) { throw MeshProblem{std::move(what)}; }

using namespace mesh_detail;

// ---------------------------------------------------------------------------------------------
// Geometry.

glm::dmat4 toGlm(const aiMatrix4x4& m) {
  glm::dmat4 out(1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[c][r] = double(m[r][c]);
  return out;
}

bool isFinite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

std::string nameOf(const aiString& s, std::string_view fallback) {
  return s.length > 0 ? std::string(s.C_Str()) : std::string(fallback);
}

std::string meshLabel(const aiScene& scene, unsigned index) {
  return fmt::format("mesh \"{}\" (#{})", nameOf(scene.mMeshes[index]->mName, ""), index);
}

struct Instance {
  unsigned meshIndex = 0;
  glm::dmat4 transform{1.0};  ///< file space, root to node
  std::string nodePath;       ///< "/root/child" for messages
};

void collectInstances(const aiScene& scene, const aiNode* node, const glm::dmat4& parent,
                      const std::string& parentPath, int depth, std::vector<Instance>& out) {
  if (node == nullptr) return;
  const std::string path = parentPath + "/" + nameOf(node->mName, "(unnamed)");
  if (depth > kMaxMeshNodeDepth) {
    problem(fmt::format("node \"{}\" is nested deeper than {} levels", path, kMaxMeshNodeDepth));
  }
  const glm::dmat4 transform = parent * toGlm(node->mTransformation);
  if (!isFinite(transform)) {
    problem(fmt::format("node \"{}\": its transform (times its parents') is not finite", path));
  }
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const unsigned m = node->mMeshes[k];
    if (m >= scene.mNumMeshes || scene.mMeshes[m] == nullptr) {
      problem(fmt::format("node \"{}\" refers to mesh #{} of {}", path, m, scene.mNumMeshes));
    }
    out.push_back({m, transform, path});
  }
  for (unsigned k = 0; k < node->mNumChildren; ++k) {
    collectInstances(scene, node->mChildren[k], transform, path, depth + 1, out);
  }
}

/// Counts of one assimp mesh after the checks.
struct MeshCheck {
  size_t triangles = 0;
  size_t dropped = 0;  ///< point, line (and any non-triangle) primitives
};

/// Checks one assimp mesh once (however many nodes instance it): indices in range, positions
/// and UVs finite, material index valid.
MeshCheck checkMesh(const aiScene& scene, unsigned index) {
  const aiMesh& mesh = *scene.mMeshes[index];
  MeshCheck check;
  if (mesh.mNumFaces > 0 && mesh.mFaces == nullptr) {
    problem(fmt::format("{}: {} faces without data", meshLabel(scene, index), mesh.mNumFaces));
  }
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3) {
      ++check.dropped;
      continue;
    }
    if (face.mIndices == nullptr)
      problem(fmt::format("{} face {}: no indices", meshLabel(scene, index), f));
    for (unsigned c = 0; c < 3; ++c) {
      if (face.mIndices[c] >= mesh.mNumVertices) {
        problem(fmt::format("{} face {}: index {} is out of range ({} vertices)",
                            meshLabel(scene, index), f, face.mIndices[c], mesh.mNumVertices));
      }
    }
    ++check.triangles;
  }
  if (check.triangles == 0) return check;
  if (mesh.mVertices == nullptr)
    problem(fmt::format("{}: no vertex positions", meshLabel(scene, index)));
  for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
    const aiVector3D& p = mesh.mVertices[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      problem(fmt::format("{} vertex {}: position ({}, {}, {}) is not finite",
                          meshLabel(scene, index), v, p.x, p.y, p.z));
    }
  }
  if (mesh.mTextureCoords[0] != nullptr) {
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& t = mesh.mTextureCoords[0][v];
      if (!std::isfinite(t.x) || !std::isfinite(t.y)) {
        problem(fmt::format("{} vertex {}: texture coordinate ({}, {}) is not finite",
                            meshLabel(scene, index), v, t.x, t.y));
      }
    }
  }
  if (mesh.mMaterialIndex >= scene.mNumMaterials && scene.mNumMaterials > 0) {
    problem(fmt::format("{}: material #{} of {}", meshLabel(scene, index), mesh.mMaterialIndex,
                        scene.mNumMaterials));
  }
  return check;
}

/// One assimp mesh's vertices as the parts hold them: the corners its triangles reference, each
/// distinct (position, UV) once — bit-equal ones merged, in order of first reference — and its
/// triangles re-indexed to them. (assimp's JoinIdenticalVertices does the same but compares
/// every attribute and takes four times as long as the whole import without it.)
struct Welded {
  std::vector<uint32_t> vertices;     ///< assimp vertex index of each kept vertex
  std::vector<glm::uvec3> triangles;  ///< indices into `vertices`
};

Welded weld(const aiMesh& mesh) {
  struct Key {
    std::array<uint32_t, 5> bits;
    bool operator==(const Key& o) const { return bits == o.bits; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = 0x9E3779B97F4A7C15ull;
      for (uint32_t b : k.bits) {  // SplitMix64's finaliser per word
        h ^= b;
        h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
        h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
        h ^= h >> 31;
      }
      return size_t(h);
    }
  };
  const auto bitsOf = [](float f) {
    uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    return b;
  };
  const aiVector3D* uvs = mesh.mTextureCoords[0];
  Welded w;
  std::vector<uint32_t> remap(mesh.mNumVertices, UINT32_MAX);
  std::unordered_map<Key, uint32_t, KeyHash> byKey;
  byKey.reserve(mesh.mNumVertices);
  w.triangles.reserve(mesh.mNumFaces);
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3) continue;
    glm::uvec3 t;
    for (int c = 0; c < 3; ++c) {
      const unsigned v = face.mIndices[c];  // < mNumVertices (checkMesh)
      if (remap[v] == UINT32_MAX) {
        const aiVector3D& p = mesh.mVertices[v];
        const Key key{{bitsOf(p.x), bitsOf(p.y), bitsOf(p.z), uvs ? bitsOf(uvs[v].x) : 0u,
                       uvs ? bitsOf(uvs[v].y) : 0u}};
        const auto [it, fresh] = byKey.emplace(key, uint32_t(w.vertices.size()));
        if (fresh) w.vertices.push_back(v);
        remap[v] = it->second;
      }
      t[c] = remap[v];
    }
    w.triangles.push_back(t);
  }
  return w;
}

// ---------------------------------------------------------------------------------------------
// Materials and textures.

/// The linear RGB of an image's first three channels (a grey image repeated); integer samples
/// are sRGB decoded.
std::vector<float> linearRgb(const ImageFloat& image, const std::string& label) {
  const size_t n = size_t(image.width) * size_t(image.height);
  const int ch = image.channels;
  std::vector<float> rgb(n * 3);
  std::array<float, 256> lut8{};
  const bool is8 = image.integerMax == 255.0;
  if (is8) {
    for (int code = 0; code < 256; ++code) lut8[size_t(code)] = srgbToLinear(code / 255.0);
  }
  for (size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) {
      const float v = image.pixels[k * size_t(ch) + size_t(ch >= 3 ? c : 0)];
      float linear;
      if (image.integerMax > 0) {
        const double code = std::round(double(v) * image.integerMax);
        linear = is8 ? lut8[size_t(std::clamp(code, 0.0, 255.0))]
                     : srgbToLinear(code / image.integerMax);
      } else {
        if (!std::isfinite(v)) {
          problem(fmt::format("{}: texel ({}, {}) is not finite", label, k % size_t(image.width),
                              k / size_t(image.width)));
        }
        linear = std::max(v, 0.0f);
      }
      rgb[k * 3 + size_t(c)] = linear;
    }
  }
  return rgb;
}

MeshTexture embeddedTexture(const aiTexture& tex, int index) {
  MeshTexture t;
  t.file = fmt::format("embedded #{}", index);
  const std::string label = fmt::format("embedded texture #{}", index);
  if (tex.pcData == nullptr) problem(label + ": no data");
  if (tex.mHeight == 0) {
    // Compressed (PNG, JPEG, …): mWidth bytes.
    std::string hint(tex.achFormatHint, strnlen(tex.achFormatHint, sizeof tex.achFormatHint));
    ImageFloat image;
    try {
      image = readImageFloatMemory(
          std::string_view(reinterpret_cast<const char*>(tex.pcData), tex.mWidth), label, hint);
    } catch (const InputError& e) {
      problem(e.what());
    }
    t.width = image.width;
    t.height = image.height;
    t.rgb = linearRgb(image, label);
    return t;
  }
  // Raw BGRA 8-bit texels, sRGB encoded.
  if (!imageSizeWithinCaps(tex.mWidth, tex.mHeight)) {
    problem(fmt::format("{}: {} x {} texels, outside the image caps ({} per side, {} in all)",
                        label, tex.mWidth, tex.mHeight, kMaxImageSide, kMaxImagePixels));
  }
  t.width = int(tex.mWidth);
  t.height = int(tex.mHeight);
  const size_t n = size_t(t.width) * size_t(t.height);
  t.rgb.resize(n * 3);
  std::array<float, 256> lut{};
  for (int code = 0; code < 256; ++code) lut[size_t(code)] = srgbToLinear(code / 255.0);
  for (size_t k = 0; k < n; ++k) {
    const aiTexel& texel = tex.pcData[k];
    t.rgb[k * 3 + 0] = lut[texel.r];
    t.rgb[k * 3 + 1] = lut[texel.g];
    t.rgb[k * 3 + 2] = lut[texel.b];
  }
  return t;
}

MeshTexture externalTexture(const std::string& reference, const std::string& path) {
  MeshTexture t;
  t.file = reference;
  t.sourcePath = path;
  ImageFloat image;
  try {
    image = readImageFloat(path);
  } catch (const InputError& e) {
    problem(fmt::format("texture \"{}\": {}", reference, e.what()));
  }
  t.width = image.width;
  t.height = image.height;
  t.rgb = linearRgb(image, fmt::format("texture \"{}\"", reference));
  return t;
}

class MaterialReader {
 public:
  MaterialReader(const aiScene& scene, const std::string& meshFile, Mesh& mesh)
      : scene_(scene), directory_(fs::path(meshFile).parent_path()), mesh_(mesh) {
    std::string ext = fs::path(meshFile).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    gltf_ = ext == ".gltf" || ext == ".glb";
  }

  MeshMaterial read(unsigned index) {
    const aiMaterial* mat = scene_.mMaterials[index];
    MeshMaterial m;
    if (mat == nullptr) return m;
    aiString name;
    if (mat->Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
    const std::string label = fmt::format("material \"{}\" (#{})", m.name, index);
    m.texture = texture(*mat, label);
    aiColor4D base;
    aiColor3D diffuse;
    std::optional<glm::dvec3> colour;
    if (mat->Get(AI_MATKEY_BASE_COLOR, base) == AI_SUCCESS) {
      colour = glm::dvec3(base.r, base.g, base.b);
    } else if (mat->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == AI_SUCCESS) {
      colour = glm::dvec3(diffuse.r, diffuse.g, diffuse.b);
    }
    // assimp's stand-in for geometry without a material gets the project's default grey:
    // "DefaultMaterial" (OBJ, …), and for glTF the unnamed material it always appends last.
    const bool standIn = m.name == AI_DEFAULT_MATERIAL_NAME ||
                         (gltf_ && m.name.empty() && index + 1 == scene_.mNumMaterials);
    if (standIn && m.texture < 0) {
      colour.reset();
      m.name = "default";
    }
    if (colour) {
      const glm::dvec3 c = *colour;
      if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z) || c.x < 0 || c.y < 0 ||
          c.z < 0) {
        problem(fmt::format("{}: base colour ({}, {}, {}) must be finite and >= 0", label, c.x, c.y,
                            c.z));
      }
      m.baseColor = glm::vec3(glm::min(c, glm::dvec3(1.0)));
    }
    return m;
  }

 private:
  int texture(const aiMaterial& mat, const std::string& label) {
    aiString path;
    bool found = false;
    for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
      if (mat.GetTextureCount(type) > 0 && mat.GetTexture(type, 0, &path) == AI_SUCCESS &&
          path.length > 0) {
        found = true;
        break;
      }
    }
    if (!found) return -1;
    const std::string reference = path.C_Str();
    const auto [embedded, embeddedIndex] = scene_.GetEmbeddedTextureAndIndex(path.C_Str());
    std::string key;
    if (embedded != nullptr) {
      key = fmt::format("*{}", embeddedIndex);
    } else if (reference[0] == '*') {
      problem(
          fmt::format("{}: texture \"{}\" names an embedded texture the file does not hold "
                      "({} embedded)",
                      label, reference, scene_.mNumTextures));
    } else {
      key = externalPath(reference);
    }
    if (const auto it = byKey_.find(key); it != byKey_.end()) return it->second;
    try {
      mesh_.textures.push_back(embedded != nullptr ? embeddedTexture(*embedded, embeddedIndex)
                                                   : externalTexture(reference, key));
    } catch (const MeshProblem& e) {
      problem(fmt::format("{}: {}", label, e.what));
    }
    const int index = int(mesh_.textures.size()) - 1;
    byKey_.emplace(key, index);
    return index;
  }

  /// An external texture's path: relative to the mesh file; Windows separators (OBJ files
  /// exported on Windows: "map_Kd .\\wood.jpg") as '/'; a glTF URI's %XX escapes decoded when
  /// the name as written does not exist.
  std::string externalPath(std::string reference) const {
    std::replace(reference.begin(), reference.end(), '\\', '/');
    const auto resolve = [&](const std::string& r) {
      const fs::path p(r);
      return (p.is_relative() ? directory_ / p : p).lexically_normal().string();
    };
    std::string path = resolve(reference);
    if (gltf_ && reference.find('%') != std::string::npos &&
        inputFileProblem(path, kMaxImageFileBytes) ==
            std::optional<std::string>("does not exist")) {
      std::string decoded;
      for (size_t i = 0; i < reference.size(); ++i) {
        if (reference[i] == '%' && i + 2 < reference.size() &&
            std::isxdigit(static_cast<unsigned char>(reference[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(reference[i + 2]))) {
          decoded += char(std::stoi(reference.substr(i + 1, 2), nullptr, 16));
          i += 2;
        } else {
          decoded += reference[i];
        }
      }
      path = resolve(decoded);
    }
    return path;
  }

  const aiScene& scene_;
  fs::path directory_;
  Mesh& mesh_;
  bool gltf_ = false;
  std::map<std::string, int> byKey_;
};

// ---------------------------------------------------------------------------------------------

const aiScene* importScene(Assimp::Importer& importer, CheckedIOSystem& io,
                           const std::string& path) {
  const unsigned flags =
      aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  // No bone "skeleton meshes" invented for files without meshes.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  const aiScene* scene = nullptr;
  std::string caught;
  std::vector<std::string> warnings, errors;
  {
    const std::lock_guard<std::mutex> lock(assimpMutex());
    Assimp::DefaultLogger::create("", Assimp::Logger::NORMAL, 0);
    Assimp::DefaultLogger::get()->attachStream(new CapturedLog(warnings), Assimp::Logger::Warn);
    Assimp::DefaultLogger::get()->attachStream(new CapturedLog(errors), Assimp::Logger::Err);
    LibraryStderr library;  // anything assimp prints past its logger
    scene = importer.ReadFile(path, flags);
    caught = library.take();
    Assimp::DefaultLogger::kill();  // deletes the streams
  }
  if (!io.refused().empty()) {
    problem(fmt::format("a file it needs was refused: {}", io.refused().front()));
  }
  if (scene == nullptr) {
    std::string reason = importer.GetErrorString();
    if (reason.empty()) reason = "no reason given";
    std::string what = fmt::format("assimp cannot read it: {}", reason);
    if (!io.missing().empty()) {
      what += fmt::format(" (it needs \"{}\", which does not exist)", io.missing().front());
    }
    for (const std::string& line : errors) {
      const std::string text = logText(line);
      if (what.find(text) == std::string::npos) what += "; " + text;
    }
    problem(withLibraryText(what, caught));
  }
  // Importers that drop bad faces and carry on (glTF: "Some faces had out-of-range indices.
  // Those faces were dropped."): the file is broken, so is the mesh.
  for (const std::string& line : warnings) {
    const std::string text = logText(line);
    if (text.find("out-of-range") != std::string::npos ||
        text.find("out of range") != std::string::npos) {
      problem(fmt::format("assimp dropped faces: {}", text));
    }
  }
  return scene;
}

Mesh buildMesh(const aiScene& scene, const std::string& path, UpAxis upAxis) {
  Mesh mesh;
  mesh.file = path;

  // Meshes, checked once each.
  std::vector<MeshCheck> checks(scene.mNumMeshes);
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    if (scene.mMeshes == nullptr || scene.mMeshes[m] == nullptr) {
      problem(fmt::format("mesh #{} is missing", m));
    }
    checks[m] = checkMesh(scene, m);
  }
  std::vector<Welded> welded(scene.mNumMeshes);
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    if (checks[m].triangles > 0) welded[m] = weld(*scene.mMeshes[m]);
  }

  // Instances (node hierarchy flattened) and their totals, capped before anything is copied.
  std::vector<Instance> instances;
  collectInstances(scene, scene.mRootNode, glm::dmat4(1.0), "", 0, instances);
  size_t triangles = 0, vertices = 0, dropped = 0;
  for (const Instance& inst : instances) {
    const MeshCheck& c = checks[inst.meshIndex];
    dropped += c.dropped;
    if (c.triangles == 0) continue;
    triangles += c.triangles;
    vertices += welded[inst.meshIndex].vertices.size();
    if (triangles > kMaxMeshTriangles || vertices > kMaxMeshVertices) {
      problem(
          fmt::format("more than {} triangles or {} vertices once its nodes are flattened "
                      "(the caps kMaxMeshTriangles, kMaxMeshVertices)",
                      kMaxMeshTriangles, kMaxMeshVertices));
    }
  }
  if (triangles == 0) {
    problem(
        fmt::format("holds no triangles ({} meshes in {} node instances; {} point or line "
                    "primitives dropped)",
                    scene.mNumMeshes, instances.size(), dropped));
  }

  // Materials (all of them, so that MeshPart::material is assimp's index).
  MaterialReader materials(scene, path, mesh);
  for (unsigned k = 0; k < scene.mNumMaterials; ++k) mesh.materials.push_back(materials.read(k));
  if (mesh.materials.empty())
    mesh.materials.push_back(MeshMaterial{"default", glm::vec3(0.8f), -1});

  // Parts: one per material with triangles, instances appended in traversal order.
  std::vector<MeshPart> byMaterial(mesh.materials.size());
  std::vector<bool> hasUvs(mesh.materials.size(), false);
  for (const Instance& inst : instances) {
    const aiMesh& am = *scene.mMeshes[inst.meshIndex];
    if (checks[inst.meshIndex].triangles > 0 && am.mTextureCoords[0] != nullptr) {
      hasUvs[std::min<size_t>(am.mMaterialIndex, mesh.materials.size() - 1)] = true;
    }
  }
  for (const Instance& inst : instances) {
    const aiMesh& am = *scene.mMeshes[inst.meshIndex];
    if (checks[inst.meshIndex].triangles == 0) continue;
    const size_t material = std::min<size_t>(am.mMaterialIndex, mesh.materials.size() - 1);
    MeshPart& part = byMaterial[material];
    const Welded& w = welded[inst.meshIndex];
    const size_t base = part.positions.size();
    for (const uint32_t v : w.vertices) {
      const aiVector3D& p = am.mVertices[v];
      const glm::dvec4 q = inst.transform * glm::dvec4(double(p.x), double(p.y), double(p.z), 1.0);
      const glm::dvec3 z = upAxis == UpAxis::Y ? glm::dvec3(q.x, -q.z, q.y) : glm::dvec3(q);
      for (int axis = 0; axis < 3; ++axis) {
        if (!(std::abs(z[axis]) <= kMaxCoordinateM)) {
          problem(fmt::format(
              "{} vertex {} in node \"{}\": placed at ({}, {}, {}), beyond "
              "±{:g} m (kMaxCoordinateM)",
              meshLabel(scene, inst.meshIndex), v, inst.nodePath, z.x, z.y, z.z, kMaxCoordinateM));
        }
      }
      part.positions.emplace_back(float(z.x), float(z.y), float(z.z));
    }
    if (hasUvs[material]) {
      if (am.mTextureCoords[0] != nullptr) {
        for (const uint32_t v : w.vertices) {
          const aiVector3D& t = am.mTextureCoords[0][v];
          part.uvs.emplace_back(t.x, 1.0f - t.y);  // assimp's v = 0 is the bottom row
        }
      } else {
        part.uvs.resize(part.positions.size(), glm::vec2(0.0f));
      }
    }
    for (const glm::uvec3& t : w.triangles) part.triangles.push_back(glm::uvec3(base) + t);
  }
  for (size_t k = 0; k < byMaterial.size(); ++k) {
    if (byMaterial[k].triangles.empty()) continue;
    byMaterial[k].material = uint32_t(k);
    mesh.parts.push_back(std::move(byMaterial[k]));
  }
  return mesh;
}

}  // namespace

Mesh loadMesh(const ObjectDesc& object, const std::string& sceneFile) {
  const std::string where = object.jsonPath + "/file";
  const std::string& path = object.resolvedPath.empty() ? object.file : object.resolvedPath;
  try {
    if (const auto bad = inputFileProblem(path, kMaxMeshFileBytes)) problem(*bad);
    Assimp::Importer importer;
    auto* io = new CheckedIOSystem;  // owned by the importer
    importer.SetIOHandler(io);
    const aiScene* scene = importScene(importer, *io, path);
    Mesh mesh = buildMesh(*scene, path, object.upAxis);
    mesh.sourceFiles = io->opened();
    mesh.sourceFiles.push_back(path);
    for (const MeshTexture& t : mesh.textures)
      if (!t.sourcePath.empty()) mesh.sourceFiles.push_back(t.sourcePath);
    std::sort(mesh.sourceFiles.begin(), mesh.sourceFiles.end());
    mesh.sourceFiles.erase(std::unique(mesh.sourceFiles.begin(), mesh.sourceFiles.end()),
                           mesh.sourceFiles.end());
    return mesh;
  } catch (const MeshProblem& e) {
    throw InputError(sceneFile, where, fmt::format("mesh file \"{}\": {}", object.file, e.what));
  }
}

}  // namespace warpcheck
