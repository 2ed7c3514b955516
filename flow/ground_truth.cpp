#include <warpcheck/flow/ground_truth.h>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <vector>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/flow/motion.h>
#include <warpcheck/flow/object_flow.h>
#include <warpcheck/raytrace/render/renderer.h>
#include <warpcheck/raytrace/scene/scene.h>

namespace warpcheck {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Rows per TBB task: a 1920-wide row is ~25 kB of output, so 8 rows keep the task overhead
// (~1 µs) below 1 % while leaving enough tasks (135 at 1080p) for load balance.
constexpr int kRowGrain = 8;

/// R and t of P_k = R P_b + t, unpacked once (glm is column-major: m[col][row]).
struct Rigid {
  double r[3][3];  ///< r[row][col]
  double t[3];
  explicit Rigid(const glm::dmat4& m) {
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) r[row][col] = m[col][row];
      t[row] = m[3][row];
    }
  }
};

/// Per-column inputs shared by every row: xNorm = (i + 0.5 − cx) / fx and uSource = i + 0.5
/// (the source pixel centre), each padded with kColumnPad zeros for the kernels' row tails.
struct ColumnTables {
  const double* xNorm;
  const double* uSource;
};
constexpr int kColumnPad = 16;

void checkDepthSize(const Intrinsics& intr, std::span<const float> depth) {
  if (intr.width < 1 || intr.height < 1 || depth.size() != size_t(intr.pixelCount())) {
    throw InputError("", "baseDepth",
                     fmt::format("{} depth values for a {}x{} image (need width*height)",
                                 depth.size(), intr.width, intr.height));
  }
}

[[noreturn]] void throwBadDepth(const Intrinsics& intr, std::span<const float> depth) {
  for (size_t k = 0; k < depth.size(); ++k) {
    if (!(depth[k] > 0.0f)) {
      throw InputError(
          "",
          fmt::format("baseDepth pixel ({}, {})", k % size_t(intr.width), k / size_t(intr.width)),
          fmt::format("depth {} is not > 0 or +inf (docs/design.md §2)", depth[k]));
    }
  }
  throw RuntimeFailure("groundTruthFlow: bad depth flagged but not found");
}

// ---- The dense kernel -------------------------------------------------------------------------
//
// N doubles per register: N = 2 (SSE2, every x86-64) and N = 4 (a function compiled for AVX2)
// with GCC/Clang vector extensions, N = 8 (AVX-512F/DQ) with intrinsics; chosen at run time.
// Why not plain scalar code: GCC neither if-converts the FP comparisons of the class logic
// under its default -ftrapping-math nor vectorises the float → double mix for baseline x86-64;
// that scalar loop cost ~5 ns/px per core, ~5x the AVX-512 kernel (docs/groundtruth-notes.md).
//
// Bit-identical across the AVX2 and AVX-512 kernels and all lanes: every lane performs the same
// IEEE double operations in the same order (+, −, ×, ÷, min, float↔double conversions and the
// fused multiply-add are all correctly rounded). The multiply-adds are explicit vfmadd, never
// contracted by the compiler (the project builds with -ffp-contract=off). Why fused: 8 of the
// kernel's ~40 vector instructions per 8 pixels go away (22 % faster), and each saves a
// rounding. The SSE2 fallback (CPUs without AVX2 — old or low-end, which mostly lack FMA too)
// multiplies and adds separately: std::fma there would be a software routine, slower than
// numpy. Its results may differ from the FMA kernels' by the last bit of a double, so rarely
// by one float ulp of the stored flow (tested); they are still identical across runs and
// thread counts, like everything here.
// The row tail runs through the same kernel on padded copies.
//
// The 32- and 64-byte vectors only pass between always-inlined functions of this file, so
// GCC's ABI note for them (-Wpsabi) concerns no interface.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (their _mm512_undefined_* pass-through
// operands of unmasked intrinsics); nothing here reads an uninitialised value.
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// Explicit specialisations: GCC ignores vector_size with a template-dependent size.
template <int N>
struct Lanes;
template <>
struct Lanes<2> {
  using D = double __attribute__((vector_size(16)));
  using L = int64_t __attribute__((vector_size(16)));
  using F = float __attribute__((vector_size(8)));
};
template <>
struct Lanes<4> {
  using D = double __attribute__((vector_size(32)));
  using L = int64_t __attribute__((vector_size(32)));
  using F = float __attribute__((vector_size(16)));
};

