/* An example warp plugin (<warpcheck/validate/warps/warp_plugin.h>, docs/validate-your-warp.md "A plugin"):
 * the exact depth-image warp of a static scene computed from the pair's inputs alone. Each base
 * pixel (i, j) with depth Z is lifted to the camera point ((u - cx) / fx Z, (v - cy) / fy Z, Z)
 * at its centre u = i + 0.5, v = j + 0.5, moved to the world by world_from_base, into the target
 * camera by the inverse of world_from_target (a rigid pose: R^T (x - t)) and projected; the flow
 * is the target position minus (u, v). Sky and points not in front of the target camera get NaN
 * (no estimate).
 *
 * tests/plugin/depth_warp.py is the same warp as a program and tests/cli/test_cli_validate_adapters
 * writes it as files: every operation is in the same order, in IEEE double, so all three give the
 * same bits (build with -ffp-contract=off so that no multiply-add is fused).
 *
 * --plugin-config "fail-pair=N" makes the pair with index N fail (to show a per-pair error).
 * Plain C99; built against the installed package by tests/plugin/project. */
#include <warpcheck/validate/warps/warp_plugin.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__)
#define EXAMPLE_EXPORT __attribute__((visibility("default")))
#else
#define EXAMPLE_EXPORT
#endif

struct warpcheck_plugin {
  int fail_pair; /* pair index to fail, -1 for none */
  char error[256];
};

static char create_error[256];

EXAMPLE_EXPORT uint32_t warpcheck_plugin_abi_version(void) { return WARPCHECK_PLUGIN_ABI_VERSION; }

EXAMPLE_EXPORT warpcheck_plugin* warpcheck_plugin_create(const char* config,
                                                         warpcheck_plugin_info* info) {
  int fail_pair = -1;
  if (config[0] != '\0' && sscanf(config, "fail-pair=%d", &fail_pair) != 1) {
    snprintf(create_error, sizeof create_error,
             "example plugin: unknown config '%s' (expected fail-pair=N)", config);
    return NULL;
  }
  warpcheck_plugin* plugin = (warpcheck_plugin*)calloc(1, sizeof *plugin);
  if (plugin == NULL) {
    snprintf(create_error, sizeof create_error, "example plugin: out of memory");
    return NULL;
  }
  plugin->fail_pair = fail_pair;
  info->product = WARPCHECK_PRODUCT_FLOW;
  info->flags = 0; /* one call at a time: `error` is per instance */
  if (WARPCHECK_PLUGIN_HAS_FIELD(info, warpcheck_plugin_info, name)) {
    info->name = "example depth-image warp";
  }
  return plugin;
}

/* Element (row, col) of a row-major 4x4 matrix. */
static double at(const double* m, int row, int col) { return m[4 * row + col]; }

EXAMPLE_EXPORT int warpcheck_plugin_warp(warpcheck_plugin* plugin, const warpcheck_pair* pair,
                                         warpcheck_output* output) {
  if (pair->pair_index == plugin->fail_pair) {
    snprintf(plugin->error, sizeof plugin->error,
             "example plugin: asked to fail on pair %06d-%06d", pair->base, pair->target);
    return 1;
  }
  const double* b = pair->world_from_base;
  const double* t = pair->world_from_target;
  for (int j = 0; j < pair->height; ++j) {
    for (int i = 0; i < pair->width; ++i) {
      const size_t n = (size_t)j * (size_t)pair->width + (size_t)i;
      const double u = i + 0.5, v = j + 0.5;
      const double z = pair->base_depth[n];
      const double x = (u - pair->cx) / pair->fx * z, y = (v - pair->cy) / pair->fy * z;
      double d[3];
      for (int r = 0; r < 3; ++r) {
        const double world = at(b, r, 0) * x + at(b, r, 1) * y + at(b, r, 2) * z + at(b, r, 3);
        d[r] = world - at(t, r, 3);
      }
      double c[3];
      for (int r = 0; r < 3; ++r) c[r] = at(t, 0, r) * d[0] + at(t, 1, r) * d[1] + at(t, 2, r) * d[2];
      if (!isfinite(z) || !(c[2] > 0.0)) continue; /* stays NaN: no estimate */
      output->data[2 * n] = (float)(pair->fx * c[0] / c[2] + pair->cx - u);
      output->data[2 * n + 1] = (float)(pair->fy * c[1] / c[2] + pair->cy - v);
    }
  }
  return 0;
}

EXAMPLE_EXPORT const char* warpcheck_plugin_error(const warpcheck_plugin* plugin) {
  return plugin == NULL ? create_error : plugin->error;
}

EXAMPLE_EXPORT void warpcheck_plugin_destroy(warpcheck_plugin* plugin) { free(plugin); }
