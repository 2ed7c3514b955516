// A plugin that breaks the rules of <warpcheck/validate/warps/warp_plugin.h> on purpose, for
// tests/cli/test_cli_hostile_warps.cpp (issue 25). --plugin-config picks the misbehaviour:
//   replace-data     points output->data at its own buffer of zeros;
//   size=W,H         writes W and H into output->width and ->height (then "succeeds");
//   latin1           names itself and fails every pair with Latin-1 bytes, an ESC sequence,
//                    a CR and a lone continuation byte in the strings (not UTF-8);
//   ok               leaves everything alone (every pair: no estimate);
//   crash-pair=N     raises SIGSEGV on pair index N (the others: no estimate);
//   exit-pair=N      calls exit(0) on pair index N;
//   hang-pair=N      sleeps forever on pair index N.
#include <unistd.h>
#include <warpcheck/validate/warps/warp_plugin.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

struct warpcheck_plugin {
  char mode[64];
  int width, height, pair;
  std::vector<float> own;
};

namespace {
const char* gCreateError = "";
}

extern "C" {

__attribute__((visibility("default"))) uint32_t warpcheck_plugin_abi_version(void) {
  return WARPCHECK_PLUGIN_ABI_VERSION;
}

__attribute__((visibility("default"))) warpcheck_plugin* warpcheck_plugin_create(
    const char* config, warpcheck_plugin_info* info) {
  auto* p = new warpcheck_plugin{};
  std::snprintf(p->mode, sizeof p->mode, "%s", config);
  char verb[16] = {};
  if (std::sscanf(config, "size=%d,%d", &p->width, &p->height) == 2) {
    std::snprintf(p->mode, sizeof p->mode, "size");
  } else if (std::sscanf(config, "%15[a-z]-pair=%d", verb, &p->pair) == 2 &&
             (std::strcmp(verb, "crash") == 0 || std::strcmp(verb, "exit") == 0 ||
              std::strcmp(verb, "hang") == 0)) {
    std::snprintf(p->mode, sizeof p->mode, "%s", verb);
  } else if (std::strcmp(config, "replace-data") != 0 && std::strcmp(config, "latin1") != 0 &&
             std::strcmp(config, "ok") != 0) {
    gCreateError = "hostile plugin: unknown config";
    delete p;
    return nullptr;
  }
  info->product = WARPCHECK_PRODUCT_FLOW;
  info->flags = 0;
  if (std::strcmp(p->mode, "latin1") == 0) info->name = "caf\xe9 \x1b[2J";
  return p;
}

__attribute__((visibility("default"))) int warpcheck_plugin_warp(warpcheck_plugin* p,
                                                                 const warpcheck_pair* pair,
                                                                 warpcheck_output* out) {
  if (std::strcmp(p->mode, "replace-data") == 0) {
    // warpcheck must neither read nor free it (calls are serialised: flags 0).
    p->own.assign(size_t(pair->width) * size_t(pair->height) * 2, 0.0f);
    out->data = p->own.data();
    return 0;
  }
  if (std::strcmp(p->mode, "size") == 0) {
    out->width = p->width;
    out->height = p->height;
    return 0;
  }
  if (std::strcmp(p->mode, "latin1") == 0) return 1;
  if (pair->pair_index == p->pair) {
    if (std::strcmp(p->mode, "crash") == 0) std::raise(SIGSEGV);
    if (std::strcmp(p->mode, "exit") == 0) std::exit(0);
    if (std::strcmp(p->mode, "hang") == 0) {
      for (;;) ::sleep(600);
    }
  }
  return 0;
}

__attribute__((visibility("default"))) const char* warpcheck_plugin_error(
    const warpcheck_plugin* p) {
  if (p == nullptr) return gCreateError;
  return "caf\xe9\r \x1b[31mred\x1b[0m \x80 end";
}

__attribute__((visibility("default"))) void warpcheck_plugin_destroy(warpcheck_plugin* p) {
  delete p;
}

}  // extern "C"
