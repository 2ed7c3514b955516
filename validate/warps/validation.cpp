#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tbb/parallel_for.h>
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/raytrace/render/frame.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/scene/scene.h>
#include <warpcheck/validate/warps/covisibility.h>
#include <warpcheck/validate/warps/validation.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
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
/// The base frame of a group of pairs, read once for all of them.
Frame readBaseFrame(const DatasetIndex& dataset, int base) {
  const std::string frameFile = dataset.pathOf(dataset.frames[size_t(base)].image);
  Frame frame = readFrameExr(frameFile);
  requireSize(frameFile, frame.width, frame.height, dataset.intrinsics, "the base frame");
  return frame;
}

/// Keeps the worst pair's fields while pairs finish in any order: the maximum over the total
/// order (noc mean, then earlier dataset position) is the same for any scheduling.
class WorstPairKeeper {
 public:
  void offer(int pairIndex, double nocMeanPx, const FlowField& truth, FlowField&& estimate) {
    if (!std::isfinite(nocMeanPx)) return;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (worst_ && !isWorse(nocMeanPx, pairIndex, *worst_)) return;
    worst_ = WorstPair{pairIndex, nocMeanPx, truth, std::move(estimate)};
  }
  std::optional<WorstPair> take() { return std::move(worst_); }

 private:
  static bool isWorse(double value, int pairIndex, const WorstPair& than) {
    return value > than.nocMeanPx || (value == than.nocMeanPx && pairIndex < than.pairIndex);
  }
  std::mutex mutex_;
  std::optional<WorstPair> worst_;
};

PairValidation judgePair(const DatasetIndex& dataset, const Warp& warp, int pairIndex,
                         const Frame& base, WorstPairKeeper& worst) {
  const DatasetPair& pair = dataset.pairs[size_t(pairIndex)];
  PairValidation out;
  out.base = pair.base;
  out.target = pair.target;
  out.p = pair.p;

  const std::string truthFile = dataset.pathOf(pair.flow);
  // Only flow.u/.v and mask: the model channels beside them are not needed here.
  const FlowField truth = readFlowFile(truthFile);
  requireSize(truthFile, truth.width, truth.height, dataset.intrinsics, "the ground truth");
  if (truth.mask.empty()) throw InputError(truthFile, "mask", "missing: the ground truth needs it");

  WarpOutput result = warp.warp(pairWarpInput(dataset, pairIndex, base));
  out.status = result.status;
  out.file = result.file;
  out.message = result.message;
  if (result.status != WarpStatus::kOk) return out;
  const FlowField& flow = result.flow;
  if (flow.width != truth.width || flow.height != truth.height) {
    throw InputError(result.file.empty() ? warp.name() : result.file, "size",
                     fmt::format("{}x{} does not match the dataset's {}x{}", flow.width,
                                 flow.height, truth.width, truth.height));
  }
  out.metrics = compareFlows(truth, flow, base.depth);
  out.densityAll = density(out.metrics.all);
  out.densityNoc = density(out.metrics.noc);
  worst.offer(pairIndex, out.metrics.noc.meanPx, truth, std::move(result.flow));
  return out;
}

Camera datasetCamera(const DatasetIndex& dataset, int frame) {
  return Camera{dataset.intrinsics, dataset.frames[size_t(frame)].worldFromCamera};
}