/// Sky depth stand-in: P_k = 2^996 (R d) + t. Scaling by a power of two is exact, and t
/// (metres) is far below half an ulp of 2^996 |d| for any |d| component above 1e-280, so
/// X_k / Z_k equals the rotated direction's ratio exactly: "rotate the direction only" at the
/// cost of one min() instead of two selects. 2^996 · |d| stays finite for |d| < 2^27.
constexpr double kSkyScale = 0x1p996;

/// The kernel's constants, with the focal lengths folded into R and t:
/// (fx X_k, fy Y_k, Z_k) = Rf (Z d) + tf, d = (xNorm, yNorm, 1). rowX, rowY, rowZ (Rf's yNorm
/// and 1 parts) and vSource change per row (setRow), the rest once per frame.
template <int N>
struct RowConstants {
  using D = typename Lanes<N>::D;
  D r00, r10, r20, rowX, rowY, rowZ, tx, ty, tz, cx, cy, width, height, vSource;
};

template <int N>
[[gnu::always_inline]] inline typename Lanes<N>::D broadcast(double x) {
  typename Lanes<N>::D v;
  for (int l = 0; l < N; ++l) v[l] = x;
  return v;
}

template <int N>
[[gnu::always_inline]] inline typename Lanes<N>::L broadcastL(int64_t x) {
  typename Lanes<N>::L v;
  for (int l = 0; l < N; ++l) v[l] = x;
  return v;
}

/// The row-dependent scalars: Rf (0, yNorm, 1) and the source row centre v = row + 0.5.
struct RowPart {
  double x, y, z, vSource;
};

[[gnu::always_inline]] inline RowPart rowPart(const Intrinsics& intr, const Rigid& g, int row) {
  const double yNorm = (row + 0.5 - intr.cy) / intr.fy;
  return {intr.fx * (g.r[0][1] * yNorm + g.r[0][2]), intr.fy * (g.r[1][1] * yNorm + g.r[1][2]),
          g.r[2][1] * yNorm + g.r[2][2], row + 0.5};
}

template <int N>
[[gnu::always_inline]] inline void setRow(RowConstants<N>& k, const RowPart& p) {
  k.rowX = broadcast<N>(p.x);
  k.rowY = broadcast<N>(p.y);
  k.rowZ = broadcast<N>(p.z);
  k.vSource = broadcast<N>(p.vSource);
}

/// The per-frame constants (the row part is set by setRow).
template <int N>
[[gnu::always_inline]] inline RowConstants<N> frameConstants(const Intrinsics& intr,
                                                             const Rigid& g) {
  const double scale[3] = {intr.fx, intr.fy, 1.0};
  double col0[3], t[3];
  for (int r = 0; r < 3; ++r) {
    col0[r] = scale[r] * g.r[r][0];
    t[r] = scale[r] * g.t[r];
  }
  RowConstants<N> k;
  k.r00 = broadcast<N>(col0[0]);
  k.r10 = broadcast<N>(col0[1]);
  k.r20 = broadcast<N>(col0[2]);
  k.tx = broadcast<N>(t[0]);
  k.ty = broadcast<N>(t[1]);
  k.tz = broadcast<N>(t[2]);
  // + 0.0 turns a principal point of -0.0 into +0.0 (same value), so uk and vk are never -0.0
  // (the AVX-512 in-frame test relies on it).
  k.cx = broadcast<N>(intr.cx + 0.0);
  k.cy = broadcast<N>(intr.cy + 0.0);
  k.width = broadcast<N>(intr.width);
  k.height = broadcast<N>(intr.height);
  return k;
}

/// r = a·b + c: two roundings on SSE2, one (fused) on AVX2 and AVX-512 (see the note above).
[[gnu::always_inline]] inline void fusedMulAddInto(Lanes<2>::D& r, const Lanes<2>::D& a,
                                                   const Lanes<2>::D& b, const Lanes<2>::D& c) {
  r = a * b + c;
}
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
// Not always_inline: GCC would then insist on inlining it into the default-target template
// that calls it; the AVX2 row function is `flatten`, which inlines it there instead. Through
// references only: Clang rejects 32-byte vectors passed or returned by value between a
// function without AVX and one with it.
__attribute__((target("avx2,fma"))) inline void fusedMulAddInto(Lanes<4>::D& r,
                                                                const Lanes<4>::D& a,
                                                                const Lanes<4>::D& b,
                                                                const Lanes<4>::D& c) {
  r = Lanes<4>::D(_mm256_fmadd_pd(__m256d(a), __m256d(b), __m256d(c)));
}
#endif
template <int N>
[[gnu::always_inline]] inline typename Lanes<N>::D fusedMulAdd(const typename Lanes<N>::D& a,
                                                               const typename Lanes<N>::D& b,
                                                               const typename Lanes<N>::D& c) {
  typename Lanes<N>::D r;
  fusedMulAddInto(r, a, b, c);
  return r;
}

