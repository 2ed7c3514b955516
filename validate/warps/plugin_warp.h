#pragma once
/// `warpcheck validate --plugin LIB.so` (docs/validate-your-warp.md "A plugin"): a warp in a
/// shared library with the C ABI of <warpcheck/validate/warps/warp_plugin.h>, as an adapter over `Warp`
/// (validate/warps/warp.h).
#include <warpcheck/validate/warps/warp.h>

#include <memory>
#include <string>

namespace warpcheck {

/// Loads `library` (dlopen RTLD_NOW | RTLD_LOCAL), checks its ABI version and creates the
/// plugin instance with `config`. InputError (exit 2) naming the library when it cannot be
/// loaded, lacks one of the five functions (named), reports another ABI version (both named),
/// fails to create (with its message) or declares an unknown product. Calls are serialised
/// unless the plugin declares WARPCHECK_PLUGIN_THREAD_SAFE; a pair whose warp call returns
/// non-zero is `failed` with the plugin's error string.
std::unique_ptr<Warp> makePluginWarp(const std::string& library, const std::string& config);

}  // namespace warpcheck
