// Broken plugins for tests/cli/test_cli_validate_adapters.cpp, one library per variant, written
// in C++ against the same C header (it must be usable from C++):
//   WARPCHECK_BAD_ABI       reports ABI version 999;
//   WARPCHECK_MISSING_WARP  exports everything but warpcheck_plugin_warp.
#include <warpcheck/validate/warps/warp_plugin.h>

#include <cstdlib>

struct warpcheck_plugin {
  int unused;
};

extern "C" {

__attribute__((visibility("default"))) uint32_t warpcheck_plugin_abi_version(void) {
#ifdef WARPCHECK_BAD_ABI
  return 999;
#else
  return WARPCHECK_PLUGIN_ABI_VERSION;
#endif
}

__attribute__((visibility("default"))) warpcheck_plugin* warpcheck_plugin_create(
    const char*, warpcheck_plugin_info* info) {
  info->product = WARPCHECK_PRODUCT_FLOW;
  return static_cast<warpcheck_plugin*>(std::calloc(1, sizeof(warpcheck_plugin)));
}

#ifndef WARPCHECK_MISSING_WARP
__attribute__((visibility("default"))) int warpcheck_plugin_warp(warpcheck_plugin*,
                                                                 const warpcheck_pair*,
                                                                 warpcheck_output*) {
  return 0;
}
#endif

__attribute__((visibility("default"))) const char* warpcheck_plugin_error(const warpcheck_plugin*) {
  return "";
}

__attribute__((visibility("default"))) void warpcheck_plugin_destroy(warpcheck_plugin* plugin) {
  std::free(plugin);
}

}  // extern "C"
