#include <warpcheck/raytrace/render/renderer.h>

#include <fmt/format.h>
#include <pmmintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <optional>

#include <warpcheck/raytrace/scene/forest.h>
#include <warpcheck/raytrace/scene/heightfield.h>
#include <warpcheck/raytrace/scene/heightfield_tracer.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/raytrace/render/shading.h>

namespace warpcheck {

namespace {

constexpr int kPacketSide = 4;  // 4 x 4 pixels per rtcIntersect16 packet
constexpr int kPacketSize = kPacketSide * kPacketSide;
constexpr int kTileSide = 16;  // pixels per TBB tile side (16 packets)
constexpr float kInf = std::numeric_limits<float>::infinity();

/// Sets every field of lane k of a ray-hit packet (Embree minimal.cpp style: nothing is left
/// to chance), with the hit marked invalid.
void setLane(RTCRayHit16& rh, int k, const glm::vec3& origin, const glm::vec3& dir, float tnear,
             float tfar) {
  rh.ray.org_x[k] = origin.x;
  rh.ray.org_y[k] = origin.y;
  rh.ray.org_z[k] = origin.z;
  rh.ray.tnear[k] = tnear;
  rh.ray.dir_x[k] = dir.x;
  rh.ray.dir_y[k] = dir.y;
  rh.ray.dir_z[k] = dir.z;
  rh.ray.time[k] = 0.0f;
  rh.ray.tfar[k] = tfar;
  rh.ray.mask[k] = 0xFFFFFFFFu;
  rh.ray.id[k] = unsigned(k);
  rh.ray.flags[k] = 0;
  rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
}

bool embreeMissed(const RTCRayHit16& rh, int k) {
  return rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID || !std::isfinite(rh.ray.tfar[k]);
}

// Writes an exact terrain hit into lane k as Embree would have reported it.
void setTerrainHit(RTCRayHit16& rh, int k, const TerrainHit& hit, unsigned terrainGeomId) {
  rh.ray.tfar[k] = float(hit.t);
  rh.hit.geomID[k] = terrainGeomId;
  rh.hit.primID[k] = 0;
  rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.Ng_x[k] = float(hit.normal.x);
  rh.hit.Ng_y[k] = float(hit.normal.y);
  rh.hit.Ng_z[k] = float(hit.normal.z);
  rh.hit.u[k] = rh.hit.v[k] = 0.0f;
}

// The exact terrain fallback (renderer.h): every valid lane Embree missed, or hit at a
// non-finite distance, over (tnear, tFar] is re-traced by the scene's HeightfieldTracer on
// the very same float ray. Lanes Embree hit are left alone, so no hit pixel changes.
// Bit k of `hitLanes` is set for each lane the fallback turned into a hit.
// `fan`, if given, is the tracer's fan of the packet's common origin (HeightfieldTracer::fanFrom):
// the origin's side is then not looked up again for every ray.
ExactFallbackCounts retraceTerrainMisses(const Scene& scene, const int valid[kPacketSize],
                                         RTCRayHit16& rh, float tFar, uint32_t& hitLanes,
                                         const HeightfieldTracer::Fan* fan = nullptr) {
  hitLanes = 0;
  ExactFallbackCounts counts;
  const HeightfieldTracer* tracer = scene.exactTerrainFallback();
  if (!tracer) {  // no terrain (or no fallback): only a hit at a non-finite distance is undone
    for (int k = 0; k < kPacketSize; ++k) {
      const bool hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      if (valid[k] && hit && !std::isfinite(rh.ray.tfar[k])) {
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.ray.tfar[k] = tFar;
      }
    }
    return counts;
  }
  // With a fan, the plain misses' side tests go as one batch (mayChangeSideLanes: the same
  // decisions as mayChangeSide lane by lane).
  uint32_t plainMisses = 0, mayChangeLanes = 0;
  for (int k = 0; k < kPacketSize; ++k)
    if (valid[k] && rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) plainMisses |= 1u << k;
  if (tracer && fan && plainMisses) {
    mayChangeLanes = tracer->mayChangeSideLanes(
        *fan, {rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z, rh.ray.tnear, double(tFar), plainMisses});
  }
  for (int k = 0; k < kPacketSize; ++k) {
    if (!valid[k] || !embreeMissed(rh, k)) continue;
    const bool plainMiss = rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;  // a hit at a non-finite distance is no hit
    rh.ray.tfar[k] = tFar;
    const glm::dvec3 o(rh.ray.org_x[k], rh.ray.org_y[k], rh.ray.org_z[k]);
    const glm::dvec3 d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
    const double tNear = rh.ray.tnear[k];
    // A plain miss is re-traced if the ray must have crossed the surface (an odd number of
    // times); a hit at a non-finite distance whenever it may hit at all.
    const bool mayChange =
        fan ? ((mayChangeLanes >> k) & 1u) != 0 : tracer->mayChangeSide(o, d, tNear, tFar);
    if (plainMiss ? !mayChange : !tracer->mayHit(o, d, tNear, tFar)) continue;
    ++counts.traced;
    const TerrainHit hit = tracer->intersect(o, d, tNear, tFar);
    if (!hit.hit()) continue;
    ++counts.hits;
    hitLanes |= 1u << k;
    setTerrainHit(rh, k, hit, scene.terrainGeomId());
  }
  return counts;
}

// Sums per-packet fallback counts from parallel tiles (integer sums: order-independent).
struct AtomicFallbackCounts {
  std::atomic<uint64_t> traced{0}, hits{0};
  void add(const ExactFallbackCounts& c) {
    if (c.traced) traced.fetch_add(c.traced, std::memory_order_relaxed);
    if (c.hits) hits.fetch_add(c.hits, std::memory_order_relaxed);
  }
  ExactFallbackCounts load() const { return {traced.load(), hits.load()}; }
};

// Flush denormals to zero for Embree's traversal (Embree's performance recommendation) on
// whichever thread runs the tile, and restore the caller's mode afterwards so code that runs
// later on the same TBB worker sees the floating-point environment it expects.
class FlushDenormalsScope {
 public:
  FlushDenormalsScope() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormalsScope() { _mm_setcsr(saved_); }
  FlushDenormalsScope(const FlushDenormalsScope&) = delete;
  FlushDenormalsScope& operator=(const FlushDenormalsScope&) = delete;

