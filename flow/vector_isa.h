#pragma once
/// Run-time choice of the vector instruction set for the dense per-pixel flow loops.
///
/// The library is built for baseline x86-64 (SSE2) so one binary runs on every Debian amd64
/// machine; the dense loops are compiled a second and third time for AVX2 and AVX-512 and the
/// widest one the CPU runs is chosen at run time. Why: the loops are division-bound at SSE2's
/// 4 floats per instruction (the depth-image warp divides twice per pixel), and 16 lanes make
/// them memory-bound (DESIGN.md §7; numbers in docs/flow-notes.md).
///
/// Every variant performs the same IEEE float operations in the same order on every lane —
/// +, −, ×, ÷ and conversions are correctly rounded on SSE2, AVX2 and AVX-512 alike, and the
/// project compiles with -ffp-contract=off, so no variant fuses a multiply-add — hence the
/// variants give bit-identical results (tests/flow/test_vector_isa.cpp checks every model).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace warpcheck {

enum class VectorIsa {
  Best,    ///< the widest this CPU runs (or the ScopedVectorIsa override)
  Sse2,    ///< baseline x86-64 (and the only variant off x86-64)
  Avx2,    ///< AVX2 and FMA: 8 floats / 4 doubles per register
  Avx512,  ///< AVX-512 F/VL/BW/DQ: 16 floats / 8 doubles
};

/// Whether this CPU (and build) runs `isa`; Best and Sse2 always.
bool vectorIsaAvailable(VectorIsa isa);

/// The ISA the dense loops use now: the override of the innermost live ScopedVectorIsa, else
/// the widest available. Never Best.
VectorIsa activeVectorIsa();

/// Printable name: "sse2", "avx2", "avx512" (or "best").
const char* vectorIsaName(VectorIsa isa);

/// For tests and benchmarks: while alive, activeVectorIsa() returns `isa` (which must be
/// available; RuntimeFailure otherwise; Best restores the automatic choice). Process-wide and
/// not thread-safe: create it on the main thread while no flow model is running.
class ScopedVectorIsa {
 public:
  explicit ScopedVectorIsa(VectorIsa isa);
  ~ScopedVectorIsa();
  ScopedVectorIsa(const ScopedVectorIsa&) = delete;
  ScopedVectorIsa& operator=(const ScopedVectorIsa&) = delete;

 private:
  VectorIsa previous_;
};

namespace detail {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define WARPCHECK_VECTOR_ISA_DISPATCH 1
#define WARPCHECK_TARGET_AVX2 __attribute__((target("avx2"), noinline))
// GCC's generic tuning would vectorise with 256-bit registers even here; Clang has no such
// target option (and ignores the whole attribute if given one).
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
