#!/usr/bin/env python3
"""The Python package's cost at 1920x1080 (docs/python.md "Performance", docs/design.md §7):

- module ``warpcheck.ground_truth`` (no scene: exact flow with masks, no occlusion) against the
  same C++ call (groundTruthFlow into a fresh FlowField, as the module does) timed in C++ in
  the same process on the same depth: the Python overhead, target <= 5 %;
- against the vectorised numpy reprojection of tests/bench/numpy_flow.py (what users write
  today): the speed-up, checked to give the same flow and mask.

Best of N wall-clock times (a busy shared machine only ever adds time); numpy gets N/3. Usage:

    PYTHONPATH=build/release/python python3 tests/bench/bench_python.py [--repeats 15]
"""
import argparse
import os
import pathlib
import sys
import time

import numpy as np

import warpcheck

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from numpy_flow import ground_truth_flow  # noqa: E402


def best_of(repeats, fn):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


# glibc returns large freed blocks to the kernel (munmap, heap trim), so each call's fresh output
# of 18 MB page-faults anew, at a cost that swings 10x with the machine's load and with what ran
# before; that would be measured instead of the call. With these tunables freed memory stays
# resident, as in a long-running process at steady state, for both sides alike.
MALLOC_TUNABLES = "glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=4294967296"


def main():
    if os.environ.get("GLIBC_TUNABLES") != MALLOC_TUNABLES:
        os.environ["GLIBC_TUNABLES"] = MALLOC_TUNABLES
        os.execv(sys.executable, [sys.executable, *sys.argv])
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--threads", type=int, default=0, help="0 = all cores")
    args = parser.parse_args()
    warpcheck.set_threads(args.threads)
    scenes = HERE.parents[1] / "scenes"
    scene = warpcheck.load_scene(str(scenes / "hills.json"))
    pose = warpcheck.load_camera(str(scenes / "cameras/default.json")).world_from_camera
    base = warpcheck.Camera(args.width, args.height, hfov_deg=60, world_from_camera=pose)
    step = np.eye(4)
    angle = np.radians(0.5)
    step[:3, :3] = [[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]]
    step[:3, 3] = [0.3, -0.1, 2.0]
    target = warpcheck.Camera(args.width, args.height, hfov_deg=60,
                              world_from_camera=pose @ step)
    depth = warpcheck.render(scene, base, depth_only=True)["depth"]
    n = depth.size

    # Each measurement in its own block of repeats, the blocks twice over: the allocator's
    # state (a fresh 18 MB output per call, page faults or not) depends on what ran just before,
    # and numpy's temporaries must not disturb the two warpcheck timings.
    cpp = module = numpy_time = float("inf")
    intr = base.intrinsics
    g = warpcheck.target_from_base(base, target)
    for _ in range(2):
        cpp = min(cpp, warpcheck._warpcheck._time_ground_truth(depth, base, target, args.repeats))
        module = min(module, best_of(args.repeats, lambda: warpcheck.ground_truth(depth, base, target)))
    numpy_time = best_of(max(3, args.repeats // 3), lambda: ground_truth_flow(
        depth, intr.fx, intr.fy, intr.cx, intr.cy, g))

    flow, mask = warpcheck.ground_truth(depth, base, target)
    u, v, numpy_mask = ground_truth_flow(depth, intr.fx, intr.fy, intr.cx, intr.cy, g)
    finite = np.isfinite(u)
    agree = (np.array_equal(mask, numpy_mask)
             and np.array_equal(finite, np.isfinite(flow[..., 0]))
             and max(np.max(np.abs(flow[..., 0][finite] - u[finite])),
                     np.max(np.abs(flow[..., 1][finite] - v[finite]))) < 1e-4)
    print(f"{args.width}x{args.height}, best of {args.repeats}, threads "
          f"{args.threads or 'all'}:")
    print(f"  C++ groundTruthFlow call : {cpp * 1e3:8.3f} ms = {cpp * 1e9 / n:.3f} ns/px")
    print(f"  warpcheck.ground_truth   : {module * 1e3:8.3f} ms = {module * 1e9 / n:.3f} ns/px "
          f"-> Python overhead {100 * (module / cpp - 1):+.1f} %")
    print(f"  numpy reprojection       : {numpy_time * 1e3:8.3f} ms = "
          f"{numpy_time * 1e9 / n:.3f} ns/px -> module is {numpy_time / module:.1f}x faster")
    print(f"  module and numpy agree (mask, NaN pattern, flow to 1e-4 px): {agree}")
    print(f"  (GLIBC_TUNABLES={MALLOC_TUNABLES})")
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}, warpcheck {warpcheck.__version__}")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
