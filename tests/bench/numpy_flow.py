#!/usr/bin/env python3
"""Depth + pose ground-truth flow the way users write it today: vectorised numpy (docs/design.md §7).

Computes the exact reprojection flow with masks (sky, behind, out of frame; no occlusion) for
the depth images that `bench_flow --dump-depth DIR` writes, checks the result against
warpcheck's groundTruthFlow output dumped beside them, and prints the best-of-N time in
ns/pixel. Usage:

    bench_flow --dump-depth /tmp/wcflow
    python3 tests/bench/numpy_flow.py /tmp/wcflow [--repeats 7]

Maths (docs/design.md §3): u = i + 0.5, x = u - cx; P_b = (x Z/fx, y Z/fy, Z); P_k = R P_b + t;
(u_k, v_k) = (fx X_k/Z_k + cx, fy Y_k/Z_k + cy); flow = target - source. Sky (Z = inf) rotates
the direction only. Mask values: 0 visible, 2 out of frame, 3 behind, 4 sky (docs/design.md §5).
"""
import argparse
import json
import os
import sys
import time

import numpy as np

VISIBLE, OUT_OF_FRAME, BEHIND, SKY = 0, 2, 3, 4


def ground_truth_flow(depth, fx, fy, cx, cy, target_from_base):
    """Returns (u, v, mask) float32/float32/uint8 arrays, computed in float64."""
    h, w = depth.shape
    r = target_from_base[:3, :3]
    t = target_from_base[:3, 3]
    us = np.arange(w, dtype=np.float64) + 0.5
    vs = np.arange(h, dtype=np.float64) + 0.5
    xn = ((us - cx) / fx)[None, :]
    yn = ((vs - cy) / fy)[:, None]
    z = depth.astype(np.float64)
    sky = np.isinf(z)
    # P_k = Z (R d) + t; for sky only R d (translation vanishes at infinity).
    scale = np.where(sky, 1.0, z)
    tmask = np.where(sky, 0.0, 1.0)
    dx = r[0, 0] * xn + r[0, 1] * yn + r[0, 2]
    dy = r[1, 0] * xn + r[1, 1] * yn + r[1, 2]
    dz = r[2, 0] * xn + r[2, 1] * yn + r[2, 2]
    xk = scale * dx + tmask * t[0]
    yk = scale * dy + tmask * t[1]
    zk = scale * dz + tmask * t[2]
    behind = ~(zk > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        uk = fx * xk / zk + cx
        vk = fy * yk / zk + cy
    in_frame = (uk >= 0) & (uk < w) & (vk >= 0) & (vk < h)
    flow_u = np.where(behind, np.nan, uk - us[None, :]).astype(np.float32)
    flow_v = np.where(behind, np.nan, vk - vs[:, None]).astype(np.float32)
    mask = np.full((h, w), VISIBLE, dtype=np.uint8)
    mask[~in_frame] = OUT_OF_FRAME
    mask[behind] = BEHIND
    mask[sky] = SKY
    return flow_u, flow_v, mask


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="directory written by bench_flow --dump-depth")
    parser.add_argument("--repeats", type=int, default=7, help="best of N timings (default 7)")
    args = parser.parse_args()
    with open(os.path.join(args.dir, "setup.json")) as f:
        setup = json.load(f)
    ok = True
    for view in setup["views"]:
        depth = np.load(os.path.join(args.dir, view["depth"]))
        ref = np.load(os.path.join(args.dir, view["gt"]))
        g = np.array(view["target_from_base"], dtype=np.float64)
        params = (view["fx"], view["fy"], view["cx"], view["cy"], g)
        # Wall time (perf_counter) and this process's CPU time (process_time, which a busy
        # shared machine disturbs less); best of N each.
        best = best_cpu = float("inf")
        for _ in range(args.repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            u, v, mask = ground_truth_flow(depth, *params)
            best = min(best, time.perf_counter() - start)
            best_cpu = min(best_cpu, time.process_time() - start_cpu)
        n = depth.size
        # Agreement with warpcheck (both double maths rounded to float: equal to ~1 ulp).
        mask_equal = np.array_equal(mask, ref[..., 2].astype(np.uint8))
        finite = np.isfinite(ref[..., 0])
        same_nan = np.array_equal(finite, np.isfinite(u))
        err = max(np.max(np.abs(u[finite] - ref[..., 0][finite]), initial=0.0),
                  np.max(np.abs(v[finite] - ref[..., 1][finite]), initial=0.0))
        ok &= mask_equal and same_nan and err < 1e-4
        counts = {name: int(np.sum(mask == val)) for name, val in
                  (("visible", VISIBLE), ("out_of_frame", OUT_OF_FRAME), ("behind", BEHIND),
                   ("sky", SKY))}
        print(f"{view['width']}x{view['height']}: numpy best of {args.repeats}: "
              f"{best * 1e3:.3f} ms = {best * 1e9 / n:.2f} ns/px wall, "
              f"{best_cpu * 1e9 / n:.2f} ns/px CPU; "
              f"vs warpcheck: mask equal {mask_equal}, NaN pattern equal {same_nan}, "
              f"max |flow diff| {err:.3g} px; classes {counts}")
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
