#include <warpcheck/validate/experiment/frame_depth_store.h>

#include <warpcheck/raytrace/io/huge_page_allocator.h>

#include <algorithm>
#include <cstring>

namespace warpcheck {

namespace {

constexpr size_t kChunkFloats = (size_t(64) << 20) / sizeof(float);

}  // namespace

void FrameDepthStore::FreeChunk::operator()(float* p) const {
  HugePageAllocator<float>().deallocate(p, floats);
}

FrameDepthStore::FrameDepthStore(size_t budgetBytes) : budgetBytes_(budgetBytes) {}

bool FrameDepthStore::keep(int frame, std::span<const float> depth) {
  const size_t bytes = depth.size_bytes();
  if (keptBytes_ + bytes > budgetBytes_ || frames_.count(frame)) return false;
  float* copy = reserve(depth.size());
  std::memcpy(copy, depth.data(), bytes);
  keptBytes_ += bytes;
  frames_.emplace(frame, std::span<const float>(copy, depth.size()));
  return true;
}

std::span<const float> FrameDepthStore::find(int frame) const {
  const auto it = frames_.find(frame);
  return it == frames_.end() ? std::span<const float>() : it->second;
}

float* FrameDepthStore::reserve(size_t count) {
  if (chunks_.empty() || usedFloats_ + count > chunkFloats_) {
    const size_t floats = std::max(kChunkFloats, count);
    chunks_.emplace_back(HugePageAllocator<float>().allocate(floats), FreeChunk{floats});
    chunkFloats_ = floats;
    usedFloats_ = 0;
  }
  float* at = chunks_.back().get() + usedFloats_;
  usedFloats_ += count;
  return at;
}

}  // namespace warpcheck
