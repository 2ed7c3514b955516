#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <vector>

#include <warpcheck/flow/vector_rows.h>  // the per-ISA row loops (internal to the source tree)
#include <warpcheck/validate/metrics/metrics_internal.h>

namespace warpcheck {
namespace metrics_internal {
namespace {

// ---- percentiles by selection -----------------------------------------------------------------
//
// Nearest rank (docs/metrics-notes.md): the value of rank ⌈P·N/100⌉. EPEs are non-negative
// doubles, whose IEEE bit patterns order as the values do. A histogram over at most
// kHistogramBins bins of the patterns (zeros in bin 0, the range from the smallest positive
// pattern to the largest split evenly; both known from the pass) tells which bin holds each
// rank, and only that bin's values are selected exactly (std::nth_element). One histogram pass
// over the comparison's per-pixel EPEs serves both sets (noc ⊂ all share the bins; a pixel not
// counted goes to a discard bin). An order statistic is a value, so neither the bins, the pixel
// chunks nor the order of the values change the result (docs/design.md §8).

constexpr size_t kHistogramBins = 4096;
constexpr size_t kDiscardBin = kHistogramBins;  // pixels not counted (NaN EPE)
constexpr size_t kBinSlots = kHistogramBins + 1;
constexpr size_t kRanks = 3;  // p50, p95, p99
constexpr size_t kSets = 2;   // all, noc
// Pixel chunks per comparison for the histogram and gather passes: two, so that one comparison
// alone also keeps two threads busy. The result does not depend on it.
constexpr size_t kChunks = 2;
// One histogram serves both sets: a bin's `all` count in the low 32 bits, its `noc` count in the
// high 32 bits (≤ 2^26 pixels, no carry), so each pixel costs one increment instead of two.
constexpr uint64_t kAllCount = 1, kNocCount = uint64_t(1) << 32;
// Each pixel's bin is computed once, in a loop the compiler vectorises, and kept as a 16-bit key
// (the bin, 13 bits, and whether the pixel is in `noc`); the histogram and the gather read keys.
constexpr uint16_t kNocKey = 0x8000, kBinOfKey = 0x1FFF;
static_assert(kDiscardBin <= kBinOfKey);
// Keys per step of the vectorised loops (the gather looks pixel by pixel only into a block
// holding a target key).
constexpr size_t kKeyBlock = 32;

/// Nearest-rank percentile (the smallest value with at least P % of the values at or below
/// it): rank ⌈P·N/100⌉ of the ascending order, computed in integers so no rounding enters.
size_t nearestRankIndex(int percent, size_t n) {
  const size_t rank = (size_t(percent) * n + 99) / 100;
  return std::max<size_t>(rank, 1) - 1;
}

/// The bin of an EPE's bit pattern: 0 for zero, 1 + (bits − lowest) >> shift up to the largest,
/// kDiscardBin above it (NaN: not counted).
struct Binning {
  uint64_t lowest = 0;   ///< bit pattern of the smallest positive value
  uint64_t highest = 0;  ///< bit pattern of the largest value
  int shift = 0;
  size_t bin(double v) const {
    const uint64_t bits = std::bit_cast<uint64_t>(v);
    if (bits > highest) return kDiscardBin;
    return bits == 0 ? 0 : 1 + size_t((bits - lowest) >> shift);
  }
  /// bin() without a branch, for the vectorised key loop.
  [[gnu::always_inline]] uint16_t key(double v, bool inNoc) const {
    const uint64_t bits = std::bit_cast<uint64_t>(v);
    const uint64_t inRange = 1 + ((bits - lowest) >> shift);
    const uint64_t b = bits > highest ? kDiscardBin : bits == 0 ? 0 : inRange;
    return uint16_t(b | (inNoc ? kNocKey : 0));
  }
};

Binning binningFor(uint64_t lowestPositiveBits, double maxValue) {
  Binning b{lowestPositiveBits, std::bit_cast<uint64_t>(maxValue), 0};
  const uint64_t span = b.highest - b.lowest;
  while ((span >> b.shift) >= kHistogramBins - 1) ++b.shift;
  return b;
}

/// Where a rank lies: its bin and its rank among the bin's values.
struct RankInBin {
  size_t bin = 0, rank = 0;
};

/// The count of `set` in a packed bin.
uint64_t setCount(uint64_t packed, size_t set) {
  return set == 0 ? packed & 0xFFFFFFFFu : packed >> 32;
}

/// The bins of the ascending `ranks` in one scan of the cumulative counts.
void locateRanks(const uint64_t* histogram, size_t set, const size_t (&ranks)[kRanks],
                 RankInBin (&where)[kRanks]) {
  size_t below = 0, q = 0;
  for (size_t bin = 0; q < kRanks; ++bin) {
    const size_t inBin = setCount(histogram[bin], set);
    for (; q < kRanks && ranks[q] < below + inBin; ++q) where[q] = {bin, ranks[q] - below};
    below += inBin;
  }
}

/// The keys the gather pass looks for: per set the bins of its ranks (a slot no key can hold
/// when unused). An `all` target matches the bin whatever the noc flag, a `noc` one only with it.
struct GatherTargets {
  uint16_t all[kRanks], noc[kRanks];
  GatherTargets() {
    std::fill(std::begin(all), std::end(all), uint16_t(0xFFFF));
    std::fill(std::begin(noc), std::end(noc), uint16_t(0xFFFF));
  }
};

/// Whether any of the kKeyBlock keys is a target; branch-free so that the compiler vectorises it.
/// The targets are copied first: the keys could otherwise alias them and block the vectoriser.
[[gnu::always_inline]] inline bool blockHits(const uint16_t* keys, const GatherTargets& targets) {
  const GatherTargets t = targets;
  uint16_t hit = 0;
  for (size_t k = 0; k < kKeyBlock; ++k) {
    const uint16_t key = keys[k], bin = key & kBinOfKey;
    hit |= uint16_t((bin == t.all[0]) | (bin == t.all[1]) | (bin == t.all[2]) |
                    (key == t.noc[0]) | (key == t.noc[1]) | (key == t.noc[2]));
  }
  return hit != 0;
}

/// One comparison's selection state between the passes.
struct Selection {
  FlowStats* stats[kSets] = {nullptr, nullptr};  ///< null: the set needs no percentiles
  Binning binning;
  RankInBin where[kSets][kRanks];
  GatherTargets targets;
  size_t targetCount[kSets] = {0, 0};
  bool gather = false;
};

class PercentileSelector {
 public:
  PercentileSelector(std::span<const FlowComparison> comparisons, std::span<FrameMetrics> out,
                     MetricsScratch& s)
      : s_(s),
        count_(comparisons.size()),
        pixels_(comparisons[0].reference->pixelCount()),
        isa_(activeVectorIsa()),
        selections_(count_) {
    for (size_t c = 0; c < count_; ++c) {
      if (!comparisons[c].percentiles || out[c].all.count == 0) continue;
      selections_[c].stats[0] = &out[c].all;
      if (out[c].noc.count > 0) selections_[c].stats[1] = &out[c].noc;
    }
    s_.histograms.resize(2 * count_ * kChunks * kBinSlots);  // the second half: odd pixels
    s_.binKeys.resize(count_ * pixels_);
    s_.binTargets.assign(count_ * kSets * kBinSlots, 0);
    s_.candidates.resize(count_ * kChunks * kSets * kRanks);
  }