 private:
  unsigned saved_;
};

// Primary rays: origin = camera position (float), direction = R (x/f, y/f, 1) with z = 1 in
// camera space, so the hit parameter t equals the camera-space depth Z (docs/design.md §2).
struct PrimaryRays {
  glm::dmat3 worldFromCamera;
  glm::dvec3 originD;
  glm::vec3 origin;
  double fx, fy, cx, cy;
  int width, height;

  explicit PrimaryRays(const Camera& c)
      : worldFromCamera(c.worldFromCamera),
        originD(c.position()),
        origin(c.position()),
        fx(c.intrinsics.fx),
        fy(c.intrinsics.fy),
        cx(c.intrinsics.cx),
        cy(c.intrinsics.cy),
        width(c.intrinsics.width),
        height(c.intrinsics.height) {}

  glm::dvec3 direction(int i, int j) const {
    return worldFromCamera * glm::dvec3((i + 0.5 - cx) / fx, (j + 0.5 - cy) / fy, 1.0);
  }

  // Fills every field of every lane (Embree minimal.cpp style); lanes outside the image get
  // valid = 0 and a harmless copy of the camera ray.
  void fill(RTCRayHit16& rh, int valid[kPacketSize], int px, int py) const {
    for (int k = 0; k < kPacketSize; ++k) {
      const int i = px + k % kPacketSide, j = py + k / kPacketSide;
      valid[k] = (i < width && j < height) ? -1 : 0;
      const glm::vec3 d(direction(std::min(i, width - 1), std::min(j, height - 1)));
      setLane(rh, k, origin, d, 0.0f, kInf);
    }
  }
};

// The id written to Frame::geomId: the instance id for trees and objects (their geomID is the
// part inside the instance), else the geometry id.
uint32_t frameGeomId(const RTCHit16& hit, int k) {
  return hit.instID[0][k] != RTC_INVALID_GEOMETRY_ID ? hit.instID[0][k] : hit.geomID[k];
}

/// The moving objects' scene (Scene::dynamicHandle) after the static one, on the same packet:
/// Embree only records a hit nearer than the ray's tfar, which the static trace (and its exact
/// terrain fallback) has shrunk to its hit, so the nearest of both wins. Object ids are unique
/// across the two scenes.
void intersectMovingObjects(const Scene& scene, const int* valid, RTCIntersectContext& context,
                            RTCRayHit16& rh) {
  if (RTCScene moving = scene.dynamicHandle()) rtcIntersect16(valid, moving, &context, &rh);
}

struct TileRenderer {
  const Scene& scene;
  const PrimaryRays& rays;
  const RenderOptions& options;
  const Shader* shader;  // null for depth-only
  Frame& frame;
  AtomicFallbackCounts& fallback;
  unsigned firstTreeGeomId;
  const HeightfieldTracer::Fan* cameraFan;  // of the float camera position; null without tracer
  ObjectIdRange objectIds;
  bool hasFallback;  // the scene has an exact terrain fallback

