#pragma once
/// Meshes built in memory for the scene-object tests and benchmarks: an axis-aligned box as
/// one closed triangle mesh (the watertightness tests need its shared edges), a textured quad,
/// and the exact ray/box intersection the depth tests compare with.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include <warpcheck/raytrace/scene/mesh.h>
#include <warpcheck/raytrace/scene/scene_desc.h>

namespace warpcheck::test {

/// The box [lo, hi] as 8 shared vertices and 12 outward-facing triangles (each face split
/// along one diagonal), one part of material 0 with the given base colour.
inline MeshPart boxPart(glm::vec3 lo, glm::vec3 hi, uint32_t material = 0) {
  MeshPart part;
  for (int k = 0; k < 8; ++k)
    part.positions.push_back({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
  // Faces as corner quads (counter-clockwise seen from outside), two triangles each.
  const std::array<std::array<unsigned, 4>, 6> faces{{{0, 2, 3, 1},    // -z
                                                      {4, 5, 7, 6},    // +z
                                                      {0, 1, 5, 4},    // -y
                                                      {2, 6, 7, 3},    // +y
                                                      {0, 4, 6, 2},    // -x
                                                      {1, 3, 7, 5}}};  // +x
  for (const auto& f : faces) {
    part.triangles.push_back({f[0], f[1], f[2]});
    part.triangles.push_back({f[0], f[2], f[3]});
  }
  part.material = material;
  return part;
}

inline Mesh boxMesh(glm::vec3 lo = glm::vec3(-1.0f), glm::vec3 hi = glm::vec3(1.0f),
                    glm::vec3 baseColor = glm::vec3(0.6f, 0.3f, 0.2f)) {
  Mesh mesh;
  mesh.file = "box (in memory)";
  mesh.parts.push_back(boxPart(lo, hi));
  mesh.materials.push_back({"box", baseColor, -1});
  return mesh;
}

/// An object description for an in-memory mesh (file names are only used in messages).
inline ObjectDesc objectDesc(const std::string& name, std::array<double, 3> translation,
                             double scale = 1.0,
                             std::array<double, 4> rotationXyzw = {0.0, 0.0, 0.0, 1.0}) {
  ObjectDesc o;
  o.name = name;
  o.file = name + ".obj";
  o.resolvedPath = o.file;
  o.upAxis = UpAxis::Z;
  o.transform.translationM = translation;
  o.transform.rotationXyzw = rotationXyzw;
  o.transform.scale = scale;
  return o;
}

/// Entry and exit of the ray o + t d through the box [lo, hi] (slab method in double), or
/// nothing when it misses or the box lies behind t = 0. Also says which axis the entry face
/// is on (0, 1, 2) and its sign, for the expected normal.
struct BoxHit {
  double tEnter = 0, tExit = 0;
  int axis = 0;
  double sign = 0;
};

inline std::optional<BoxHit> intersectBox(const glm::dvec3& o, const glm::dvec3& d,
                                          const glm::dvec3& lo, const glm::dvec3& hi) {
  BoxHit hit{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return std::nullopt;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    double sign = -1;
    if (t0 > t1) std::swap(t0, t1), sign = 1;
    if (t0 > hit.tEnter) hit.tEnter = t0, hit.axis = a, hit.sign = sign;
    hit.tExit = std::min(hit.tExit, t1);
  }
  if (hit.tEnter > hit.tExit || hit.tExit < 0) return std::nullopt;
  return hit;
}

}  // namespace warpcheck::test
