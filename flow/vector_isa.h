#pragma once
/// Run-time choice of the vector instruction set for the dense per-pixel flow loops.
///
/// The library is built for baseline x86-64 (SSE2) so one binary runs on every Debian amd64
/// machine; the dense loops are compiled a second and third time for AVX2 and AVX-512 and the
/// widest one the CPU runs is chosen at run time. Why: the loops are division-bound at SSE2's
/// 4 floats per instruction (the depth-image warp divides twice per pixel), and 16 lanes make
/// them memory-bound (docs/design.md §7; numbers in docs/flow-notes.md).
///
/// Every variant performs the same IEEE float operations in the same order on every lane —
/// +, −, ×, ÷ and conversions are correctly rounded on SSE2, AVX2 and AVX-512 alike, and the
/// project compiles with -ffp-contract=off, so no variant fuses a multiply-add — hence the
/// variants give bit-identical results (tests/flow/test_vector_isa.cpp checks every model).
/// One exception: the sign bit of a NaN output (bad depth, behind the camera) is unspecified,
/// as the compiler may move a negation across a NaN or choose which NaN operand propagates;
/// a NaN is a NaN in every variant.
/// The row dispatch itself is flow/vector_rows.h (internal, not installed).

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

}  // namespace warpcheck
