#pragma once
/// How many rays Embree reported as a miss (or as a hit at a non-finite distance) and the
/// exact terrain traversal (HeightfieldTracer) re-traced, per render or segment batch.
#include <cstdint>

namespace warpcheck {

struct ExactFallbackCounts {
  uint64_t traced = 0;  ///< Embree misses whose ray enters the terrain's bounding box
  uint64_t hits = 0;    ///< of those, rays the exact traversal found a terrain hit for

  ExactFallbackCounts& operator+=(const ExactFallbackCounts& other) {
    traced += other.traced;
    hits += other.hits;
    return *this;
  }
};

}  // namespace warpcheck
