#pragma once
/// A std::allocator for large tables read at random (the shader's vertex albedo): blocks of
/// 2 MB and more are 2 MB-aligned and advised to the kernel as transparent huge pages
/// (madvise(MADV_HUGEPAGE), which works where THP is "madvise", the Debian default), so that
/// random reads miss the TLB far less often. Smaller blocks, and systems that refuse the
/// advice, get ordinary pages: the contents never depend on it.
#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>

namespace warpcheck {

inline constexpr size_t kHugePageBytes = size_t(2) << 20;

template <typename T>
struct HugePageAllocator {
  using value_type = T;

  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < kHugePageBytes) return std::allocator<T>().allocate(n);
    const size_t rounded = (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
    void* p = std::aligned_alloc(kHugePageBytes, rounded);
    if (!p) throw std::bad_alloc();
    madvise(p, rounded, MADV_HUGEPAGE);  // advice only: ignoring a failure is correct
    return static_cast<T*>(p);
  }

  void deallocate(T* p, size_t n) noexcept {
    if (n * sizeof(T) < kHugePageBytes) {
      std::allocator<T>().deallocate(p, n);
    } else {
      std::free(p);
    }
  }

  template <typename U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace warpcheck
