/* warpcheck warp plugin ABI: `warpcheck validate DATASET --plugin LIB.so` (docs/validate-your-warp.md
 * "A plugin"). Plain C (C99), usable from C and C++; installed as <warpcheck/validate/warps/warp_plugin.h>
 * and exported by find_package(warpcheck) as the interface target warpcheck::warp_plugin.
 *
 * A plugin is a shared library exporting five functions with C linkage:
 *
 *   uint32_t           warpcheck_plugin_abi_version(void);
 *   warpcheck_plugin*  warpcheck_plugin_create(const char* config, warpcheck_plugin_info* info);
 *   int                warpcheck_plugin_warp(warpcheck_plugin* plugin, const warpcheck_pair* pair,
 *                                            warpcheck_output* output);
 *   const char*        warpcheck_plugin_error(const warpcheck_plugin* plugin);
 *   void               warpcheck_plugin_destroy(warpcheck_plugin* plugin);
 *
 * Life cycle. warpcheck loads the library with dlopen(RTLD_NOW | RTLD_LOCAL); a missing function
 * is exit 2 naming the library and the function. It calls warpcheck_plugin_abi_version() first:
 * a value other than WARPCHECK_PLUGIN_ABI_VERSION is exit 2 naming both versions (the plugin was
 * built against another header). Then warpcheck_plugin_create(config, &info) once, with the
 * text of --plugin-config (never NULL, "" by default) and an info struct whose struct_size
 * warpcheck has set and whose other fields are zero: the plugin fills `product` (what it
 * writes: WARPCHECK_PRODUCT_FLOW or WARPCHECK_PRODUCT_IMAGE), `flags` and optionally `name`,
 * and returns its instance, or NULL with a message from warpcheck_plugin_error(NULL) (exit 2).
 * Then warpcheck_plugin_warp once per pair of the dataset, and warpcheck_plugin_destroy once at
 * the end (also when the run fails).
 *
 * One pair. `pair` holds the base frame and both poses (all of it valid for the call only);
 * `output->data` is a buffer warpcheck allocated with output->width * output->height *
 * output->channels floats, row-major from the top row, pre-filled with "no estimate" (NaN for
 * flow, 0 with alpha 0 for an image):
 *   - WARPCHECK_PRODUCT_FLOW: channels = 2, (u, v) interleaved per pixel: target position minus
 *     source position in pixels, stored at the *base* pixel (pixel (i, j) has its centre at
 *     (i + 0.5, j + 0.5)); NaN = no estimate.
 *   - WARPCHECK_PRODUCT_IMAGE: channels = 4, linear-light RGBA of the base frame's colour warped
 *     to the target view; alpha < 0.5 marks a hole.
 * The plugin writes the floats of `output->data` and nothing else: a plugin that points
 * `data` at its own buffer, or changes width, height, channels, product or struct_size, fails
 * that pair with a message naming the plugin, the pair and the rule (warpcheck checks the
 * fields before it reads a float). Strings the plugin returns (info->name, error messages) are
 * stored as UTF-8 without control characters: invalid bytes become U+FFFD.
 * Return 0 on success. Any other value makes that pair `failed` in pairs.csv, with the text of
 * warpcheck_plugin_error(plugin) (called right after, on the same thread) in results.json; the
 * run goes on. The string stays owned by the plugin and valid until its next call on that
 * thread.
 *
 * Threads. Unless create sets WARPCHECK_PLUGIN_THREAD_SAFE in info->flags, warpcheck makes one
 * call at a time (any thread, never two at once). With the flag it may call
 * warpcheck_plugin_warp concurrently for different pairs: the plugin must then keep its error
 * message per thread (e.g. C11 _Thread_local). Either way warpcheck's results are the same for
 * any thread count as long as the plugin's output depends only on its inputs.
 *
 * Evolution. Every struct begins with struct_size, set by whoever allocates it (warpcheck for
 * all three), to sizeof of the struct in its header. New fields are only ever appended; a plugin
 * reads a field only if struct_size covers it (WARPCHECK_PLUGIN_HAS_FIELD). A change that cannot
 * be appended bumps WARPCHECK_PLUGIN_ABI_VERSION.
 *
 * Conventions (docs/design.md §2): metres, world right-handed with z up; camera axes x right,
 * y down, z forward; depth is camera-space z (not ray length), +inf for sky; poses are
 * world_from_camera, 4x4 row-major doubles (m[4 * row + col], translation in m[3], m[7],
 * m[11]); p is the point motion from the base camera to the target camera (Tx, Ty, Tz, Ωx, Ωy,
 * Ωz), P_target = exp([Ω]x) P_base + t.
 */
