#pragma once
/// Ray traces a Scene through a Camera: Embree packets (rtcIntersect16, coherent flag) over
/// TBB tiles, FTZ/DAZ on every worker thread. Deterministic: every pixel is independent, so
/// the output is bit-identical for any thread count.
#include <glm/glm.hpp>
#include <span>

#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/scene/exact_fallback.h>
#include <warpcheck/raytrace/render/frame.h>

namespace warpcheck {

class Scene;

struct RenderOptions {
  bool depthOnly = false;  ///< depth, geomId and object only: no shading, normals or shadow rays
  bool shadows = true;     ///< trace shadow rays towards the sun for shading
};

/// Watertight terrain: a ray Embree reports as a miss, or as a hit at a non-finite distance,
/// whose part inside its t range enters the terrain's bounding box is re-traced by the
/// scene's exact traversal (Scene::exactTerrainFallback, HeightfieldTracer), and its hit, if
/// any, replaces the miss. Rays Embree hit are never changed — hits on objects and trees
/// included. The counts of re-traced rays are returned (Frame::fallback, traceSegments'
/// result). A scene without a terrain has no fallback: Embree's answer stands.

/// Renders one frame. Frame::depth is the camera-space z of the first hit (+inf for sky).
Frame render(const Scene& scene, const Camera& camera, const RenderOptions& options = {});

/// The same into an existing frame, reusing its buffers when the size matches: every pixel
/// of every buffer the options ask for is overwritten, so nothing is cleared first. A
/// renderer that refreshes in place saves the allocation and page faults of a new frame.
void renderInto(const Scene& scene, const Camera& camera, const RenderOptions& options,
                Frame& frame);

/// Traces rays from one world-space origin along (unnormalised) world-space directions,
/// each over t in (tNear, 1]; writes the hit parameter t (so the hit point is
/// origin + t * direction) or +inf where nothing is hit before t = 1. Used for occlusion tests
/// towards known points. Parallel over TBB, packets of 16, deterministic. If `fromFallback`
/// is given (same size), it is set to 1 where the hit came from the exact terrain fallback.
ExactFallbackCounts traceSegments(const Scene& scene, const glm::dvec3& origin,
                                  std::span<const glm::vec3> directions, float tNear,
                                  std::span<float> tHit, std::span<uint8_t> fromFallback = {});

/// Any-hit segment test, for visibility: lane i of packet p (directions[16 p + i], lanes in a
/// 4x4 pixel tile in row-major order give coherent packets) is occluded when anything lies on
/// origin + t * direction for t in [tNear, tFar]. Traced as rtcIntersect16 packets under a
/// coherent context (rtcOccluded16 never returned under the coherent flag on the default
/// scene, Embree 3.13.5, and is slower without it: docs/raytrace-notes.md).
/// Lanes Embree reports free whose segment changes side of the terrain are re-traced by the
/// exact traversal (renderer.h's watertight rule, on [tNear, tFar]). `valid[i] == 0` skips a
/// lane (its output is 0). directions.size() must be a multiple of 16 and equal valid's,
/// occluded's and (if given) fromFallback's size; fromFallback[i] = 1 where the occluder came
/// from the exact traversal. Deterministic: lanes are independent.
ExactFallbackCounts occludedSegments(const Scene& scene, const glm::dvec3& origin,
                                     std::span<const glm::vec3> directions,
                                     std::span<const uint8_t> valid, float tNear, float tFar,
                                     std::span<uint8_t> occluded,
                                     std::span<uint8_t> fromFallback = {});

}  // namespace warpcheck