  void renderTile(int tx, int ty) const {
    FlushDenormalsScope ftz;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    const int x0 = tx * kTileSide, y0 = ty * kTileSide;
    const int x1 = std::min(x0 + kTileSide, rays.width), y1 = std::min(y0 + kTileSide, rays.height);
    for (int py = y0; py < y1; py += kPacketSide) {
      for (int px = x0; px < x1; px += kPacketSide) renderPacket(context, px, py);
    }
  }

  void renderPacket(RTCIntersectContext& context, int px, int py) const {
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[kPacketSize];
    rays.fill(rh, valid, px, py);
    rtcIntersect16(valid, scene.handle(), &context, &rh);
    // Without a fallback (no terrain) a depth-only packet needs nothing of it: the write loop
    // below treats a hit at a non-finite distance as the miss the fallback would make it.
    if (hasFallback || shader) {
      uint32_t fallbackLanes = 0;
      fallback.add(retraceTerrainMisses(scene, valid, rh, kInf, fallbackLanes, cameraFan));
    }
    intersectMovingObjects(scene, valid, context, rh);
    // Every pixel is written, hit or miss, so a reused frame needs no clearing (renderInto).
    // Row by row: four neighbouring pixels of each output per packet row.
    float* depth = frame.depth.data();
    uint32_t* geomId = frame.geomId.data();
    uint32_t* object = frame.object.data();
    for (int row = 0; row < kPacketSide; ++row) {
      const size_t first = size_t(py + row) * size_t(rays.width) + size_t(px);
      for (int col = 0; col < kPacketSide; ++col) {
        const int k = row * kPacketSide + col;
        if (!valid[k]) continue;
        const bool hit =
            rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID && std::isfinite(rh.ray.tfar[k]);
        const uint32_t id = hit ? frameGeomId(rh.hit, k) : kNoGeometry;
        depth[first + col] = hit ? rh.ray.tfar[k] : kInf;
        geomId[first + col] = id;
        object[first + col] = objectIds.channel(id);
      }
    }
    if (shader) shadePacket(rh, valid, px, py);
  }

