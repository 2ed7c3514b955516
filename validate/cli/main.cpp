// The `warpcheck` executable (docs/design.md §6): parses arguments, calls the libraries, and maps
// errors to exit codes: 0 ok, 2 bad input or usage, 3 runtime failure (1, a validation short of a
// gate, comes as cli::ExitWithStatus). Each subcommand lives in
// validate/cli/cli_<name>.{h,cpp} (see cli_common.h); adding one is one line below.
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <warpcheck/raytrace/io/foreign_text.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/raytrace/io/termination.h>
#include <warpcheck/validate/warps/isolated_plugin_warp.h>

#include <CLI/CLI.hpp>
#include <malloc.h>

#include <cstdio>
#include <exception>
#include <limits>
#include <optional>
#include <string>

#include "cli_common.h"
#include "cli_dataset.h"
#include "cli_render.h"
#include "cli_report.h"
#include "cli_run.h"
#include "cli_sweep.h"
#include "cli_validate.h"

namespace {

constexpr int kExitInput = 2;
constexpr int kExitRuntime = 3;

/// One line per error (docs/design.md §6): library messages (e.g. OpenImageIO's) may hold newlines.
void printError(const std::string& text) {
  // Messages may quote foreign text (file names, a library's words): valid UTF-8, no escapes.
  std::string message = warpcheck::foreignText(text);
  for (size_t at = message.find('\n'); at != std::string::npos; at = message.find('\n', at)) {
    message.replace(at, 1, "; ");
  }
  fmt::print(stderr, "warpcheck: error: {}\n", message);
}

/// The first argument that is not a global option, if it names no subcommand: CLI11 would
/// report it as "A subcommand is required" (docs/input-checks.md).
std::optional<std::string> unknownSubcommand(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--threads") {
      ++i;  // its value
      continue;
    }
    if (!arg.empty() && arg[0] == '-') continue;
    for (const CLI::App* sub : app.get_subcommands({})) {
      if (sub->check_name(arg)) return std::nullopt;
    }
    return arg;
  }
  return std::nullopt;
}

std::string subcommandNames(const CLI::App& app) {
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  return names;
}

/// Keeps freed memory in the process for reuse. A run allocates and frees frame-sized buffers
/// frame after frame; glibc by default maps each buffer above 128 KB afresh and returns the
/// free top of the heap to the kernel, which then faults every page in again (a paper run:
/// 127 000 page faults with the defaults, 85 000 with these; docs/performance.md).
void keepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest: buffers up to 32 MB from the heap
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
}

}  // namespace

int main(int argc, char** argv) {
  keepFreedMemory();
  // The child of `validate --plugin-isolated` (validate/warps/isolated_plugin_warp.h): it serves
  // the plugin on stdin, with default signal handling (and reuses freed memory as well: its
  // per-pair buffers are frame-sized).
  if (argc == 2 && std::string(argv[1]) == warpcheck::kPluginHostCommand) {
    return warpcheck::runPluginHost(0);
  }
  // Ctrl-C, SIGTERM and SIGHUP leave no staging or temporary directory behind (issue 25 item 9).
  warpcheck::installTerminationCleanup();
  CLI::App app{
      "warpcheck: exact ray-traced ground truth for image-based-rendering warps, and "
      "how far a warp is from it",
      "warpcheck"};
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", WARPCHECK_VERSION);
  app.require_subcommand(1);

  int threads = 0;
  app.add_option("--threads", threads,
                 "Worker threads (0 = all cores); results do not depend "
                 "on it")
      ->check(CLI::Range(0, 4096));
  // Created after parsing and before any subcommand runs (CLI11 runs the main app's
  // parse-complete callback first), alive until main returns.
  std::optional<tbb::global_control> threadLimit;
  app.parse_complete_callback([&] {
    if (threads > 0) threadLimit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  });

  warpcheck::addRenderCommand(app);
  warpcheck::addDatasetCommand(app);
  warpcheck::addRunCommand(app);
  warpcheck::addPaperCommand(app);
  warpcheck::addReportCommand(app);
  warpcheck::addValidateCommand(app);
  warpcheck::addSweepCommand(app);

  if (const auto unknown = unknownSubcommand(app, argc, argv)) {
    printError(
        fmt::format("unknown subcommand '{}' (expected one of: {}; run with --help for "
                    "usage)",
                    *unknown, subcommandNames(app)));
    return kExitInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const warpcheck::cli::ExitWithStatus& e) {
    return e.code;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --help-all, --version
    printError(fmt::format("{} (run with --help for usage)", e.what()));
    return kExitInput;
  } catch (const warpcheck::InputError& e) {
    printError(e.what());
    return kExitInput;
  } catch (const warpcheck::RuntimeFailure& e) {
    printError(e.what());
    return kExitRuntime;
  } catch (const std::exception& e) {
    printError(e.what());
    return kExitRuntime;
  } catch (...) {
    printError("unknown failure");
    return kExitRuntime;
  }
  return 0;
}
