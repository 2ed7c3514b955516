#pragma once
/// `warpcheck validate --plugin LIB.so --plugin-isolated` (docs/validate-your-warp.md "A plugin
/// in its own process"; issue 25 item 6): the plugin of validate/warps/plugin_warp.h loaded in
/// child processes instead of warpcheck's, one per concurrent call, so that a crash, an `exit()`
/// or a hang (past `timeoutS`) inside the plugin fails that pair only: the child is replaced for
/// the next pair. The children are `warpcheck __plugin-host` (runPluginHost), each in its own
/// process group, fed over a Unix socket: the pair's poses, intrinsics, colour and depth in,
/// the plugin's WarpOutput back. The results are those of the in-process plugin, bit for bit.
#include <warpcheck/validate/warps/warp.h>

#include <memory>
#include <string>

namespace warpcheck {

struct IsolatedPluginOptions {
  std::string library, config;
  double timeoutS = 60;  ///< per pair; then the child's group is killed and the pair is timeout
  /// The executable that serves as host (it must dispatch `__plugin-host` to runPluginHost, as
  /// the warpcheck CLI does); empty: this process's own executable (/proc/self/exe).
  std::string hostExecutable;
};

/// Starts the first child and loads the plugin in it: InputError (exit 2) with the in-process
/// message when it cannot be loaded or created (ABI, missing function, create failure), also
/// when the child dies while loading (naming the signal).
std::unique_ptr<Warp> makeIsolatedPluginWarp(const IsolatedPluginOptions& options);

/// The name of the hidden subcommand the CLI dispatches to runPluginHost.
inline constexpr const char* kPluginHostCommand = "__plugin-host";

/// The child's side: serves requests on file descriptor `fd` until it is closed; returns the
/// exit code.
int runPluginHost(int fd);

}  // namespace warpcheck