  // The shading inputs of the hit lanes (bits of `hitLanes`): world position, unit normal
  // facing the viewer and, for trees, the part hit and the tree's tint, for objects their
  // albedo. The normal is normalised in float: Embree's Ng and Frame::normal are float.
  void gatherHits(const RTCRayHit16& rh, uint32_t hitLanes, HitPacket& hits,
                  glm::dvec3 positions[kPacketSize]) const {
    // Instances are trees or objects. The tree records first, in a loop of their own, so
    // their cache misses overlap.
    TreeLook looks[kPacketSize];
    for (int k = 0; k < kPacketSize; ++k) {
      const uint32_t instance = rh.hit.instID[0][k];
      if ((hitLanes >> k & 1u) && instance != RTC_INVALID_GEOMETRY_ID && scene.isTree(instance))
        looks[k] = shader->treeLook(instance - firstTreeGeomId);
    }
    hits.lanes = hitLanes;
    for (int k = 0; k < kPacketSize; ++k) {
      if (!(hitLanes >> k & 1u)) continue;
      const glm::vec3 d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
      positions[k] = glm::dvec3(rays.origin) + double(rh.ray.tfar[k]) * glm::dvec3(d);
      glm::vec3 n(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
      hits.kind[k] = SurfaceKind::Terrain;
      hits.tint[k] = 0.0f;
      const uint32_t instance = rh.hit.instID[0][k];
      if (instance != RTC_INVALID_GEOMETRY_ID) {
        // Embree returns Ng in the instanced scene's object space.
        if (const int object = scene.objectIndex(instance); object >= 0) {
          n = objectHit(rh, k, scene.objects()[size_t(object)], n, hits);
        } else {
          // A tree: its transform is a yaw and a uniform scale, so the normal turns by the
          // yaw only.
          const float c = looks[k].cosYaw, s = looks[k].sinYaw;
          n = {c * n.x - s * n.y, s * n.x + c * n.y, n.z};
          hits.kind[k] =
              rh.hit.geomID[k] == kTrunkGeomId ? SurfaceKind::Trunk : SurfaceKind::Foliage;
          hits.tint[k] = looks[k].tint;
        }
      }
      n *= 1.0f / std::sqrt(glm::dot(n, n));
      if (glm::dot(n, d) > 0) n = -n;  // face the viewer
      hits.x[k] = positions[k].x, hits.y[k] = positions[k].y;
      hits.nx[k] = n.x, hits.ny[k] = n.y, hits.nz[k] = n.z;
    }
  }

  // Lane k hit `object`: its albedo (material x texture at the UV interpolated with Embree's
  // barycentrics, geomID = the part, primID = the triangle) into `hits`; returns the world
  // normal (the instance's rotation: the scale is uniform, so it does not turn normals).
  static glm::vec3 objectHit(const RTCRayHit16& rh, int k, const SceneObject& object,
                             const glm::vec3& objectNormal, HitPacket& hits) {
    const glm::vec3 a = object.albedo(rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]);
    hits.kind[k] = SurfaceKind::Mesh;
    hits.albedoR[k] = a.x, hits.albedoG[k] = a.y, hits.albedoB[k] = a.z;
    return object.normalRotation * objectNormal;
  }

  // Sets hits.sunVisible by shadow rays from the hit lanes that face the sun (the others are
  // unlit whatever lies towards the sun).
  void traceShadows(const RTCRayHit16& rh, const glm::dvec3 positions[kPacketSize],
                    HitPacket& hits) const {
    alignas(64) RTCRayHit16 shadow;
    alignas(64) int shadowValid[kPacketSize];
    const glm::dvec3 sun = shader->sunDirection();
    bool anyShadowRay = false;
    for (int k = 0; k < kPacketSize; ++k) {
      const bool hit = hits.lanes >> k & 1u;
      const glm::dvec3 normal(hits.nx[k], hits.ny[k], hits.nz[k]);
      shadowValid[k] = hit && glm::dot(normal, sun) > 0 ? -1 : 0;
      anyShadowRay |= shadowValid[k] != 0;
      // Start the shadow ray a little off the surface: float hit points lie within about
      // 1e-7 x distance of it, so the offset grows with the distance.
      const glm::vec3 o =
          hit ? glm::vec3(positions[k] + normal * (0.02 + 1e-5 * double(rh.ray.tfar[k])))
              : glm::vec3(0.0f);
      setLane(shadow, k, o, glm::vec3(sun), 0.0f, kInf);
    }
    // Shadow rays go as rtcIntersect16 packets under a coherent context (parallel rays from
    // neighbouring points): blocked iff anything is hit, as rtcOccluded16 would say, and
    // 1.1-1.4x faster at 1080p than rtcOccluded16 under the incoherent context, while under the
    // coherent one Embree 3.13.5's rtcOccluded16 never returned on the default scene
    // (docs/raytrace-notes.md).
    if (anyShadowRay) {
      RTCIntersectContext shadowContext;
      rtcInitIntersectContext(&shadowContext);
      shadowContext.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcIntersect16(shadowValid, scene.handle(), &shadowContext, &shadow);
      intersectMovingObjects(scene, shadowValid, shadowContext, shadow);
    }
    for (int k = 0; k < kPacketSize; ++k)
      hits.sunVisible[k] = shadowValid[k] && shadow.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID;
  }