/// Bit k of `bits` to bit 0 of byte k (k < 4): the shifted copies k + 7j never collide.
[[gnu::always_inline]] inline uint32_t spreadBitsToBytes(uint32_t bits) {
  return (bits * 0x204081u) & 0x01010101u;
}

/// Writes the N class bytes, precedence Sky > Behind > OutOfFrame > Visible (ground_truth.h):
/// 2 = OutOfFrame, 2 | 3 = 3 = Behind, and Sky (4) replaces whatever the low bits say.
template <int N>
[[gnu::always_inline]] inline void storeClasses(uint8_t* out, const typename Lanes<N>::L& inFrame,
                                                const typename Lanes<N>::L& behind,
                                                const typename Lanes<N>::L& sky) {
  static_assert(int(PixelClass::OutOfFrame) == 2 && int(PixelClass::Behind) == 3 &&
                int(PixelClass::Sky) == 4 && int(PixelClass::Visible) == 0);
#if defined(__x86_64__)
  // Lane signs to bits with movmskpd (a generic narrowing convert is scalarised by GCC).
  using D = typename Lanes<N>::D;
  uint32_t in, be, sk;
  // SSE2's movmskpd on 2-lane halves: Clang rejects the AVX builtin in a function template
  // without the AVX target, and the half extraction is one instruction.
  const auto laneSigns = [](const D& mask) {
    using D2 = typename Lanes<2>::D;
    uint32_t bits = 0;
    for (int h = 0; h < N / 2; ++h) {
      D2 half;
      __builtin_memcpy(&half, reinterpret_cast<const char*>(&mask) + h * sizeof(D2), sizeof half);
      bits |= uint32_t(__builtin_ia32_movmskpd(half)) << (2 * h);
    }
    return bits;
  };
  in = laneSigns(D(inFrame));
  be = laneSigns(D(behind));
  sk = laneSigns(D(sky));
  const uint32_t all = (1u << N) - 1;
  const uint32_t s = spreadBitsToBytes(sk);
  uint32_t bytes = (spreadBitsToBytes(~in & all) * 2) | (spreadBitsToBytes(be) * 3);
  bytes = (bytes & ~(s * 0xFFu)) | (s * 4);
  __builtin_memcpy(out, &bytes, N);  // x86 is little-endian: byte l is lane l
#else
  using L = typename Lanes<N>::L;
  L cls = (~inFrame & broadcastL<N>(2)) | (behind & broadcastL<N>(3));
  cls = (~sky & cls) | (sky & broadcastL<N>(4));
  for (int l = 0; l < N; ++l) out[l] = uint8_t(cls[l]);
#endif
}

/// N pixels of the exact reprojection (docs/design.md §3) whose source columns have the centres
/// uSourceIn[0 .. N); accumulates lanes whose depth is not > 0 (NaN included) into `bad`.
template <int N>
[[gnu::always_inline]] inline void reprojectLanes(const RowConstants<N>& k, const float* depth,
                                                  const double* xNorm, const double* uSourceIn,
                                                  float* outU, float* outV, uint8_t* outMask,
                                                  typename Lanes<N>::L& bad) {
  using D = typename Lanes<N>::D;
  using L = typename Lanes<N>::L;
  using F = typename Lanes<N>::F;
  F zf;
  D xn, uSource;
  __builtin_memcpy(&zf, depth, sizeof zf);
  __builtin_memcpy(&xn, xNorm, sizeof xn);
  __builtin_memcpy(&uSource, uSourceIn, sizeof uSource);
  const D z = __builtin_convertvector(zf, D);
  const D zero = broadcast<N>(0.0);
  bad |= ~(z > zero);
  const L sky = z == broadcast<N>(kInf);
  const D scale = z < broadcast<N>(kSkyScale) ? z : broadcast<N>(kSkyScale);  // min: sky → 2^996
  const D xk = fusedMulAdd<N>(scale, fusedMulAdd<N>(k.r00, xn, k.rowX), k.tx);  // fx X_k
  const D yk = fusedMulAdd<N>(scale, fusedMulAdd<N>(k.r10, xn, k.rowY), k.ty);  // fy Y_k
  const D zk = fusedMulAdd<N>(scale, fusedMulAdd<N>(k.r20, xn, k.rowZ), k.tz);  // Z_k
  const L behind = ~(zk > zero);                                                // Z_k <= 0 (or NaN)
  const D invZ = broadcast<N>(1.0) / zk;
  const D uk = fusedMulAdd<N>(xk, invZ, k.cx);
  const D vk = fusedMulAdd<N>(yk, invZ, k.cy);
  const L inFrame = (uk >= zero) & (uk < k.width) & (vk >= zero) & (vk < k.height);
  // NaN flow where behind (a lane-wise select by bit masks).
  const L nanBits = L(broadcast<N>(kNaN));
  const D flowU = D((L(uk - uSource) & ~behind) | (nanBits & behind));
  const D flowV = D((L(vk - k.vSource) & ~behind) | (nanBits & behind));
  const F fu = __builtin_convertvector(flowU, F), fv = __builtin_convertvector(flowV, F);
  __builtin_memcpy(outU, &fu, sizeof fu);
  __builtin_memcpy(outV, &fv, sizeof fv);
  storeClasses<N>(outMask, inFrame, behind, sky);
}