/// Judges one pair of an image warp: its image against the target frame's colour, split by
/// what the base camera sees of the target's surface points (covisibility.h).
PairValidation judgeImagePair(const DatasetIndex& dataset, const Warp& warp, int pairIndex,
                              const Frame& base, const Scene& scene) {
  const DatasetPair& pair = dataset.pairs[size_t(pairIndex)];
  PairValidation out;
  out.base = pair.base;
  out.target = pair.target;
  out.p = pair.p;

  const std::string targetFile = dataset.pathOf(dataset.frames[size_t(pair.target)].image);
  const Frame target = readFrameExr(targetFile);
  requireSize(targetFile, target.width, target.height, dataset.intrinsics, "the target frame");
  if (target.rgb.empty()) {
    throw InputError(targetFile, "R, G, B",
                     "missing: image validation compares with the target frame's colour (export "
                     "the dataset with shading)");
  }

  WarpOutput result = warp.warp(pairWarpInput(dataset, pairIndex, base));
  out.status = result.status;
  out.file = result.file;
  out.message = result.message;
  if (result.status != WarpStatus::kOk) return out;
  const WarpedImage& image = result.image;
  if (image.width != target.width || image.height != target.height) {
    throw InputError(result.file.empty() ? warp.name() : result.file, "size",
                     fmt::format("{}x{} does not match the dataset's {}x{}", image.width,
                                 image.height, target.width, target.height));
  }
  const Camera baseCamera = datasetCamera(dataset, pair.base);
  const Camera targetCamera = datasetCamera(dataset, pair.target);
  const std::vector<uint8_t> covisible =
      covisibleFromBase(scene, baseCamera, targetCamera, target.depth);
  out.image = compareImages(image, target.rgb, covisible);
  const std::vector<uint8_t> reached = reachedByBaseCentres(baseCamera, targetCamera, base.depth);
  for (size_t k = 0; k < covisible.size(); ++k) {
    out.image.covisible.unreached += covisible[k] && !reached[k];
  }
  return out;
}

/// The scene of an image validation, checked against the name and seed dataset.json records
/// (a different scene would give a wrong covisible split without any error).
std::optional<Scene> loadValidationScene(const DatasetIndex& dataset, const Warp& warp,
                                         const ValidationOptions& options, std::string& file) {
  if (warp.product() != WarpProduct::kImage) return std::nullopt;
  file = datasetSceneFile(dataset, options.sceneFile);
  std::optional<Scene> scene(Scene::load(file));
  if (scene->name() != dataset.sceneName || scene->seed() != dataset.sceneSeed) {
    throw InputError(file, "name/seed",
                     fmt::format("scene '{}' seed {} is not the dataset's scene '{}' seed {} "
                                 "(dataset.json /scene)",
                                 scene->name(), scene->seed(), dataset.sceneName,
                                 dataset.sceneSeed));
  }
  return scene;
}

}  // namespace

std::string datasetSceneFile(const DatasetIndex& dataset, const std::string& override) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!override.empty()) {
    if (!fs::exists(override, ec)) throw InputError(override, "--scene", "does not exist");
    return override;
  }
  // A relative path is the dataset's own copy (scene/NAME.json) first; datasets written before
  // the copy recorded the path as typed, relative to where `dataset` ran.
  const fs::path recorded(dataset.sceneFile);
  std::vector<fs::path> tried = {recorded};
  if (recorded.is_relative()) tried.insert(tried.begin(), fs::path(dataset.dir) / recorded);
  for (const fs::path& p : tried) {
    if (!p.empty() && fs::exists(p, ec)) return p.string();
  }
  throw InputError(dataset.pathOf("dataset.json"), "/scene/file",
                   fmt::format("scene file '{}' not found{}: image validation traces the scene "
                               "to split covisible from disoccluded pixels; pass --scene FILE",
                               tried.front().string(),
                               tried.size() > 1 ? fmt::format(" (nor {})", tried[1].string())
                                                : std::string()));
}

void checkDatasetHasPairs(const DatasetIndex& dataset) {
  // No pair would pass --require-all and every gate vacuously (issue 25 item 20).
  if (dataset.pairs.empty()) {
    throw InputError(dataset.dir + "/dataset.json", "/pairs",
                     "is empty: the dataset has no base-target pair to validate");
  }
}