#ifndef WARPCHECK_VALIDATE_WARP_PLUGIN_H
#define WARPCHECK_VALIDATE_WARP_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The ABI this header describes. */
#define WARPCHECK_PLUGIN_ABI_VERSION 1u

/** What a plugin writes (warpcheck_plugin_info.product, warpcheck_output.product). */
#define WARPCHECK_PRODUCT_FLOW 1u
#define WARPCHECK_PRODUCT_IMAGE 2u

/** warpcheck_plugin_info.flags: warpcheck_plugin_warp may run concurrently on one instance. */
#define WARPCHECK_PLUGIN_THREAD_SAFE 1u

/** True if a struct of `struct_size` bytes (as set by its allocator) holds `field`. */
#define WARPCHECK_PLUGIN_HAS_FIELD(ptr, type, field) \
  ((ptr)->struct_size >= offsetof(type, field) + sizeof((ptr)->field))

/** The plugin's instance: its own type, opaque to warpcheck. */
typedef struct warpcheck_plugin warpcheck_plugin;

/** Filled by warpcheck_plugin_create. */
typedef struct warpcheck_plugin_info {
  uint32_t struct_size; /**< set by warpcheck */
  uint32_t product;     /**< WARPCHECK_PRODUCT_FLOW or WARPCHECK_PRODUCT_IMAGE */
  uint32_t flags;       /**< WARPCHECK_PLUGIN_THREAD_SAFE or 0 */
  const char* name;     /**< optional, for results.json; static storage of the plugin */
} warpcheck_plugin_info;

/** The inputs of one base-target pair. */
typedef struct warpcheck_pair {
  uint32_t struct_size;
  int32_t pair_index;        /**< position in dataset.json "pairs" */
  int32_t base, target;      /**< frame indices */
  int32_t width, height;     /**< pixels */
  double fx, fy, cx, cy;     /**< intrinsics in pixels */
  double world_from_base[16];   /**< row-major 4x4 */
  double world_from_target[16]; /**< row-major 4x4 */
  double p[6];               /**< point motion base -> target: Tx Ty Tz (m), Ωx Ωy Ωz (rad) */
  double base_time_s, target_time_s;
  const float* base_rgb;     /**< width*height*3 linear RGB, row-major from the top; may be NULL */
  const float* base_depth;   /**< width*height camera-space z in metres, +inf = sky */
} warpcheck_pair;

/** The caller-allocated result of one pair. */
typedef struct warpcheck_output {
  uint32_t struct_size;
  uint32_t product;          /**< as the plugin declared at create */
  int32_t width, height;
  int32_t channels;          /**< 2 (flow u, v) or 4 (image RGBA) */
  float* data;               /**< width*height*channels floats, pre-filled with "no estimate" */
} warpcheck_output;

typedef uint32_t (*warpcheck_plugin_abi_version_fn)(void);
typedef warpcheck_plugin* (*warpcheck_plugin_create_fn)(const char* config,
                                                         warpcheck_plugin_info* info);
typedef int (*warpcheck_plugin_warp_fn)(warpcheck_plugin* plugin, const warpcheck_pair* pair,
                                        warpcheck_output* output);
typedef const char* (*warpcheck_plugin_error_fn)(const warpcheck_plugin* plugin);
typedef void (*warpcheck_plugin_destroy_fn)(warpcheck_plugin* plugin);

/** The exported symbol names, in the order warpcheck resolves them. */
#define WARPCHECK_PLUGIN_ABI_VERSION_SYMBOL "warpcheck_plugin_abi_version"
#define WARPCHECK_PLUGIN_CREATE_SYMBOL "warpcheck_plugin_create"
#define WARPCHECK_PLUGIN_WARP_SYMBOL "warpcheck_plugin_warp"
#define WARPCHECK_PLUGIN_ERROR_SYMBOL "warpcheck_plugin_error"
#define WARPCHECK_PLUGIN_DESTROY_SYMBOL "warpcheck_plugin_destroy"

/** Declarations for the plugin's own definitions (export them with default visibility). */
uint32_t warpcheck_plugin_abi_version(void);
warpcheck_plugin* warpcheck_plugin_create(const char* config, warpcheck_plugin_info* info);
int warpcheck_plugin_warp(warpcheck_plugin* plugin, const warpcheck_pair* pair,
                          warpcheck_output* output);
const char* warpcheck_plugin_error(const warpcheck_plugin* plugin);
void warpcheck_plugin_destroy(warpcheck_plugin* plugin);

#ifdef __cplusplus
}
#endif

#endif /* WARPCHECK_VALIDATE_WARP_PLUGIN_H */