/// Base-image rows [begin, end) of the whole-image arrays (row-major, `width` per row).
struct ImageRows {
  const float* depth;
  float* u;
  float* v;
  uint8_t* mask;
  int width, begin, end;
};

/// One image row of n pixels; returns true if any depth in the row is invalid.
template <int N>
[[gnu::always_inline]] inline bool groundTruthRowN(const RowConstants<N>& k, int n,
                                                   const ColumnTables& columns, const float* depth,
                                                   float* outU, float* outV, uint8_t* outMask) {
  using L = typename Lanes<N>::L;
  const double* xNorm = columns.xNorm;
  const double* uSource = columns.uSource;
  L bad = broadcastL<N>(0);
  const int full = n - n % N;
  for (int i = 0; i < full; i += N) {
    reprojectLanes<N>(k, depth + i, xNorm + i, uSource + i, outU + i, outV + i, outMask + i,
                      bad);
  }
  if (full < n) {
    // Tail: the same kernel on padded copies (padding depth 1 is valid and discarded).
    float z[N], u[N], v[N];
    uint8_t m[N];
    for (int l = 0; l < N; ++l) z[l] = full + l < n ? depth[full + l] : 1.0f;
    reprojectLanes<N>(k, z, xNorm + full, uSource + full, u, v, m, bad);
    for (int i = full; i < n; ++i) {
      outU[i] = u[i - full];
      outV[i] = v[i - full];
      outMask[i] = m[i - full];
    }
  }
  int64_t any = 0;
  for (int l = 0; l < N; ++l) any |= bad[l];
  return any != 0;
}

/// The rows of `rows`, the frame constants set up once; true if any depth is invalid.
template <int N>
[[gnu::always_inline]] inline bool groundTruthRowsN(const Intrinsics& intr, const Rigid& g,
                                                    const ColumnTables& columns,
                                                    const ImageRows& rows) {
  RowConstants<N> k = frameConstants<N>(intr, g);
  bool bad = false;
  for (int j = rows.begin; j < rows.end; ++j) {
    setRow<N>(k, rowPart(intr, g, j));
    const size_t o = size_t(j) * size_t(rows.width);
    bad |= groundTruthRowN<N>(k, rows.width, columns, rows.depth + o, rows.u + o, rows.v + o,
                              rows.mask + o);
  }
  return bad;
}

using RowsFunction = bool (*)(const Intrinsics&, const Rigid&, const ColumnTables&,
                              const ImageRows&);

bool groundTruthRowsSse2(const Intrinsics& intr, const Rigid& g, const ColumnTables& columns,
                         const ImageRows& rows) {
  return groundTruthRowsN<2>(intr, g, columns, rows);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("avx2,fma"), flatten)) bool groundTruthRowsAvx2(
    const Intrinsics& intr, const Rigid& g, const ColumnTables& columns, const ImageRows& rows) {
  return groundTruthRowsN<4>(intr, g, columns, rows);
}