ValidationResult validateDataset(const DatasetIndex& dataset, Warp& warp,
                                 const std::function<void(int, int)>& onPair,
                                 const ValidationOptions& options) {
  checkDatasetHasPairs(dataset);
  warp.prepare(dataset);
  ValidationResult result;
  result.dataset = dataset.dir;
  result.candidateName = warp.name();
  result.candidateDescription = warp.description();
  result.product = warp.product();
  const std::optional<Scene> scene = loadValidationScene(dataset, warp, options, result.sceneFile);
  const int n = int(dataset.pairs.size());
  std::vector<std::optional<PairValidation>> slots(static_cast<size_t>(n));
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  // Pairs grouped by base frame (in order of first appearance), so that each base frame is
  // read once; the groups and their pairs run in parallel (nested TBB loops). Each slot is
  // written by one task only.
  std::vector<std::pair<int, std::vector<int>>> groups;
  for (int i = 0; i < n; ++i) {
    const int base = dataset.pairs[size_t(i)].base;
    auto it =
        std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == base; });
    if (it == groups.end()) it = groups.insert(groups.end(), {base, {}});
    it->second.push_back(i);
  }
  std::mutex progressMutex;
  int done = 0;
  WorstPairKeeper worst;
  const Warp& constWarp = warp;
  tbb::parallel_for(size_t(0), groups.size(), [&](size_t g) {
    const std::vector<int>& members = groups[g].second;
    Frame base;
    try {
      base = readBaseFrame(dataset, groups[g].first);
    } catch (...) {
      errors[size_t(members.front())] = std::current_exception();
      return;
    }
    tbb::parallel_for(size_t(0), members.size(), [&](size_t m) {
      const int i = members[m];
      try {
        slots[size_t(i)] = scene ? judgeImagePair(dataset, constWarp, i, base, *scene)
                                 : judgePair(dataset, constWarp, i, base, worst);
      } catch (...) {
        errors[size_t(i)] = std::current_exception();
      }
      if (onPair) {
        const std::lock_guard<std::mutex> lock(progressMutex);
        onPair(++done, n);
      }
    });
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
    result.timeout += slot->status == WarpStatus::kTimeout;
    result.pairs.push_back(std::move(*slot));
  }
  result.worst = worst.take();
  return result;
}

HeadlineStat headlineStat(WarpProduct product) {
  return product == WarpProduct::kImage ? HeadlineStat{"image_psnr_db", false}
                                        : HeadlineStat{"noc_mean_px", true};
}

std::vector<SequenceSummary> sequenceSummaries(const ValidationResult& result) {
  const HeadlineStat headline = headlineStat(result.product);
  std::vector<SequenceSummary> out;
  std::vector<int> finite;
  for (const PairValidation& pair : result.pairs) {
    auto it = std::find_if(out.begin(), out.end(),
                           [&](const SequenceSummary& s) { return s.base == pair.base; });
    if (it == out.end()) {
      it = out.insert(out.end(), SequenceSummary{});
      it->base = pair.base;
      finite.push_back(0);
    }
    SequenceSummary& s = *it;
    ++s.pairs;
    s.missing += pair.status == WarpStatus::kMissing;
    s.failed += pair.status == WarpStatus::kFailed;
    s.timeout += pair.status == WarpStatus::kTimeout;
    if (pair.status != WarpStatus::kOk) continue;
    ++s.ok;
    if (result.product == WarpProduct::kFlow) {
      const double all = pairStat(pair, "all_mean_px");
      if (std::isfinite(all) && !(all <= s.allMeanMax)) s.allMeanMax = all;
    }
    const double v = pairStat(pair, headline.name);
    if (!std::isfinite(v)) continue;
    int& n = finite[size_t(it - out.begin())];
    s.mean = n == 0 ? v : s.mean + v;
    ++n;
    const bool worse = std::isnan(s.worst) || (headline.largerIsWorse ? v > s.worst : v < s.worst);
    if (worse) {
      s.worst = v;
      s.worstTarget = pair.target;
    }
  }
  for (size_t i = 0; i < out.size(); ++i) {
    if (finite[i] > 0) out[i].mean /= finite[i];
  }
  return out;
}

namespace {

/// The image statistics, in column order (docs/validate-your-warp.md "Warped images").
constexpr const char* kImageStatNames[] = {"psnr_db", "ssim", "hole_frac"};

std::vector<std::string> imageStatNames() {
  std::vector<std::string> names;
  for (std::string_view set : kImageSetNames) {
    for (const char* stat : kImageStatNames) {
      names.push_back(set == "all" ? fmt::format("image_{}", stat)
                                   : fmt::format("image_{}_{}", stat, set));
    }
  }
  return names;
}

/// The image statistic `name` of `pair`, or nothing when `name` is not one.
std::optional<double> imageStat(const PairValidation& pair, const std::string& name) {
  const std::vector<std::string> names = imageStatNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  const size_t i = size_t(it - names.begin());
  const ImageSetStats& s = pair.image.set(int(i / 3));
  const double values[] = {s.psnrDb, s.ssim, s.holeFrac};
  return values[i % 3];
}

}  // namespace

