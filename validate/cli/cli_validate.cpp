#include "cli_validate.h"

#include <fmt/format.h>
#include <warpcheck/flow/dataset.h>
#include <warpcheck/raytrace/input_error.h>
#include <warpcheck/raytrace/staged_directory.h>
#include <warpcheck/validate/report/validation_writer.h>
#include <warpcheck/validate/image_warp.h>
#include <warpcheck/validate/validation.h>
#include <warpcheck/validate/warp.h>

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
  std::vector<std::string> failAbove, failBelow;
  bool requireAll = false, noReport = false;
};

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
  if (!args.exrModel.empty() && args.candidate.empty()) {
    throw InputError("", "--exr-model", "applies to --candidate only");
  }
  std::unique_ptr<Warp> warp = chosen->make();
  if (!args.scene.empty() && warp->product() != WarpProduct::kImage) {
    throw InputError("", "--scene", "applies to warped images (--images) only");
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
  const std::string out =
      args.out.empty() ? args.dataset + "/validation/" + warp->name() : args.out;
  checkValidationOut(out);
  // Made before the work so that an OUT of foreign files is refused before any pair is judged.
  StagedDirectory staged(out, "--out", validationEntries());

  ProgressLine progress(fmt::format("validate [{}]", warp->name()));
  ValidationOptions options;
  options.sceneFile = args.scene;
  const ValidationResult result = validateDataset(
      dataset, *warp,
      [&progress](int done, int total) {
        progress.setTotal(total);
        progress.update(done);
      },
      options);
  progress.finish();
  const GateVerdict verdict = checkGates(result, gates);
  writeValidationFiles(staged.path(), result, gates, verdict,
                       args.noReport ? ValidationReport::kNo : ValidationReport::kYes);
  staged.commit();
  cli::reportOutput(out + "/pairs.csv");
  cli::reportOutput(out + "/results.json");
  if (!args.noReport) cli::reportOutput(out + "/report/index.html");

  fmt::print("{}: {} pairs: {} ok, {} missing, {} failed; {}\n", warp->name(),
             result.pairs.size(), result.ok, result.missing, result.failed, headline(result));
  std::fflush(stdout);
  if (verdict.crossed) {
    fmt::print(stderr, "warpcheck: validation failed: {}\n", verdict.summary);
    throw cli::ExitWithStatus(kExitValidationFailed);
  }
  if (args.requireAll && result.ok != int(result.pairs.size())) {
    for (const PairValidation& p : result.pairs) {
      if (p.status == WarpStatus::kOk) continue;
      fmt::print(stderr,
                 "warpcheck: validation failed: --require-all: {} missing, {} failed; first "
                 "{:06d}-{:06d} {}: {}\n",
                 result.missing, result.failed, p.base, p.target, warpStatusName(p.status),
                 p.message);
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
  cmd->add_option("--out", args->out,
                  "Output directory (default DATASET/validation/<candidate name>; the "
                  "candidate directory's name, or model-<NAME>)");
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