// AVX-512 with intrinsics: GCC 12 splits generic 64-byte vector comparisons into scalar code,
// so this path spells out the same operations (same order, same IEEE semantics: the generic
// `z < K ? z : K` is exactly vminpd's rule, signalling vs quiet compares differ only in
// exception flags, and the in-frame test on bit patterns equals the IEEE one: widthBits).
// Masks live in k registers; byte blends build the classes 16 at a time.
struct RowConstants8 {
  __m512d r00, r10, r20, rowX, rowY, rowZ, tx, ty, tz, cx, cy, vSource;
  /// The bit patterns of width and height as unsigned integers. For doubles x and W > 0,
  /// `0 <= x < W` equals `bits(x) < bits(W)` unsigned: non-negative doubles order like their
  /// bits, negative ones and NaN (sign bit or all-ones exponent) compare above W. The one
  /// exception, x = -0.0, cannot occur: uk = uk' + cx with cx never -0.0 (frameConstants), and
  /// an exact-zero sum is +0 unless both addends are -0 (IEEE 754 §6.3).
  __m512i widthBits, heightBits;
};

/// Lane masks of 8 reprojected pixels, for the class bytes.
struct LaneMasks8 {
  __mmask8 front, inFrame;
};

/// 8 pixels of the exact reprojection (the generic reprojectLanes, lane for lane); the depth
/// checks and the class bytes are done 16 pixels at a time by the caller.
__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl"), always_inline)) inline LaneMasks8
reprojectLanes8(const RowConstants8& k, const float* depth, const double* xNorm,
                const double* uSource, float* outU, float* outV) {
  const __m512d z = _mm512_cvtps_pd(_mm256_loadu_ps(depth));
  const __m512d xn = _mm512_loadu_pd(xNorm);
  const __m512d zero = _mm512_setzero_pd();
  const __m512d scale = _mm512_min_pd(z, _mm512_set1_pd(kSkyScale));
  const __m512d xk = _mm512_fmadd_pd(scale, _mm512_fmadd_pd(k.r00, xn, k.rowX), k.tx);
  const __m512d yk = _mm512_fmadd_pd(scale, _mm512_fmadd_pd(k.r10, xn, k.rowY), k.ty);
  const __m512d zk = _mm512_fmadd_pd(scale, _mm512_fmadd_pd(k.r20, xn, k.rowZ), k.tz);
  LaneMasks8 m;
  m.front = _mm512_cmp_pd_mask(zk, zero, _CMP_GT_OQ);
  const __m512d invZ = _mm512_div_pd(_mm512_set1_pd(1.0), zk);
  const __m512d uk = _mm512_fmadd_pd(xk, invZ, k.cx);
  const __m512d vk = _mm512_fmadd_pd(yk, invZ, k.cy);
  // 0 <= uk < width as one unsigned compare of the bit patterns (see widthBits).
  m.inFrame = _mm512_cmplt_epu64_mask(_mm512_castpd_si512(uk), k.widthBits);
  m.inFrame = _mm512_mask_cmplt_epu64_mask(m.inFrame, _mm512_castpd_si512(vk), k.heightBits);
  const __m512d nan = _mm512_set1_pd(kNaN);
  const __m512d flowU = _mm512_mask_sub_pd(nan, m.front, uk, _mm512_loadu_pd(uSource));
  const __m512d flowV = _mm512_mask_sub_pd(nan, m.front, vk, k.vSource);
  _mm256_storeu_ps(outU, _mm512_cvtpd_ps(flowU));
  _mm256_storeu_ps(outV, _mm512_cvtpd_ps(flowV));
  return m;
}

/// 16 pixels: two halves of 8 doubles, with the depth tests and the class bytes done once on
/// 16 floats / 16 bytes (the conversion to double is exact, so z > 0 and z == inf are the
/// same tests on either). Accumulates the lanes whose depth is not > 0 (NaN included).
__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl"), always_inline)) inline void
reprojectLanes16(const RowConstants8& k, const float* depth, const double* xNorm,
                 const double* uSource, float* outU, float* outV, uint8_t* outMask,
                 __mmask16& bad) {
  const __m512 zf = _mm512_loadu_ps(depth);
  bad = __mmask16(bad | __mmask16(~_mm512_cmp_ps_mask(zf, _mm512_setzero_ps(), _CMP_GT_OQ)));
  const __mmask16 sky = _mm512_cmp_ps_mask(zf, _mm512_set1_ps(float(kInf)), _CMP_EQ_OQ);
  const LaneMasks8 lo = reprojectLanes8(k, depth, xNorm, uSource, outU, outV);
  const LaneMasks8 hi = reprojectLanes8(k, depth + 8, xNorm + 8, uSource + 8, outU + 8, outV + 8);
  const __mmask16 inFrame = _mm512_kunpackb(hi.inFrame, lo.inFrame);
  const __mmask16 front = _mm512_kunpackb(hi.front, lo.front);
  // Same class rule as storeClasses, as three byte blends under the lane masks (AVX-512BW/VL):
  // OutOfFrame (2) unless in frame, Behind (3) unless in front, then Sky (4).
  __m128i cls = _mm_mask_mov_epi8(_mm_set1_epi8(2), inFrame, _mm_setzero_si128());
  cls = _mm_mask_mov_epi8(_mm_set1_epi8(3), front, cls);
  cls = _mm_mask_mov_epi8(cls, sky, _mm_set1_epi8(4));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(outMask), cls);
}

