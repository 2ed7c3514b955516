#pragma once
/// A triangle mesh read from an asset file (glTF, OBJ, FBX, PLY, … through assimp;
/// mesh_loader.h), ready for Embree: object-space positions in warpcheck's z-up axes (the
/// file's up axis converted, its node hierarchy flattened), triangles, optional UVs and the
/// base-colour materials the shader reads. docs/design.md §5 "Dynamic scenes".
#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace warpcheck {

/// A base-colour texture, decoded to linear RGB (sRGB-encoded files decoded on load).
struct MeshTexture {
  std::string file;          ///< as referenced by the asset (for messages), or "embedded #k"
  std::string sourcePath;    ///< the file it was read from; empty for an embedded texture
  int width = 0, height = 0;
  std::vector<float> rgb;    ///< linear RGB, 3 floats per texel, row 0 = v = 0 (top of image)
  /// Nearest texel at (u, v), wrapping (REPEAT, glTF's default sampler): texel
  /// (floor(fract(u) * width), floor(fract(v) * height)).
  glm::vec3 sample(glm::vec2 uv) const;
};

/// Base colour (glTF baseColorFactor, OBJ Kd), linear RGB, times the texture at the hit's UV
/// when `texture` >= 0.
struct MeshMaterial {
  std::string name;
  glm::vec3 baseColor{0.8f};
  int texture = -1;  ///< index into Mesh::textures, -1 for none
};

/// One Embree triangle geometry: triangles of one material.
struct MeshPart {
  std::vector<glm::vec3> positions;   ///< object space, metres, z up, node transforms applied
  std::vector<glm::uvec3> triangles;  ///< indices into positions, all < positions.size()
  std::vector<glm::vec2> uvs;         ///< empty, or one per position (texture coordinates)
  uint32_t material = 0;              ///< index into Mesh::materials
};

struct Mesh {
  std::string file;  ///< the resolved path it was read from
  std::vector<MeshPart> parts;
  std::vector<MeshMaterial> materials;  ///< at least one (a default grey when the file has none)
  std::vector<MeshTexture> textures;
  /// Every file read to build it — the mesh file, its companions (.mtl, .bin, …) and external
  /// textures — as opened (resolved paths), sorted, each once: what a dataset copies.
  std::vector<std::string> sourceFiles;
  size_t triangleCount() const;
  size_t vertexCount() const;
};

}  // namespace warpcheck
