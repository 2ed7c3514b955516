#pragma once
/// Internal (not installed): the row loops of the dense flow models, compiled for each vector
/// ISA of vector_isa.h and dispatched at run time.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <warpcheck/flow/vector_isa.h>

namespace warpcheck {

namespace detail {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define WARPCHECK_VECTOR_ISA_DISPATCH 1
#define WARPCHECK_TARGET_AVX2 __attribute__((target("avx2"), noinline))
// prefer-vector-width=512: several of GCC's tunings for AVX-512 CPUs default to 256-bit vectors;
// ask for the full width. Clang has no such target option (and ignores the whole attribute if
// given one).
#if defined(__clang__)
#define WARPCHECK_TARGET_AVX512 \
  __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"), noinline))
#else
#define WARPCHECK_TARGET_AVX512 \
  __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq,prefer-vector-width=512"), noinline))
#endif
#endif

// The same row loop instantiated three times. `body` must be always_inline (and so must what
// it calls in its pixel loop): the compiler then compiles it inside each variant's target.
template <class Body>
[[gnu::noinline]] void rowsSse2(const Body& body, int begin, int end) {
  for (int j = begin; j != end; ++j) body(j);
}
#if defined(WARPCHECK_VECTOR_ISA_DISPATCH)
template <class Body>
WARPCHECK_TARGET_AVX2 void rowsAvx2(const Body& body, int begin, int end) {
  for (int j = begin; j != end; ++j) body(j);
}
template <class Body>
WARPCHECK_TARGET_AVX512 void rowsAvx512(const Body& body, int begin, int end) {
  for (int j = begin; j != end; ++j) body(j);
}
#endif

template <class Body>
void rowsWith(VectorIsa isa, const Body& body, int begin, int end) {
#if defined(WARPCHECK_VECTOR_ISA_DISPATCH)
  if (isa == VectorIsa::Avx512) return rowsAvx512(body, begin, end);
  if (isa == VectorIsa::Avx2) return rowsAvx2(body, begin, end);
#endif
  (void)isa;
  rowsSse2(body, begin, end);
}

}  // namespace detail

/// body(j) for every row j in [0, height), in parallel over TBB row ranges, compiled for
/// activeVectorIsa(). Declare the body `[&](int j) __attribute__((always_inline)) { … }`.
/// Rows are independent, so the result does not depend on the thread count.
template <class Body>
void forEachRowVectorized(int height, const Body& body) {
  const VectorIsa isa = activeVectorIsa();
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
    detail::rowsWith(isa, body, rows.begin(), rows.end());
  });
}

}  // namespace warpcheck
