#pragma once
/// The depth images a sequence keeps for its longest-interval search (internal to sequence.cpp).
///
/// A paper run keeps about 900 frames (270 MB at 320x240). Copied into vectors of their own,
/// every page of them is faulted in one by one — 67 000 page faults, most of the run's kernel
/// time, on the thread that drives the sequence. Here they are copied into 64 MB chunks from
/// HugePageAllocator (raytrace/io/huge_page_allocator.h: transparent huge pages where the kernel
/// grants them), so a chunk costs a few dozen faults.
#include <cstddef>
#include <map>
#include <memory>
#include <span>
#include <vector>

namespace warpcheck {

class FrameDepthStore {
 public:
  /// Holds at most `budgetBytes` of depth values.
  explicit FrameDepthStore(size_t budgetBytes);

  /// Keeps a copy of `depth` as frame k's; false, keeping nothing, if that would exceed the
  /// budget or frame k is already kept.
  bool keep(int frame, std::span<const float> depth);

  /// Frame k's kept depth, or an empty span.
  std::span<const float> find(int frame) const;

 private:
  struct FreeChunk {  // gives a chunk back to HugePageAllocator
    size_t floats = 0;
    void operator()(float* p) const;
  };
  float* reserve(size_t count);

  size_t budgetBytes_, keptBytes_ = 0;
  std::vector<std::unique_ptr<float[], FreeChunk>> chunks_;
  size_t chunkFloats_ = 0, usedFloats_ = 0;  ///< size and fill of the newest chunk
  std::map<int, std::span<const float>> frames_;
};

}  // namespace warpcheck
