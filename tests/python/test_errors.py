"""Bad input: a clear exception naming the argument, never a crash; InputError carries exactly
the CLI's message (docs/python.md "Errors")."""
import json

import numpy as np
import pytest

import warpcheck
from conftest import run_cli


@pytest.fixture(scope="module")
def cameras(inputs):
    camera = warpcheck.load_camera(str(inputs["camera"]))
    pose = camera.world_from_camera
    pose[0, 3] += 1.0
    return camera, warpcheck.Camera(64, 48, hfov_deg=60, world_from_camera=pose)


def depth_of(camera, dtype=np.float32):
    return np.full((camera.height, camera.width), 50.0, dtype)


def test_input_error_is_a_value_error_with_the_cli_message(inputs, tmp_path):
    bad = tmp_path / "bad-camera.json"
    bad.write_text(json.dumps({"width": 64, "height": 48, "hfov_deg": 200,
                               "position_m": [0, 0, 0]}))
    done = run_cli("render", inputs["scene"], "--camera", bad, "--out", tmp_path / "x.exr",
                   check=False)
    assert done.returncode == 2
    with pytest.raises(warpcheck.InputError) as caught:
        warpcheck.load_camera(str(bad))
    assert isinstance(caught.value, ValueError)
    assert done.stderr.strip() == f"warpcheck: error: {caught.value}"
    assert caught.value.file == str(bad) and caught.value.where == "/hfov_deg"
    assert not (tmp_path / "x.exr").exists()


def test_missing_files_raise_input_error(tmp_path):
    for load, name in ((warpcheck.load_scene, "missing.json"),
                       (warpcheck.load_camera, "missing.json"), (warpcheck.read_flow, "f.flo"),
                       (warpcheck.Dataset, "no-dataset")):
        with pytest.raises(warpcheck.InputError) as caught:
            load(str(tmp_path / name))
        assert str(tmp_path / name) in str(caught.value)


def test_wrong_dtype(cameras):
    base, target = cameras
    with pytest.raises(warpcheck.InputError, match=r"depth: .*dtype must be floating"):
        warpcheck.ground_truth(depth_of(base, np.int32), base, target)
    with pytest.raises(warpcheck.InputError, match=r"depth: expected .* got list"):
        warpcheck.ground_truth([[1.0]], base, target)
    # Another floating dtype is converted once: the same result as float32.
    f64, _ = warpcheck.ground_truth(depth_of(base, np.float64), base, target)
    f32, _ = warpcheck.ground_truth(depth_of(base), base, target)
    assert np.array_equal(f64, f32)


def test_wrong_shape(cameras):
    base, target = cameras
    with pytest.raises(warpcheck.InputError, match=r"shape \(48, 64\).*shape \(64, 48\)"):
        warpcheck.ground_truth(np.ones((64, 48), np.float32), base, target)
    with pytest.raises(warpcheck.InputError, match="must have 2 axes"):
        warpcheck.depth_image_warp(np.ones((48, 64, 1), np.float32), base, np.zeros(6))
    with pytest.raises(warpcheck.InputError, match=r"flow: .*last axis must have 2"):
        warpcheck.write_flow("/tmp/never.flo", np.zeros((4, 4, 3), np.float32))
    with pytest.raises(warpcheck.InputError, match=r"^p: expected 6 numbers"):
        warpcheck.depth_image_warp(depth_of(base), base, [0, 0, 0])


def test_non_contiguous_input(cameras):
    base, target = cameras
    wide = np.ones((48, 128), np.float32)
    with pytest.raises(warpcheck.InputError, match="not C-contiguous"):
        warpcheck.ground_truth(wide[:, ::2], base, target)
    with pytest.raises(warpcheck.InputError, match="not C-contiguous"):
        warpcheck.linearize(np.asfortranarray(depth_of(base)), base, np.zeros(6))


def test_nan_pose_and_nan_motion(cameras):
    base, _ = cameras
    pose = np.eye(4)
    pose[1, 3] = np.nan
    with pytest.raises(warpcheck.InputError, match=r"/world_from_camera/1/3: nan is not finite"):
        warpcheck.Camera(64, 48, hfov_deg=60, world_from_camera=pose)
    skewed = np.eye(4)
    skewed[0, 0] = 2.0
    with pytest.raises(warpcheck.InputError, match="must be a rotation"):
        warpcheck.Camera(64, 48, hfov_deg=60, world_from_camera=skewed)
    with pytest.raises(warpcheck.InputError, match=r"p\[2\]: nan \(Tz\) must be a finite"):
        warpcheck.depth_image_warp(depth_of(base), base, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(warpcheck.InputError, match="give exactly one"):
        warpcheck.Camera(64, 48)


def test_bad_depth_values_and_mismatched_cameras(cameras):
    base, target = cameras
    depth = depth_of(base)
    depth[3, 5] = -1.0
    with pytest.raises(warpcheck.InputError):
        warpcheck.ground_truth(depth, base, target)
    other = warpcheck.Camera(64, 48, hfov_deg=50)
    with pytest.raises(warpcheck.InputError, match="intrinsics differ"):
        warpcheck.ground_truth(depth_of(base), base, other)


def test_threads_argument_is_checked(cameras):
    base, target = cameras
    with pytest.raises(warpcheck.InputError, match="threads"):
        warpcheck.ground_truth(depth_of(base), base, target, threads=-1)
    with pytest.raises(warpcheck.InputError, match="threads"):
        warpcheck.set_threads(-3)


@pytest.mark.parametrize("value, shown", [(256, "256"), (257, "257"), (-1, "-1"), (5, "5")])
def test_mask_values_are_checked_before_the_conversion_to_uint8(value, shown):
    # Issue 25 item 18: an int16 mask of 256 wrapped to 0 (visible) and was accepted; -1 was
    # reported as 255.
    gt = np.zeros((4, 5, 2), np.float32)
    depth = np.full((4, 5), 10.0, np.float32)
    mask = np.zeros((4, 5), np.int16)
    mask[2, 3] = value
    with pytest.raises(warpcheck.InputError,
                       match=rf"mask: value {shown} at row 2, column 3 is not a mask value 0\.\.4"):
        warpcheck.compare(gt, mask, gt, depth)
    mask[2, 3] = 4
    assert "all_mean_px" in warpcheck.compare(gt, mask, gt, depth)


def test_ctrl_c_stops_a_long_render_between_tiles(scene, cameras):
    # Issue 25 item 19: SIGINT raised KeyboardInterrupt only when render() returned. A render 25
    # times the size of a timed one is interrupted 0.2 s in: it must stop long before it would
    # end, with KeyboardInterrupt.
    import os
    import signal
    import threading
    import time

    base, _ = cameras
    pose = base.world_from_camera

    def camera(side):
        return warpcheck.Camera(side, side, hfov_deg=60, world_from_camera=pose)

    start = time.monotonic()
    warpcheck.render(scene, camera(1000), depth_only=True, threads=1)
    small = time.monotonic() - start
    timer = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            warpcheck.render(scene, camera(5000), depth_only=True, threads=1)
    finally:
        timer.cancel()
    elapsed = time.monotonic() - start
    # The frame's 200 MB are allocated before the first tile: allow that, yet far less than the
    # whole render (>= 25 small renders).
    assert elapsed < 0.5 + 10 * small, (elapsed, small)
