#include <warpcheck/flow/vector_isa.h>

#include <atomic>

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/vector_rows.h>  // WARPCHECK_VECTOR_ISA_DISPATCH

namespace warpcheck {

namespace {

/// The override of the innermost live ScopedVectorIsa (Best: none). Atomic only so that a
/// flow model running on a worker thread reads a well-defined value; the class is documented
/// as main-thread-only.
std::atomic<VectorIsa>& overrideIsa() {
  static std::atomic<VectorIsa> isa{VectorIsa::Best};
  return isa;
}

VectorIsa widestAvailable() {
  static const VectorIsa widest = vectorIsaAvailable(VectorIsa::Avx512) ? VectorIsa::Avx512
                                  : vectorIsaAvailable(VectorIsa::Avx2) ? VectorIsa::Avx2
                                                                        : VectorIsa::Sse2;
  return widest;
}

}  // namespace

bool vectorIsaAvailable(VectorIsa isa) {
  switch (isa) {
#if defined(WARPCHECK_VECTOR_ISA_DISPATCH)
    case VectorIsa::Avx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case VectorIsa::Avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
#else
    case VectorIsa::Avx2:
    case VectorIsa::Avx512:
      return false;
#endif
    default:
      return true;
  }
}

VectorIsa activeVectorIsa() {
  const VectorIsa chosen = overrideIsa().load(std::memory_order_relaxed);
  return chosen == VectorIsa::Best ? widestAvailable() : chosen;
}

const char* vectorIsaName(VectorIsa isa) {
  switch (isa) {
    case VectorIsa::Sse2:
      return "sse2";
    case VectorIsa::Avx2:
      return "avx2";
    case VectorIsa::Avx512:
      return "avx512";
    default:
      return "best";
  }
}

ScopedVectorIsa::ScopedVectorIsa(VectorIsa isa) : previous_(overrideIsa().load()) {
  if (!vectorIsaAvailable(isa)) {
    throw RuntimeFailure(std::string("ScopedVectorIsa: ") + vectorIsaName(isa) +
                         " is not available on this CPU");
  }
  overrideIsa().store(isa);
}

ScopedVectorIsa::~ScopedVectorIsa() { overrideIsa().store(previous_); }

}  // namespace warpcheck