  void shadePacket(const RTCRayHit16& rh, const int valid[kPacketSize], int px, int py) const {
    uint32_t hitLanes = 0, skyLanes = 0;
    for (int k = 0; k < kPacketSize; ++k) {
      if (!valid[k]) continue;
      const bool hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      (hit ? hitLanes : skyLanes) |= 1u << k;
    }
    HitPacket hits;
    glm::dvec3 positions[kPacketSize];
    gatherHits(rh, hitLanes, hits, positions);
    if (options.shadows && hitLanes) {
      traceShadows(rh, positions, hits);
    } else {
      for (bool& visible : hits.sunVisible) visible = false;
    }
    RgbPacket rgb;
    if (hitLanes) shader->radiancePacket(hits, rgb);
    if (skyLanes) shader->skyPacket(skyLanes, rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z, rgb);
    for (int k = 0; k < kPacketSize; ++k) {
      if (!valid[k]) continue;
      const size_t index = size_t(py + k / kPacketSide) * rays.width + (px + k % kPacketSide);
      // The float normal, exactly (HitPacket holds it widened to double).
      const glm::vec3 n = hitLanes >> k & 1u ? glm::vec3(hits.nx[k], hits.ny[k], hits.nz[k])
                                             : glm::vec3(0.0f);
      float* normal = &frame.normal[3 * index];
      normal[0] = n.x, normal[1] = n.y, normal[2] = n.z;
      float* colour = &frame.rgb[3 * index];
      colour[0] = float(rgb.r[k]), colour[1] = float(rgb.g[k]), colour[2] = float(rgb.b[k]);
    }
  }
};

}  // namespace

Frame render(const Scene& scene, const Camera& camera, const RenderOptions& options) {
  Frame frame;
  renderInto(scene, camera, options, frame);
  return frame;
}

void renderInto(const Scene& scene, const Camera& camera, const RenderOptions& options,
                Frame& frame) {
  const PrimaryRays rays(camera);
  frame.resize(rays.width, rays.height, !options.depthOnly);
  const Shader* shader = options.depthOnly ? nullptr : &scene.shader();
  AtomicFallbackCounts fallback;
  std::optional<HeightfieldTracer::Fan> fan;
  if (const HeightfieldTracer* tracer = scene.exactTerrainFallback())
    fan = tracer->fanFrom(glm::dvec3(rays.origin));
  const TileRenderer tiles{scene,    rays,     options, shader, frame,
                           fallback, scene.firstTreeGeomId(), fan ? &*fan : nullptr,
                           scene.objectIds(), scene.exactTerrainFallback() != nullptr};
  const int tilesX = (rays.width + kTileSide - 1) / kTileSide;
  const int tilesY = (rays.height + kTileSide - 1) / kTileSide;
  // Every pixel depends only on its own ray (packets never straddle tiles), so the frame is
  // bit-identical for any thread count and any scheduling.
  std::atomic<bool> stop{false};
  tbb::parallel_for(tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
                    [&](const tbb::blocked_range2d<int>& r) {
                      for (int ty = r.rows().begin(); ty != r.rows().end(); ++ty) {
                        for (int tx = r.cols().begin(); tx != r.cols().end(); ++tx) {
                          if (stop.load(std::memory_order_relaxed)) return;
                          tiles.renderTile(tx, ty);
                          if (options.interrupted && options.interrupted()) stop = true;
                        }
                      }
                    });
  if (stop) throw RenderInterrupted();
  frame.fallback = fallback.load();
}

ExactFallbackCounts traceSegments(const Scene& scene, const glm::dvec3& origin,
                                  std::span<const glm::vec3> directions, float tNear,
                                  std::span<float> tHit, std::span<uint8_t> fromFallback) {
  if (directions.size() != tHit.size() ||
      (!fromFallback.empty() && fromFallback.size() != tHit.size())) {
    throw RuntimeFailure(
        fmt::format("traceSegments: {} directions but {} outputs", directions.size(), tHit.size()));
  }
  const glm::vec3 o(origin);
  const size_t packets = (directions.size() + kPacketSize - 1) / kPacketSize;
  AtomicFallbackCounts fallback;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, packets, 64), [&](const tbb::blocked_range<size_t>& r) {
        FlushDenormalsScope ftz;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);  // incoherent: directions can be anything
        for (size_t p = r.begin(); p != r.end(); ++p) {
          alignas(64) RTCRayHit16 rh;
          alignas(64) int valid[kPacketSize];
          for (int k = 0; k < kPacketSize; ++k) {
            const size_t i = p * kPacketSize + k;
            const bool inRange = i < directions.size();
            const glm::vec3 d = inRange ? directions[i] : glm::vec3(0, 0, 1);
            valid[k] = inRange ? -1 : 0;
            setLane(rh, k, o, d, tNear, 1.0f);
          }
          rtcIntersect16(valid, scene.handle(), &context, &rh);
          uint32_t fallbackLanes = 0;
          fallback.add(retraceTerrainMisses(scene, valid, rh, 1.0f, fallbackLanes));
          intersectMovingObjects(scene, valid, context, rh);
          for (int k = 0; k < kPacketSize; ++k) {
            const size_t i = p * kPacketSize + k;
            if (i < directions.size())
              tHit[i] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar[k] : kInf;
            if (i < fromFallback.size()) fromFallback[i] = uint8_t((fallbackLanes >> k) & 1u);
          }
        }
      });
  return fallback.load();
}

