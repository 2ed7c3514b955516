#include "cli_validate.h"

#include <fmt/format.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <warpcheck/raytrace/io/staged_directory.h>
#include <warpcheck/validate/warps/plugin_warp.h>
#include <warpcheck/validate/report/validation_writer.h>
#include <warpcheck/validate/warps/image_warp.h>
#include <warpcheck/validate/warps/isolated_plugin_warp.h>
#include <warpcheck/validate/warps/subprocess_warp.h>
#include <warpcheck/validate/warps/validation.h>
#include <warpcheck/validate/warps/warp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "progress.h"

namespace warpcheck {

namespace {

/// Exit code of a validation that falls short (docs/design.md §6).
constexpr int kExitValidationFailed = 1;

struct ValidateArgs {
  std::string dataset, candidate, images, exrModel, model, out, scene;
  std::string command, outKind, outExt, plugin, pluginConfig;
  double timeoutS = 60;
  int jobs = 0;  ///< 0: as many as warpcheck has threads
  std::vector<std::string> failAbove, failBelow;
  bool requireAll = false, noReport = false, pluginIsolated = false;
};

/// warpcheck's worker threads (--threads, or all cores).
int workerThreads() {
  return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

/// A message on one line (a program's stderr tail has several).
std::string oneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n') c = '|';
  }
  return text;
}

SubprocessWarpOptions subprocessOptions(const ValidateArgs& args) {
  SubprocessWarpOptions options;
  options.command = args.command;
  options.outKind = args.outKind == "image" ? WarpProduct::kImage : WarpProduct::kFlow;
  options.outExt = args.outExt;
  options.timeoutS = args.timeoutS;
  options.jobs = args.jobs > 0 ? args.jobs : workerThreads();
  return options;
}

/// One way to give the judged warp: its flag, its usage and how to make it from the flag's value.
struct WarpSource {
  const char* flag;
  const char* usage;
  const std::string* value;
  std::function<std::unique_ptr<Warp>()> make;
};

/// The warp given by exactly one of the warp flags (a list, so a new front-end is one entry).
std::unique_ptr<Warp> chosenWarp(const ValidateArgs& args) {
  const std::vector<WarpSource> sources = {
      {"--candidate", "--candidate CDIR", &args.candidate,
       [&] { return makeCandidateDirWarp(args.candidate, args.exrModel); }},
      {"--images", "--images CDIR", &args.images, [&] { return makeImageDirWarp(args.images); }},
      {"--model", "--model NAME", &args.model, [&] { return makeModelWarp(args.model); }},
      {"--command", "--command CMD", &args.command,
       [&] {
         // Ctrl-C (or a batch system's SIGTERM) ends the programs too, not only warpcheck.
         killProgramsOnTermination();
         return makeSubprocessWarp(subprocessOptions(args));
       }},
      {"--plugin", "--plugin LIB.so", &args.plugin,
       [&]() -> std::unique_ptr<Warp> {
         if (!args.pluginIsolated) return makePluginWarp(args.plugin, args.pluginConfig);
         killProgramsOnTermination();  // the plugin's processes end with warpcheck
         IsolatedPluginOptions options;
         options.library = args.plugin;
         options.config = args.pluginConfig;
         options.timeoutS = args.timeoutS;
         return makeIsolatedPluginWarp(options);
       }},
  };
  std::vector<std::string> flags, usages;
  const WarpSource* chosen = nullptr;
  int given = 0;
  for (const WarpSource& s : sources) {
    flags.emplace_back(s.flag);
    usages.emplace_back(s.usage);
    if (s.value->empty()) continue;
    ++given;
    chosen = &s;
  }
  if (given != 1) {
    throw InputError("", fmt::format("{}", fmt::join(flags, "/")),
                     fmt::format("give exactly one of {}", fmt::join(usages, ", ")));
  }
  // Options of one warp form given with another are mistakes: say so rather than ignore them.
  const auto onlyWith = [](bool isSet, bool allowed, const char* option, const char* form) {
    if (isSet && !allowed) throw InputError("", option, fmt::format("applies to {} only", form));
  };
  onlyWith(!args.exrModel.empty(), !args.candidate.empty(), "--exr-model", "--candidate");
  onlyWith(!args.pluginConfig.empty(), !args.plugin.empty(), "--plugin-config", "--plugin");
  onlyWith(args.pluginIsolated, !args.plugin.empty(), "--plugin-isolated", "--plugin");
  if ((!args.outKind.empty() || !args.outExt.empty() || args.jobs != 0) && args.command.empty()) {
    throw InputError("", "--out-kind/--out-ext/--jobs", "apply to --command only");
  }
  std::unique_ptr<Warp> warp = chosen->make();
  if (!args.scene.empty() && warp->product() != WarpProduct::kImage) {
    throw InputError("", "--scene", "applies to warped images (--images, or --command/--plugin "
                     "writing images) only");
  }
  return warp;
}

/// The one-line summary: the worst pair's headline statistic.
std::string headline(const ValidationResult& result) {
  const bool image = result.product == WarpProduct::kImage;
  const char* stat = image ? "image_psnr_db" : "noc_mean_px";
  std::optional<double> worst;
  for (const PairValidation& p : result.pairs) {
    if (p.status != WarpStatus::kOk) continue;
    const double v = pairStat(p, stat);
    if (!worst || (image ? v < *worst : v > *worst)) worst = v;
  }
  const std::string value = worst ? fmt::format("{}", *worst) : std::string("n/a");
  return image ? fmt::format("lowest PSNR {} dB", value)
               : fmt::format("largest noc mean EPE {} px", value);
}

void runValidate(const ValidateArgs& args) {
  // Everything cheap is checked before any pair is read (docs/design.md §8): the choice of
  // warp, the gates (whose names depend on what the warp produces), the dataset index, the
  // output location.
  std::unique_ptr<Warp> warp = chosenWarp(args);
  std::vector<Gate> gates;
  for (const std::string& g : args.failAbove)
    gates.push_back(parseGate(g, true, "--fail-above", warp->product()));
  for (const std::string& g : args.failBelow)
    gates.push_back(parseGate(g, false, "--fail-below", warp->product()));
  const DatasetIndex dataset = readDatasetIndex(args.dataset);
  checkDatasetHasPairs(dataset);
  const std::string out =
      args.out.empty() ? defaultValidationOut(args.dataset, warp->name()) : args.out;
  if (args.out.empty()) {
    // The default OUT lives inside the dataset: a read-only or shared dataset cannot hold it.
    try {
      checkValidationOut(out);
    } catch (const InputError& e) {
      throw InputError(args.dataset, "--out",
                       fmt::format("{} ({}); the default OUT is inside the dataset, so for a "
                                   "read-only or shared dataset give --out DIR",
                                   e.whatPart(), out));
    }
  } else {
    checkValidationOut(out);
  }
  // Made before the work so that an OUT of foreign files is refused before any pair is judged.
  StagedDirectory staged(out, "--out", validationEntries());

  ProgressLine progress(fmt::format("validate [{}]", warp->name()));
  ValidationOptions options;
  options.sceneFile = args.scene;
  // --jobs programs at once need as many threads to wait on them: raised for this run (never
  // above an explicit --threads, the smaller limit wins).
  int concurrency = std::max(workerThreads(), args.jobs);
  std::optional<tbb::global_control> moreThreads;
  if (concurrency > workerThreads())
    moreThreads.emplace(tbb::global_control::max_allowed_parallelism, size_t(concurrency));
  // An explicit --threads stays the limit (TBB keeps the smallest of the controls): the arena
  // asks for no more, so TBB has nothing to warn about (issue 25 item 11).
  concurrency = std::min(concurrency, workerThreads());
  tbb::task_arena arena(concurrency);
  const ValidationResult result = arena.execute([&] {
    return validateDataset(
        dataset, *warp,
        [&progress](int done, int total) {
          progress.setTotal(total);
          progress.update(done);
        },
        options);
  });
  progress.finish();
  const GateVerdict verdict = checkGates(result, gates);
  writeValidationFiles(staged.path(), result, gates, verdict,
                       args.noReport ? ValidationReport::kNo : ValidationReport::kYes);
  staged.commit();
  cli::reportOutput(out + "/pairs.csv");
  cli::reportOutput(out + "/results.json");
  if (!args.noReport) cli::reportOutput(out + "/report/index.html");

  // The first failed pair's reason (a program's last stderr line) right here: a program that
  // fails everywhere (a missing module) is seen without opening results.json.
  std::string firstFailure;
  if (const PairValidation* p = firstUnjudgedPair(result)) {
    firstFailure = fmt::format("; first {} {:06d}-{:06d}: {}", warpStatusName(p->status), p->base,
                               p->target, foreignText(briefMessage(p->message)));
  }
  fmt::print("{}: {} pairs: {} ok, {} missing, {} failed, {} timeout; {}{}\n",
             foreignText(warp->name()),
             result.pairs.size(), result.ok, result.missing, result.failed, result.timeout,
             headline(result), firstFailure);
  std::fflush(stdout);
  if (verdict.crossed) {
    fmt::print(stderr, "warpcheck: validation failed: {}\n", verdict.summary);
    throw cli::ExitWithStatus(kExitValidationFailed);
  }
  if (args.requireAll && result.ok != int(result.pairs.size())) {
    for (const PairValidation& p : result.pairs) {
      if (p.status == WarpStatus::kOk) continue;
      fmt::print(stderr,
                 "warpcheck: validation failed: --require-all: {} missing, {} failed, {} "
                 "timeout; first {:06d}-{:06d} {}: {}\n",
                 result.missing, result.failed, result.timeout, p.base, p.target,
                 warpStatusName(p.status), oneLine(foreignText(p.message)));
      break;
    }
    throw cli::ExitWithStatus(kExitValidationFailed);
  }
}

}  // namespace

