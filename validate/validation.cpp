#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tbb/parallel_for.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/exr_io.h>
#include <warpcheck/raytrace/frame.h>
#include <warpcheck/raytrace/input_error.h>
#include <warpcheck/validate/validation.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <optional>

namespace warpcheck {

namespace {

double density(const FlowStats& s) {
  const size_t judged = s.count + s.missing;  // set pixels with a finite truth
  return judged == 0 ? NAN : double(s.count) / double(judged);
}

void requireSize(const std::string& file, int width, int height, const Intrinsics& in,
                 const char* what) {
  if (width != in.width || height != in.height) {
    throw InputError(file, "size",
                     fmt::format("{} is {}x{} but the dataset's frames are {}x{}", what, width,
                                 height, in.width, in.height));
  }
}

/// Judges one pair. Everything it reads is per pair, so pairs are independent (and the result
/// of each is a pure function of its files: bit-identical for any thread count).
PairValidation judgePair(const DatasetIndex& dataset, const Warp& warp, int pairIndex) {
  const DatasetPair& pair = dataset.pairs[size_t(pairIndex)];
  PairValidation out;
  out.base = pair.base;
  out.target = pair.target;
  out.p = pair.p;

  const std::string frameFile = dataset.pathOf(dataset.frames[size_t(pair.base)].image);
  const Frame base = readFrameExr(frameFile);
  requireSize(frameFile, base.width, base.height, dataset.intrinsics, "the base frame");
  const std::string truthFile = dataset.pathOf(pair.flow);
  const FlowExrContent truth = readFlowExr(truthFile);
  requireSize(truthFile, truth.gt.width, truth.gt.height, dataset.intrinsics, "the ground truth");
  if (truth.gt.mask.empty())
    throw InputError(truthFile, "mask", "missing: the ground truth needs it");
  if (truth.base != pair.base || truth.target != pair.target) {
    throw InputError(truthFile, "baseFrame/targetFrame",
                     fmt::format("{} → {} but dataset.json names it for pair {} → {}", truth.base,
                                 truth.target, pair.base, pair.target));
  }

  WarpInput input;
  input.pairIndex = pairIndex;
  input.base = pair.base;
  input.target = pair.target;
  input.baseRgb = base.rgb;
  input.baseDepth = base.depth;
  input.intrinsics = dataset.intrinsics;
  input.worldFromBase = dataset.frames[size_t(pair.base)].worldFromCamera;
  input.worldFromTarget = dataset.frames[size_t(pair.target)].worldFromCamera;
  input.p = pair.p;
  WarpOutput result = warp.warp(input);
  out.status = result.status;
  out.file = result.file;
  out.message = result.message;
  if (result.status != WarpStatus::kOk) return out;
  const FlowField& flow = result.flow;
  if (flow.width != truth.gt.width || flow.height != truth.gt.height) {
    throw InputError(result.file.empty() ? warp.name() : result.file, "size",
                     fmt::format("{}x{} does not match the dataset's {}x{}", flow.width,
                                 flow.height, truth.gt.width, truth.gt.height));
  }
  out.metrics = compareFlows(truth.gt, flow, base.depth);
  out.densityAll = density(out.metrics.all);
  out.densityNoc = density(out.metrics.noc);
  return out;
}

}  // namespace

ValidationResult validateDataset(const DatasetIndex& dataset, Warp& warp,
                                 const std::function<void(int, int)>& onPair) {
  warp.prepare(dataset);
  ValidationResult result;
  result.dataset = dataset.dir;
  result.candidateName = warp.name();
  result.candidateDescription = warp.description();
  const int n = int(dataset.pairs.size());
  std::vector<std::optional<PairValidation>> slots(static_cast<size_t>(n));
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  std::atomic<int> done{0};
  const Warp& constWarp = warp;
  // One pair per task: a pair is a few megabytes of reads and a dense pass, far above TBB's
  // per-task cost. Each slot is written by one task only.
  tbb::parallel_for(0, n, [&](int i) {
    try {
      slots[size_t(i)] = judgePair(dataset, constWarp, i);
    } catch (...) {
      errors[size_t(i)] = std::current_exception();
    }
    const int d = ++done;
    if (onPair) onPair(d, n);
  });
  // The first error in dataset order, not in completion order: the same message for any
  // scheduling (docs/design.md §8).
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  for (std::optional<PairValidation>& slot : slots) {
    result.ok += slot->status == WarpStatus::kOk;
    result.missing += slot->status == WarpStatus::kMissing;
    result.failed += slot->status == WarpStatus::kFailed;
    result.pairs.push_back(std::move(*slot));
  }
  return result;
}

std::vector<std::string> gateStatNames() {
  std::vector<std::string> names;
  for (std::string_view set : kSetNames) {
    for (std::string_view stat : kStatNames) names.push_back(fmt::format("{}_{}", set, stat));
  }
  for (std::string_view set : kSetNames) names.push_back(fmt::format("{}_density", set));
  return names;
}

double pairStat(const PairValidation& pair, const std::string& name) {
  for (int s = 0; s < 2; ++s) {
    const std::string set(kSetNames[s]);
    if (name.rfind(set + "_", 0) != 0) continue;
    const std::string stat = name.substr(set.size() + 1);
    if (stat == "density") return s == 0 ? pair.densityAll : pair.densityNoc;
    for (const auto& [statName, value] :
         statColumns(s == 0 ? pair.metrics.all : pair.metrics.noc)) {
      if (statName == stat) return value;
    }
  }
  throw InputError("", name, "not a per-pair statistic");
}

Gate parseGate(const std::string& text, bool above, const char* flag) {
  const size_t eq = text.find('=');
  const std::vector<std::string> names = gateStatNames();
  Gate gate;
  gate.above = above;
  gate.stat = text.substr(0, eq);
  if (std::find(names.begin(), names.end(), gate.stat) == names.end()) {
    throw InputError(
        "", flag,
        fmt::format("'{}': unknown statistic '{}' (expected STAT=VALUE, STAT one of {})", text,
                    gate.stat, fmt::join(names, ", ")));
  }
  const std::string value = eq == std::string::npos ? "" : text.substr(eq + 1);
  size_t used = 0;
  try {
    gate.bound = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (value.empty() || used != value.size() || !std::isfinite(gate.bound)) {
    throw InputError(
        "", flag,
        fmt::format("'{}': '{}' is not a finite number (expected STAT=VALUE)", text, value));
  }
  return gate;
}

GateVerdict checkGates(const ValidationResult& result, const std::vector<Gate>& gates) {
  GateVerdict verdict;
  for (const Gate& gate : gates) {
    int crossings = 0;
    const PairValidation* worst = nullptr;
    double worstValue = 0;
    for (const PairValidation& pair : result.pairs) {
      if (pair.status != WarpStatus::kOk) continue;
      const double v = pairStat(pair, gate.stat);
      const bool crossed = std::isnan(v) || (gate.above ? v > gate.bound : v < gate.bound);
      if (!crossed) continue;
      ++crossings;
      // Worst = NaN first, then the largest (above) or smallest (below); ties keep dataset order.
      const bool worse =
          !worst || (!std::isnan(worstValue) &&
                     (std::isnan(v) || (gate.above ? v > worstValue : v < worstValue)));
      if (worse) {
        worst = &pair;
        worstValue = v;
      }
    }
    if (crossings == 0) continue;
    verdict.crossings += crossings;
    if (!verdict.crossed) {
      verdict.summary =
          fmt::format("{} {} {} in {} of {} judged pairs; worst pair {:06d}-{:06d}: {} = {}",
                      gate.stat, gate.above ? ">" : "<", gate.bound, crossings, result.ok,
                      worst->base, worst->target, gate.stat, worstValue);
    }
    verdict.crossed = true;
  }
  return verdict;
}

}  // namespace warpcheck
