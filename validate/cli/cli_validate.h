#pragma once
/// `warpcheck validate DATASET (--candidate CDIR [--exr-model NAME] | --model NAME) [--out OUT]
/// [--fail-above STAT=VALUE]… [--fail-below STAT=VALUE]… [--require-all] [--no-report]`: judges a
/// warp on every pair of a dataset (validate/warps/validation.h, docs/validate-your-warp.md).
namespace CLI {
class App;
}

namespace warpcheck {

/// Registers the `validate` subcommand on `app`.
void addValidateCommand(CLI::App& app);

}  // namespace warpcheck