std::vector<std::string> gateStatNames(WarpProduct product) {
  if (product == WarpProduct::kImage) return imageStatNames();
  std::vector<std::string> names;
  for (std::string_view set : kSetNames) {
    for (std::string_view stat : kStatNames) names.push_back(fmt::format("{}_{}", set, stat));
  }
  for (std::string_view set : kSetNames) names.push_back(fmt::format("{}_density", set));
  return names;
}

double pairStat(const PairValidation& pair, const std::string& name) {
  if (const std::optional<double> v = imageStat(pair, name)) return *v;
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

Gate parseGate(const std::string& text, bool above, const char* flag, WarpProduct product) {
  const size_t eq = text.find('=');
  const std::vector<std::string> names = gateStatNames(product);
  Gate gate;
  gate.above = above;
  gate.stat = text.substr(0, eq);
  if (std::find(names.begin(), names.end(), gate.stat) == names.end()) {
    const WarpProduct other =
        product == WarpProduct::kImage ? WarpProduct::kFlow : WarpProduct::kImage;
    const std::vector<std::string> otherNames = gateStatNames(other);
    const bool ofOther =
        std::find(otherNames.begin(), otherNames.end(), gate.stat) != otherNames.end();
    throw InputError(
        "", flag,
        fmt::format("'{}': '{}' is {} (expected STAT=VALUE, STAT one of {})", text, gate.stat,
                    ofOther ? (product == WarpProduct::kImage
                                   ? "a flow statistic, not one of warped images"
                                   : "an image statistic (--images only), not one of flows")
                            : "an unknown statistic",
                    fmt::join(names, ", ")));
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

std::string briefMessage(const std::string& message) {
  constexpr size_t kMaxBytes = 300;
  const size_t firstEnd = message.find('\n');
  std::string text = message.substr(0, firstEnd);
  if (firstEnd != std::string::npos) {
    size_t end = message.size();
    while (end > firstEnd && message[end - 1] == '\n') --end;
    const size_t lastBegin = message.rfind('\n', end - 1) + 1;
    if (lastBegin > firstEnd) text += " … " + message.substr(lastBegin, end - lastBegin);
  }
  if (text.size() > kMaxBytes) {
    size_t cut = kMaxBytes;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
    text = text.substr(0, cut) + "…";
  }
  return text;
}

const PairValidation* firstUnjudgedPair(const ValidationResult& result) {
  for (const PairValidation& pair : result.pairs) {
    if (pair.status == WarpStatus::kFailed || pair.status == WarpStatus::kTimeout) return &pair;
  }
  return nullptr;
}

GateVerdict checkGates(const ValidationResult& result, const std::vector<Gate>& gates) {
  GateVerdict verdict;
  if (gates.empty()) return verdict;
  // A pair the warp could not do crosses every gate; so does a run with nothing judged.
  if (const PairValidation* first = firstUnjudgedPair(result)) {
    verdict.crossed = true;
    verdict.crossings = result.failed + result.timeout;
    verdict.summary = fmt::format(
        "{} failed and {} timeout of {} pairs (a pair the warp could not do crosses every "
        "gate); first {} {:06d}-{:06d}: {}",
        result.failed, result.timeout, result.pairs.size(), warpStatusName(first->status),
        first->base, first->target, briefMessage(first->message));
  } else if (result.ok == 0) {
    verdict.crossed = true;
    verdict.summary = fmt::format(
        "no pair was judged ({} of {} missing): a gate needs at least one ok pair",
        result.missing, result.pairs.size());
  }
  int crossedGates = 0;
  std::string valueSummary;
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
    if (crossedGates == 0) {
      valueSummary =
          fmt::format("{} {} {} in {} of {} judged pairs; worst pair {:06d}-{:06d}: {} = {}",
                      gate.stat, gate.above ? ">" : "<", gate.bound, crossings, result.ok,
                      worst->base, worst->target, gate.stat, worstValue);
    }
    ++crossedGates;
  }
  if (crossedGates > 1) {
    valueSummary += fmt::format(" (and {} more crossed bound{}, see results.json)",
                                crossedGates - 1, crossedGates > 2 ? "s" : "");
  }
  if (crossedGates > 0) {
    verdict.summary = verdict.crossed ? verdict.summary + "; " + valueSummary : valueSummary;
    verdict.crossed = true;
  }
  return verdict;
}

}  // namespace warpcheck
