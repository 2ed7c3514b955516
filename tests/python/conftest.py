"""Shared fixtures of the Python package tests (docs/python.md, docs/testing.md).

The package comes from the build tree (PYTHONPATH set by ctest, tests/python/CMakeLists.txt);
the CLI it is compared with is WARPCHECK_EXE. Inputs are the tiny scene and path of
tests/support/tiny_scene.h, written here as files.
"""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import warpcheck

SOURCE_DIR = Path(os.environ.get("WARPCHECK_SOURCE_DIR", Path(__file__).resolve().parents[2]))
EXE = os.environ.get("WARPCHECK_EXE", str(SOURCE_DIR / "build/release/validate/warpcheck"))

# The same scene and path as tests/support/tiny_scene.h (kTinySceneJson, kTinyPathJson).
TINY_SCENE = {
    "name": "tiny-hills",
    "terrain": {"type": "procedural", "seed": 7, "size_m": [1000, 1000], "cell_m": 10,
                "amplitude_m": 60, "base_height_m": 100, "wavelength_m": 400, "octaves": 3},
    "forest": {"coverage": 0.6, "mask_wavelength_m": 300, "spacing_m": 10, "density": 0.8,
               "height_m": [8, 20], "max_slope_deg": 40},
}
TINY_PATH = {
    "name": "tiny-flight", "fps": 30, "frames": 6,
    "camera": {"width": 64, "height": 48, "hfov_deg": 60},
    "start": {"position_m": [500, 500], "altitude_agl_m": 25, "heading_deg": 30,
              "pitch_deg": -3, "roll_deg": 0},
    "ego_velocity": {"tz_kmh": 150, "ry_deg_s": 40, "rz_deg_s": 20},
}
TINY_CAMERA = {"width": 64, "height": 48, "hfov_deg": 60, "position_m": [500, 500, 190],
               "heading_deg": 30, "pitch_deg": -8, "roll_deg": 0}


def run_cli(*args, check=True):
    """Runs the warpcheck executable; returns the CompletedProcess (text output)."""
    done = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True)
    if check and done.returncode != 0:
        raise AssertionError(f"warpcheck {' '.join(map(str, args))} exited {done.returncode}:\n"
                             f"{done.stderr}")
    return done


def same_bits(a, b):
    """True if two float arrays hold the same values bit for bit (NaN patterns included)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture(scope="session")
def inputs(tmp_path_factory):
    """Paths of the tiny scene, path and camera files."""
    d = tmp_path_factory.mktemp("inputs")
    files = {"scene": d / "tiny.json", "path": d / "tiny-path.json", "camera": d / "cam.json"}
    files["scene"].write_text(json.dumps(TINY_SCENE))
    files["path"].write_text(json.dumps(TINY_PATH))
    files["camera"].write_text(json.dumps(TINY_CAMERA))
    return files


@pytest.fixture(scope="session")
def scene(inputs):
    return warpcheck.load_scene(str(inputs["scene"]))


@pytest.fixture(scope="session")
def dataset_dir(inputs, tmp_path_factory):
    """A dataset written by the CLI (every model, .flo and KITTI files), refresh 3."""
    out = tmp_path_factory.mktemp("ds") / "ds"
    run_cli("dataset", inputs["scene"], inputs["path"], "--out", out, "--refresh", 3, "--flo",
            "--kitti")
    return out


@pytest.fixture(scope="session")
def dataset(dataset_dir):
    return warpcheck.Dataset(dataset_dir)