  void run(std::span<const uint64_t> lowestPositiveBits) {
    for (size_t c = 0; c < count_; ++c) {
      Selection& sel = selections_[c];
      if (sel.stats[0] != nullptr)
        sel.binning = binningFor(lowestPositiveBits[c], sel.stats[0]->maxPx);
    }
    forEachChunk([&](size_t c, size_t chunk) { histogram(c, chunk); });
    for (size_t c = 0; c < count_; ++c) locate(c);
    forEachChunk([&](size_t c, size_t chunk) { gather(c, chunk); });
    tbb::parallel_for(size_t(0), count_, [&](size_t c) { select(c); });
  }

 private:
  template <class F>
  void forEachChunk(F&& f) {
    tbb::parallel_for(size_t(0), count_ * kChunks, [&](size_t task) {
      const size_t c = task / kChunks;
      if (selections_[c].stats[0] != nullptr) f(c, task % kChunks);
    });
  }

  size_t chunkBegin(size_t chunk) const { return pixels_ * chunk / kChunks; }
  uint64_t* histogramOf(size_t c, size_t chunk) {
    return s_.histograms.data() + (c * kChunks + chunk) * kBinSlots;
  }
  uint8_t* targetsOf(size_t c, size_t set) {
    return s_.binTargets.data() + (c * kSets + set) * kBinSlots;
  }
  const double* epeOf(size_t c) const { return s_.epe.data() + c * pixels_; }
  uint16_t* keysOf(size_t c) { return s_.binKeys.data() + c * pixels_; }
  std::vector<double>& candidatesOf(size_t c, size_t chunk, size_t set, size_t q) {
    return s_.candidates[((c * kChunks + chunk) * kSets + set) * kRanks + q];
  }