void addValidateCommand(CLI::App& app) {
  auto args = std::make_shared<ValidateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Judge a warp on every pair of a dataset (written by `warpcheck dataset`) against the "
      "exact ground truth; writes OUT/pairs.csv, OUT/results.json and the HTML report "
      "OUT/report/index.html. Exit 1 when a "
      "--fail-above/--fail-below bound is crossed (or, with --require-all, a pair is missing "
      "or failed)");
  cmd->add_option("dataset", args->dataset, "Dataset directory (holds dataset.json)")->required();
  cmd->add_option("--candidate", args->candidate,
                  "Directory of flow files CDIR/BBBBBB-KKKKKK.<exr|flo|png|npy|pfm> (target − "
                  "source in px at the base pixel; NaN, .flo unknown and KITTI invalid = no "
                  "estimate)");
  cmd->add_option("--images", args->images,
                  "Directory of warped images CDIR/BBBBBB-KKKKKK.<ext>, any format OpenImageIO "
                  "reads (the base frame's colour warped to the target view; alpha < 0.5 = hole; "
                  "8-bit sRGB decoded to linear), judged against the ray-traced target frame: "
                  "PSNR, SSIM, hole fraction, all / covisible / disoccluded");
  cmd->add_option("--scene", args->scene,
                  "With --images: the scene file to trace for the covisible/disoccluded split "
                  "(default: the dataset's scene.file)");
  cmd->add_option("--exr-model", args->exrModel,
                  "With --candidate: read .exr channels flow.<NAME>.u/.v instead of flow.u/.v");
  cmd->add_option(
      "--model", args->model,
      "Judge one of warpcheck's models instead: di, di-incremental, lf, lf-incremental");
  cmd->add_option(
      "--command", args->command,
      "Run a program per pair (any language; no shell unless you write sh -c '...'), e.g. "
      "'python3 warp.py {base_exr} {target_json} {out}'. Placeholders: {base_exr} the base "
      "frame EXR (R,G,B, Z), {target_json} a file with base, target, intrinsics, "
      "world_from_base, world_from_target, p, time_s, {out} where to write the result (a flow "
      "or, with --out-kind image, a warped image; its extension is --out-ext), {base} {target} frame numbers, {pair} BBBBBB-KKKKKK, {dataset} "
      "the dataset directory; {{ }} are literal braces. Words split like a shell: '...' and "
      "\"...\" quote, \\ escapes; no globs, no variables");
  cmd->add_option("--out-kind", args->outKind,
                  "With --command: what the program writes to {out}: flow (default; judged "
                  "against the true flow) or image (the base frame's colour warped to the target "
                  "view, read and judged exactly as --images)")
      ->check(CLI::IsMember({"flow", "image"}));
  cmd->add_option("--out-ext", args->outExt,
                  "With --command: the extension of {out}, choosing only the file format: a flow "
                  "format (.flo default, .exr .png .npy .pfm) or, with --out-kind image, any "
                  "image format OpenImageIO reads (.exr default, .tif .png .jpg .ppm ...)");
  cmd->add_option("--timeout-s", args->timeoutS,
                  "With --command or --plugin-isolated: seconds a pair's program or plugin call "
                  "may run; then it is killed with its process group and the pair is 'timeout'");
  cmd->add_option("--jobs", args->jobs,
                  "With --command: programs run at once (default: warpcheck's threads; "
                  "above the default it adds threads to wait on them, but never above an "
                  "explicit --threads, which stays the limit); results do not depend on it")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--plugin", args->plugin,
                  "Load a warp from a shared library with the C ABI of "
                  "<warpcheck/validate/warps/warp_plugin.h> (docs/validate-your-warp.md)");
  cmd->add_option("--plugin-config", args->pluginConfig,
                  "With --plugin: text passed to warpcheck_plugin_create");
  cmd->add_flag("--plugin-isolated", args->pluginIsolated,
                "With --plugin: load the plugin in child processes (one per concurrent call), "
                "so that a crash, exit() or hang past --timeout-s fails that pair only");
  cmd->add_option("--out", args->out,
                  "Output directory (default DATASET/validation/<candidate name>; the "
                  "candidate directory's name, model-<NAME>, command-<PROGRAM> or plugin-<LIB>)");
  cmd->add_option("--fail-above", args->failAbove,
                  "STAT=VALUE: exit 1 if STAT > VALUE on any judged pair (STAT e.g. noc_mean_px, "
                  "all_p95_px; <all|noc>_<mean_px|rms_px|max_px|p50_px|p95_px|p99_px|over05_frac|"
                  "over1_frac|over3_frac|fl_frac|aae_deg|density>; with --images "
                  "image_<psnr_db|ssim|hole_frac>[_covisible|_disoccluded]; NaN always crosses)")
      ->expected(1)
      ->take_all();
  cmd->add_option("--fail-below", args->failBelow,
                  "STAT=VALUE: exit 1 if STAT < VALUE on any judged pair (e.g. noc_density=0.99, "
                  "image_psnr_db=30)")
      ->expected(1)
      ->take_all();
  cmd->add_flag(
      "--require-all", args->requireAll,
      "Exit 1 if any pair is missing or failed (otherwise they are reported and counted)");
  cmd->add_flag("--no-report", args->noReport,
                "Write only pairs.csv and results.json (no OUT/report/)");
  cmd->callback([args] { runValidate(*args); });
}

}  // namespace warpcheck