/// One image row of n pixels; returns true if any depth in the row is invalid.
__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl"), always_inline)) inline bool
groundTruthRow8(const RowConstants8& k, int n, const ColumnTables& columns, const float* depth,
                float* outU, float* outV, uint8_t* outMask) {
  __mmask16 bad = 0;
  const int full = n - n % 16;
  const double* xNorm = columns.xNorm;
  const double* uSource = columns.uSource;
  for (int i = 0; i < full; i += 16) {
    reprojectLanes16(k, depth + i, xNorm + i, uSource + i, outU + i, outV + i, outMask + i, bad);
  }
  if (full < n) {
    float z[16], u[16], v[16];
    uint8_t m[16];
    for (int l = 0; l < 16; ++l) z[l] = full + l < n ? depth[full + l] : 1.0f;
    reprojectLanes16(k, z, xNorm + full, uSource + full, u, v, m, bad);
    for (int i = full; i < n; ++i) {
      outU[i] = u[i - full];
      outV[i] = v[i - full];
      outMask[i] = m[i - full];
    }
  }
  return bad != 0;
}

__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl"))) bool groundTruthRowsAvx512(
    const Intrinsics& intr, const Rigid& g, const ColumnTables& columns, const ImageRows& rows) {
  // The same constants as the generic kernel, broadcast to 8 lanes.
  const RowConstants<2> c = frameConstants<2>(intr, g);
  RowConstants8 k;
  k.r00 = _mm512_set1_pd(c.r00[0]);
  k.r10 = _mm512_set1_pd(c.r10[0]);
  k.r20 = _mm512_set1_pd(c.r20[0]);
  k.tx = _mm512_set1_pd(c.tx[0]);
  k.ty = _mm512_set1_pd(c.ty[0]);
  k.tz = _mm512_set1_pd(c.tz[0]);
  k.cx = _mm512_set1_pd(c.cx[0]);
  k.cy = _mm512_set1_pd(c.cy[0]);
  k.widthBits = _mm512_castpd_si512(_mm512_set1_pd(c.width[0]));
  k.heightBits = _mm512_castpd_si512(_mm512_set1_pd(c.height[0]));
  bool bad = false;
  for (int j = rows.begin; j < rows.end; ++j) {
    const RowPart p = rowPart(intr, g, j);
    k.rowX = _mm512_set1_pd(p.x);
    k.rowY = _mm512_set1_pd(p.y);
    k.rowZ = _mm512_set1_pd(p.z);
    k.vSource = _mm512_set1_pd(p.vSource);
    const size_t o = size_t(j) * size_t(rows.width);
    bad |= groundTruthRow8(k, rows.width, columns, rows.depth + o, rows.u + o, rows.v + o,
                           rows.mask + o);
  }
  return bad;
}
#endif

/// The rows kernel for `isa` (Best: activeVectorIsa()); all give the same results.
RowsFunction groundTruthRowsFunction(VectorIsa isa) {
  if (!vectorIsaAvailable(isa)) {
    throw RuntimeFailure("groundTruthFlow: the requested vector kernel is not available here");
  }
  if (isa == VectorIsa::Best) isa = activeVectorIsa();
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (isa == VectorIsa::Avx512) return groundTruthRowsAvx512;
  if (isa == VectorIsa::Avx2) return groundTruthRowsAvx2;
#endif
  return groundTruthRowsSse2;
}

#pragma GCC diagnostic pop

void ensureAllocated(FlowField& out, int width, int height) {
  const size_t n = size_t(width) * size_t(height);
  // Every element is overwritten below, so reuse the buffers when the size already matches
  // (allocate() would spend a full extra pass filling NaN).
  if (out.width == width && out.height == height && out.u.size() == n && out.v.size() == n &&
      out.mask.size() == n) {
    return;
  }
  out.allocate(width, height, WithMask::kYes);
}

}  // namespace