  void histogram(size_t c, size_t chunk) {
    const size_t begin = chunkBegin(chunk), end = chunkBegin(chunk + 1);
    writeKeys(c, begin, end);
    uint64_t* h = histogramOf(c, chunk);
    std::fill(h, h + kBinSlots, uint64_t(0));
    const uint16_t* keys = keysOf(c);
    // Neighbouring pixels often share a bin: two copies, for even and odd pixels, halve the
    // chains of increments of one counter (each waits for the previous store).
    uint64_t* odd = histogramOf(c, chunk) + count_ * kChunks * kBinSlots;
    std::fill(odd, odd + kBinSlots, uint64_t(0));
    const auto add = [&](uint64_t* into, uint16_t key) __attribute__((always_inline)) {
      into[key & kBinOfKey] += kAllCount | (key & kNocKey ? kNocCount : 0);
    };
    size_t idx = begin;
    for (; idx + 1 < end; idx += 2) {
      add(h, keys[idx]);
      add(odd, keys[idx + 1]);
    }
    if (idx < end) add(h, keys[idx]);
    for (size_t k = 0; k < kBinSlots; ++k) h[k] += odd[k];
  }

  /// Every pixel's key of [begin, end), vectorised in blocks of kKeyBlock.
  void writeKeys(size_t c, size_t begin, size_t end) {
    const Binning binning = selections_[c].binning;
    const double* epe = epeOf(c);
    const uint8_t* setCode = s_.setCode.data();
    uint16_t* keys = keysOf(c);
    const auto block = [&](size_t first, size_t last) __attribute__((always_inline)) {
      for (size_t idx = first; idx < last; ++idx)
        keys[idx] = binning.key(epe[idx], setCode[idx] == kAllAndNoc);
    };
    const size_t blocks = (end - begin) / kKeyBlock;
    detail::rowsWith(
        isa_,
        [&](int b) __attribute__((always_inline)) {
          const size_t first = begin + size_t(b) * kKeyBlock;
          block(first, first + kKeyBlock);
        },
        0, int(blocks));
    block(begin + blocks * kKeyBlock, end);
  }

  /// Merges the chunks' histograms and finds each rank's bin; a rank in the zero bin, or in a
  /// bin of a single bit pattern, is known without selection. The other bins become the gather
  /// pass's intervals.
  void locate(size_t c) {
    Selection& sel = selections_[c];
    if (sel.stats[0] == nullptr) return;
    uint64_t* merged = histogramOf(c, 0);
    for (size_t chunk = 1; chunk < kChunks; ++chunk) {
      const uint64_t* h = histogramOf(c, chunk);
      for (size_t k = 0; k < kBinSlots; ++k) merged[k] += h[k];
    }
    for (size_t set = 0; set < kSets; ++set) {
      FlowStats* stats = sel.stats[set];
      if (stats == nullptr) continue;
      const size_t n = stats->count;
      const size_t ranks[kRanks] = {nearestRankIndex(50, n), nearestRankIndex(95, n),
                                    nearestRankIndex(99, n)};
      double* results[kRanks] = {&stats->p50Px, &stats->p95Px, &stats->p99Px};
      locateRanks(merged, set, ranks, sel.where[set]);
      for (size_t q = 0; q < kRanks; ++q) {
        const RankInBin w = sel.where[set][q];
        if (w.bin == 0) {
          *results[q] = 0.0;
        } else if (sel.binning.shift == 0) {
          *results[q] = std::bit_cast<double>(sel.binning.lowest + (w.bin - 1));
        } else if (targetsOf(c, set)[w.bin] == 0) {
          targetsOf(c, set)[w.bin] = uint8_t(q + 1);  // the first rank in the bin gathers
          uint16_t* slots = set == 0 ? sel.targets.all : sel.targets.noc;
          slots[sel.targetCount[set]++] = uint16_t(w.bin | (set == 0 ? 0 : kNocKey));
          sel.gather = true;
        }
      }
    }
  }

