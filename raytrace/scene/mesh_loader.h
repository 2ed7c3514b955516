#pragma once
/// Reads a scene object's mesh file (glTF 2.0, OBJ, FBX, PLY, … — anything assimp reads) into
/// a Mesh (mesh.h): one loader for every format (docs/raytrace-notes.md "Objects").
///
/// - The file's node hierarchy is flattened: every (assimp mesh, node instance) is placed by
///   the product of the node transforms from the root down; then a y-up file point (x, y, z)
///   goes to (x, −z, y) (UpAxis::Y) or stays (UpAxis::Z). The object's own transform is not
///   applied (the Embree instance carries it).
/// - Triangles are merged per material: one MeshPart per material that has triangles, in
///   material order; within a part, triangles in depth-first node order (children in file
///   order, a node's meshes in order). Points and lines are dropped. UVs are kept (channel 0)
///   when some triangle of the part has them (the others get (0, 0)), with v = 0 at the top of
///   the image (glTF's convention; assimp's bottom-left v is flipped back).
/// - Materials: every material of the file, in file order (MeshPart::material = assimp's
///   material index). Base colour: glTF baseColorFactor, else the diffuse colour (OBJ Kd, FBX
///   diffuse, glTF specular-glossiness diffuseFactor), taken as linear RGB; assimp's own
///   "DefaultMaterial" (a file without materials) and a file with none get grey 0.8. Values
///   above 1 are clamped to 1; a non-finite or negative colour is an error. Texture: the
///   base-colour texture (glTF baseColorTexture), else the diffuse one (OBJ map_Kd):
///   embedded ("*k", aiScene::mTextures: compressed PNG/JPEG/… decoded by OpenImageIO, or raw
///   BGRA texels) or an external file relative to the mesh file; integer samples are sRGB
///   decoded to linear (srgbToLinear), float samples taken as linear; alpha is ignored.
/// - Vertices: per assimp mesh, the corners its triangles reference, bit-equal (position, UV)
///   pairs merged, in order of first reference (unreferenced vertices are dropped).
/// - Deterministic: the same file gives the same Mesh bit for bit (assimp's Triangulate,
///   SortByPType and ValidateDataStructure steps; no threads).
///
/// Every file assimp opens (the mesh file, an OBJ's .mtl, a glTF's .bin) and every external
/// texture gets the input-file checks first (raytrace/io/input_file.h): a regular file of at
/// most kMaxMeshFileBytes; a FIFO, device or directory is never opened.
#include <cstddef>
#include <cstdint>
#include <string>

#include <warpcheck/raytrace/io/input_file.h>
#include <warpcheck/raytrace/scene/mesh.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck {

/// Largest mesh file (and each file it pulls in): the image cap, 1 GiB.
inline constexpr std::uintmax_t kMaxMeshFileBytes = kMaxImageFileBytes;
/// Largest mesh after flattening (instanced nodes count once per instance): 2^26 triangles
/// and 2^26 vertices (about 1.6 GB of Embree geometry), checked before they are copied.
inline constexpr size_t kMaxMeshTriangles = size_t(1) << 26;
inline constexpr size_t kMaxMeshVertices = size_t(1) << 26;
/// Deepest node hierarchy followed.
inline constexpr int kMaxMeshNodeDepth = 256;

/// Reads `object.resolvedPath`. Any problem — a missing or unreadable file, a file assimp
/// cannot read, NaN/inf or out-of-range positions (beyond ±kMaxCoordinateM after the node
/// transforms), indices or UVs, no triangles left, a bad material colour or texture, a cap
/// exceeded — is an InputError with file = `sceneFile`, where = `object.jsonPath + "/file"`,
/// and a message naming the mesh file and the culprit (mesh, vertex, material, texture).
Mesh loadMesh(const ObjectDesc& object, const std::string& sceneFile);

}  // namespace warpcheck