namespace {

/// One segment packet (every ray field set, Embree minimal.cpp style) and its exact terrain
/// fallback (retraceTerrainMisses, from `fan`, the float origin's fan, or null without a
/// tracer); returns the occluded lanes as bits and the fallback's among them. It is traced by
/// rtcIntersect16 under a coherent context, not rtcOccluded16: any hit in [tNear, tFar] occludes
/// either way, the coherent packet traversal is 1.3x faster at 1080p, and rtcOccluded16 never
/// returned under the coherent flag on the default scene (Embree 3.13.5; docs/raytrace-notes.md).
ExactFallbackCounts occludedPacket(const Scene& scene, const glm::vec3& o, const glm::vec3* dirs,
                                   const uint8_t* laneValid, float tNear, float tFar,
                                   const HeightfieldTracer::Fan* fan,
                                   RTCIntersectContext& context, uint32_t& occludedLanes,
                                   uint32_t& fallbackLanes) {
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacketSize];
  for (int k = 0; k < kPacketSize; ++k) {
    valid[k] = laneValid[k] ? -1 : 0;
    setLane(rh, k, o, laneValid[k] ? dirs[k] : glm::vec3(0.0f, 0.0f, 1.0f), tNear, tFar);
  }
  rtcIntersect16(valid, scene.handle(), &context, &rh);
  const ExactFallbackCounts counts =
      retraceTerrainMisses(scene, valid, rh, tFar, fallbackLanes, fan);
  intersectMovingObjects(scene, valid, context, rh);
  occludedLanes = 0;
  for (int k = 0; k < kPacketSize; ++k)
    if (valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) occludedLanes |= 1u << k;
  return counts;
}

}  // namespace

ExactFallbackCounts occludedSegments(const Scene& scene, const glm::dvec3& origin,
                                     std::span<const glm::vec3> directions,
                                     std::span<const uint8_t> valid, float tNear, float tFar,
                                     std::span<uint8_t> occluded,
                                     std::span<uint8_t> fromFallback) {
  if (directions.size() % kPacketSize != 0 || valid.size() != directions.size() ||
      occluded.size() != directions.size() ||
      (!fromFallback.empty() && fromFallback.size() != directions.size())) {
    throw RuntimeFailure(fmt::format(
        "occludedSegments: {} directions (a multiple of 16), {} valid flags, {} outputs",
        directions.size(), valid.size(), occluded.size()));
  }
  const glm::vec3 o(origin);
  const size_t packets = directions.size() / kPacketSize;
  std::optional<HeightfieldTracer::Fan> fan;
  if (const HeightfieldTracer* tracer = scene.exactTerrainFallback())
    fan = tracer->fanFrom(glm::dvec3(o));
  AtomicFallbackCounts fallback;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, packets, 16), [&](const tbb::blocked_range<size_t>& r) {
        FlushDenormalsScope ftz;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring pixels' segments
        for (size_t p = r.begin(); p != r.end(); ++p) {
          const size_t first = p * kPacketSize;
          uint32_t occludedLanes = 0, fallbackLanes = 0;
          fallback.add(occludedPacket(scene, o, &directions[first], &valid[first], tNear, tFar,
                                      fan ? &*fan : nullptr, context, occludedLanes,
                                      fallbackLanes));
          for (int k = 0; k < kPacketSize; ++k) {
            occluded[first + size_t(k)] = uint8_t((occludedLanes >> k) & 1u);
            if (!fromFallback.empty())
              fromFallback[first + size_t(k)] = uint8_t((fallbackLanes >> k) & 1u);
          }
        }
      });
  return fallback.load();
}

}  // namespace warpcheck
