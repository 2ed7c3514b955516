#!/usr/bin/env python3
"""warpcheck from Python in a few lines (docs/python.md): render a frame, compute the exact flow
of a small camera motion, judge a naive warp against it and print its endpoint error.

    PYTHONPATH=build/release/python python3 examples/python_quickstart.py
"""
import pathlib

import numpy as np

import warpcheck

scenes = pathlib.Path(__file__).resolve().parents[1] / "scenes"
scene = warpcheck.load_scene(str(scenes / "hills.json"))
base = warpcheck.Camera(320, 240, hfov_deg=60,
                        world_from_camera=warpcheck.load_camera(
                            str(scenes / "cameras/default.json")).world_from_camera)

# The camera flies 2 m forward (+z in its own axes) and yaws 1° to the right.
step = np.eye(4)
yaw = np.radians(1.0)
step[:3, :3] = [[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]]
step[2, 3] = 2.0
target = warpcheck.Camera(320, 240, hfov_deg=60, world_from_camera=base.world_from_camera @ step)

frame = warpcheck.render(scene, base)                     # rgb, depth, normal, id (H x W)
flow, mask = warpcheck.ground_truth(frame["depth"], base, target, scene)  # exact, with occlusion
p = warpcheck.motion(base, target)                        # (Tx, Ty, Tz, Ωx, Ωy, Ωz)

# A naive warp: rotate only, as if every pixel were infinitely far (no parallax).
far = np.full_like(frame["depth"], np.inf)
naive = warpcheck.depth_image_warp(far, base, p)
stats = warpcheck.compare(flow, mask, naive, frame["depth"])

print(f"p = {np.round(p, 4).tolist()}")
print(f"visible pixels: {np.mean(mask == 0):.1%}, occluded: {np.mean(mask == 1):.2%}")
print(f"naive warp: mean EPE {stats['noc_mean_px']:.3f} px (noc), "
      f"{stats['all_mean_px']:.3f} px (all), p95 {stats['noc_p95_px']:.3f} px")