  void gather(size_t c, size_t chunk) {
    const Selection& sel = selections_[c];
    if (!sel.gather) return;
    for (size_t set = 0; set < kSets; ++set)
      for (size_t q = 0; q < kRanks; ++q) candidatesOf(c, chunk, set, q).clear();
    const uint16_t* keys = keysOf(c);
    const size_t begin = chunkBegin(chunk), end = chunkBegin(chunk + 1);
    const size_t blocks = (end - begin) / kKeyBlock;
    const auto block = [&](int b) __attribute__((always_inline)) {
      const size_t first = begin + size_t(b) * kKeyBlock;
      if (blockHits(keys + first, sel.targets)) [[unlikely]]
        gatherPixels(c, chunk, first, first + kKeyBlock);
    };
    detail::rowsWith(isa_, block, 0, int(blocks));
    gatherPixels(c, chunk, begin + blocks * kKeyBlock, end);
  }

  /// The pixels of [begin, end) whose bin holds a rank into that rank's candidates.
  void gatherPixels(size_t c, size_t chunk, size_t begin, size_t end) {
    const uint8_t* allTargets = targetsOf(c, 0);
    const uint8_t* nocTargets = targetsOf(c, 1);
    const double* epe = epeOf(c);
    const uint16_t* keys = keysOf(c);
    for (size_t idx = begin; idx < end; ++idx) {
      const uint16_t key = keys[idx], bin = key & kBinOfKey;
      if (const uint8_t t = allTargets[bin]) candidatesOf(c, chunk, 0, t - 1u).push_back(epe[idx]);
      if (const uint8_t t = key & kNocKey ? nocTargets[bin] : 0)
        candidatesOf(c, chunk, 1, t - 1u).push_back(epe[idx]);
    }
  }

  /// nth_element within the bin holding each rank, on the candidates of every chunk.
  void select(size_t c) {
    Selection& sel = selections_[c];
    if (!sel.gather) return;
    for (size_t set = 0; set < kSets; ++set) {
      FlowStats* stats = sel.stats[set];
      if (stats == nullptr) continue;
      double* results[kRanks] = {&stats->p50Px, &stats->p95Px, &stats->p99Px};
      uint8_t* targets = targetsOf(c, set);
      for (size_t q = 0; q < kRanks; ++q) {
        const RankInBin w = sel.where[set][q];
        if (w.bin == 0 || sel.binning.shift == 0) continue;
        const size_t owner = targets[w.bin] - 1u;
        std::vector<double>& values = candidatesOf(c, 0, set, owner);
        if (owner == q) {
          for (size_t chunk = 1; chunk < kChunks; ++chunk) {
            const std::vector<double>& more = candidatesOf(c, chunk, set, owner);
            values.insert(values.end(), more.begin(), more.end());
          }
        }
        const auto nth = values.begin() + std::ptrdiff_t(w.rank);
        std::nth_element(values.begin(), nth, values.end());
        *results[q] = *nth;
      }
    }
  }

  MetricsScratch& s_;
  size_t count_, pixels_;
  VectorIsa isa_;
  std::vector<Selection> selections_;
};


}  // namespace

void selectPercentiles(std::span<const FlowComparison> comparisons, std::span<FrameMetrics> out,
                       MetricsScratch& s, std::span<const uint64_t> lowestPositiveBits) {
  PercentileSelector(comparisons, out, s).run(lowestPositiveBits);
}

}  // namespace metrics_internal
}  // namespace warpcheck