void groundTruthFlow(const Intrinsics& intr, std::span<const float> baseDepth,
                     const glm::dmat4& targetFromBase, FlowField& out) {
  detail::groundTruthFlowWith(VectorIsa::Best, intr, baseDepth, targetFromBase, out);
}

void detail::groundTruthFlowWith(VectorIsa isa, const Intrinsics& intr,
                                 std::span<const float> baseDepth, const glm::dmat4& targetFromBase,
                                 FlowField& out) {
  checkDepthSize(intr, baseDepth);
  ensureAllocated(out, intr.width, intr.height);
  const Rigid g(targetFromBase);
  std::vector<double> xNorm(size_t(intr.width + kColumnPad), 0.0);
  std::vector<double> uSource(xNorm.size(), 0.0);
  for (int i = 0; i < intr.width; ++i) {
    xNorm[size_t(i)] = (i + 0.5 - intr.cx) / intr.fx;
    uSource[size_t(i)] = i + 0.5;
  }
  const ColumnTables columns{xNorm.data(), uSource.data()};

  std::atomic<bool> badDepth{false};
  const RowsFunction kernel = groundTruthRowsFunction(isa);
  tbb::parallel_for(tbb::blocked_range<int>(0, intr.height, kRowGrain),
                    [&](const tbb::blocked_range<int>& range) {
                      const ImageRows rows{baseDepth.data(), out.u.data(), out.v.data(),
                                           out.mask.data(),   intr.width,   range.begin(),
                                           range.end()};
                      if (kernel(intr, g, columns, rows)) {
                        badDepth.store(true, std::memory_order_relaxed);
                      }
                    });
  if (badDepth.load()) throwBadDepth(intr, baseDepth);
}

namespace {

/// markOcclusions' working buffers: the 4x4 tiles holding a Visible pixel and one lane per
/// pixel of them.
struct OcclusionBuffers {
  std::vector<uint8_t> tileHasVisible;
  std::vector<uint32_t> tiles;
  std::vector<glm::vec3> directions;
  std::vector<uint8_t> valid, occluded;
};

}  // namespace

