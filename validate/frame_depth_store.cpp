#include <warpcheck/validate/frame_depth_store.h>

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>

namespace warpcheck {

namespace {

constexpr size_t kHugePageBytes = size_t(2) << 20;  // x86-64's transparent huge page
constexpr size_t kChunkBytes = size_t(64) << 20;

}  // namespace

void FrameDepthStore::FreeChunk::operator()(float* p) const { std::free(p); }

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
    // Whole huge pages, aligned to one, so every page of the chunk can be a huge page.
    const size_t bytes = std::max(kChunkBytes, (count * sizeof(float) + kHugePageBytes - 1) /
                                                   kHugePageBytes * kHugePageBytes);
    void* memory = std::aligned_alloc(kHugePageBytes, bytes);
    if (!memory) throw std::bad_alloc();
    madvise(memory, bytes, MADV_HUGEPAGE);  // a hint: without THP the chunk has small pages
    chunks_.emplace_back(static_cast<float*>(memory));
    chunkFloats_ = bytes / sizeof(float);
    usedFloats_ = 0;
  }
  float* at = chunks_.back().get() + usedFloats_;
  usedFloats_ += count;
  return at;
}

}  // namespace warpcheck