ExactFallbackCounts markOcclusions(const Scene& scene, const Camera& base, const Camera& target,
                                   std::span<const float> baseDepth, FlowField& inout,
                                   const OcclusionOptions& options,
                                   std::span<const uint32_t> baseObject,
                                   const PairObjectMotion* motion) {
  const Intrinsics& intr = base.intrinsics;
  checkDepthSize(intr, baseDepth);
  const size_t n = size_t(intr.pixelCount());
  if (motion != nullptr && baseObject.size() != n)
    throw InputError("", "baseObject",
                     fmt::format("{} object values for a {}x{} image", baseObject.size(),
                                 intr.width, intr.height));
  if (inout.width != intr.width || inout.height != intr.height || inout.mask.size() != n) {
    throw InputError(
        "", "flow mask",
        fmt::format("flow {}x{} with {} mask entries does not match the {}x{} base "
                    "camera",
                    inout.width, inout.height, inout.mask.size(), intr.width, intr.height));
  }
  if (!(options.relTol >= 0.0 && options.relTol < 1.0) ||
      !(options.tNear >= 0.0f && options.tNear < 1.0f)) {
    throw InputError(
        "", "OcclusionOptions",
        fmt::format("relTol {} and tNear {} must lie in [0, 1)", options.relTol, options.tNear));
  }

  // One rtcOccluded16 packet per 4x4 pixel tile holding a Visible pixel (neighbouring segments
  // share an origin and nearly a direction, so a tile's packet stays coherent); the segment runs
  // from the target camera centre to each pixel's world point: t = 1 lands on the point.
  constexpr int kSide = 4, kLanes = kSide * kSide;
  const int tilesX = (intr.width + kSide - 1) / kSide, tilesY = (intr.height + kSide - 1) / kSide;
  const auto pixelOf = [&](uint32_t tile, int lane) -> long long {
    const int i = int(tile % uint32_t(tilesX)) * kSide + lane % kSide;
    const int j = int(tile / uint32_t(tilesX)) * kSide + lane / kSide;
    if (i >= intr.width || j >= intr.height) return -1;
    const size_t k = size_t(j) * size_t(intr.width) + size_t(i);
    return inout.mask[k] == uint8_t(PixelClass::Visible) ? (long long)k : -1;
  };
  // Buffers kept per thread between calls: a sequence marks occlusions frame after frame at one
  // size, and fresh buffers cost page faults (5-8 % of the pass at 1080p, perf).
  // (The lambdas below reach them through references: a thread_local named inside a TBB task
  // would be the worker thread's own copy.)
  thread_local OcclusionBuffers buffers;
  std::vector<uint8_t>& tileHasVisible = buffers.tileHasVisible;
  tileHasVisible.resize(size_t(tilesX) * size_t(tilesY));
  tbb::parallel_for(size_t(0), tileHasVisible.size(), [&](size_t t) {
    uint8_t any = 0;
    for (int lane = 0; lane < kLanes && !any; ++lane) any = pixelOf(uint32_t(t), lane) >= 0;
    tileHasVisible[t] = any;
  });
  std::vector<uint32_t>& tiles = buffers.tiles;
  tiles.clear();
  for (size_t t = 0; t < tileHasVisible.size(); ++t)
    if (tileHasVisible[t]) tiles.push_back(uint32_t(t));
  const glm::dvec3 origin = target.position();
  const glm::dmat4& worldFromBase = base.worldFromCamera;
  const size_t lanes = tiles.size() * kLanes;
  std::vector<glm::vec3>& directions = buffers.directions;
  std::vector<uint8_t>&valid = buffers.valid, &occluded = buffers.occluded;
  directions.resize(lanes);
  valid.resize(lanes);
  occluded.resize(lanes);
  tbb::parallel_for(size_t(0), tiles.size(), [&](size_t s) {
    for (int lane = 0; lane < kLanes; ++lane) {
      const long long k = pixelOf(tiles[s], lane);
      const size_t out = s * kLanes + size_t(lane);
      valid[out] = k >= 0;
      if (k < 0) continue;
      const double u = double(size_t(k) % size_t(intr.width)) + 0.5;
      const double v = double(size_t(k) / size_t(intr.width)) + 0.5;
      const glm::dvec3 pBase = base.unproject({u, v}, double(baseDepth[size_t(k)]));
      glm::dvec3 pWorld = glm::dvec3(worldFromBase * glm::dvec4(pBase, 1.0));
      if (motion != nullptr && motion->moves(baseObject[size_t(k)]))
        pWorld = glm::dvec3(motion->of(baseObject[size_t(k)]) * glm::dvec4(pWorld, 1.0));
      directions[out] = glm::vec3(pWorld - origin);
    }
  });
  // Hits at t < 1 - relTol occlude: the largest float below it as the inclusive tfar, so a
  // float hit distance t is counted exactly when double(t) < 1 - relTol.
  const double occludedBelow = 1.0 - options.relTol;
  float tFar = float(occludedBelow);
  if (double(tFar) >= occludedBelow) tFar = std::nextafter(tFar, 0.0f);
  ExactFallbackCounts fallback = occludedSegments(scene, origin, directions, valid,
                                                  options.tNear, tFar, occluded);
  // `hits`: segments the fallback made occluded (it traces only below tFar, so no self-hits).
  for (size_t s = 0; s < tiles.size(); ++s) {
    for (int lane = 0; lane < kLanes; ++lane) {
      const size_t out = s * kLanes + size_t(lane);
      if (valid[out] && occluded[out])
        inout.mask[size_t(pixelOf(tiles[s], lane))] = uint8_t(PixelClass::Occluded);
    }
  }
  return fallback;
}

ExactFallbackCounts groundTruthWithVisibility(const Scene& scene, const Camera& base,
                                              const Camera& target,
                                              std::span<const float> baseDepth, FlowField& out,
                                              const OcclusionOptions& options) {
  const Intrinsics& a = base.intrinsics;
  const Intrinsics& b = target.intrinsics;
  if (a.width != b.width || a.height != b.height || a.fx != b.fx || a.fy != b.fy || a.cx != b.cx ||
      a.cy != b.cy) {
    throw InputError("", "target camera intrinsics",
                     fmt::format("{}x{} f=({}, {}) c=({}, {}) differ from the base camera's "
                                 "{}x{} f=({}, {}) c=({}, {}); ground truth needs equal intrinsics",
                                 b.width, b.height, b.fx, b.fy, b.cx, b.cy, a.width, a.height, a.fx,
                                 a.fy, a.cx, a.cy));
  }
  const glm::dmat4 g = targetFromBase(base.worldFromCamera, target.worldFromCamera);
  groundTruthFlow(a, baseDepth, g, out);
  return markOcclusions(scene, base, target, baseDepth, out, options);
}

}  // namespace warpcheck
