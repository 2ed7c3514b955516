"""warpcheck: exact ray-traced ground truth for image-based-rendering warps, from Python.

A thin package over the C++ libraries (the compiled ``_warpcheck``): every computation is a call
into raytrace, flow, validate or report; this file adds only the Pythonic dataset reader and
``validate``'s table. Conventions (docs/design.md §2, docs/python.md):

- arrays are rows first: an image is H x W (x C), row 0 at the top; pixel (i, j) = array[j, i]
  has its centre at u = i + 0.5, v = j + 0.5;
- camera axes are OpenCV's (x right, y down, z forward); poses are ``world_from_camera`` 4x4
  (rows first, metres; world x east, y north, z up);
- depth is camera-space z in metres, +inf for sky;
- flow is H x W x 2 float32 (u, v) = target - source in pixels, stored at the base pixel;
- p = (Tx, Ty, Tz, Ωx, Ωy, Ωz) is the point motion base -> target (forward flight: Tz < 0).

Bad input raises :class:`InputError` (a ValueError) carrying the CLI's message; runtime
failures raise RuntimeError. The GIL is released while the libraries work.
"""
from __future__ import annotations

import contextlib
import os

import numpy as _np

from ._warpcheck import (  # noqa: F401  (re-exported API)
    Camera,
    CameraPath,
    IncrementalDepthImageWarp,
    IncrementalLinearizedFlow,
    InputError,
    Intrinsics,
    LinearizedFlow,
    Scene,
    __version__,
    compare,
    depth_image_warp,
    depth_image_warp_point,
    ground_truth,
    linearize,
    load_camera,
    load_path,
    load_scene,
    motion,
    paper,
    read_flow,
    read_frame,
    render,
    run_experiment,
    scale_factors,
    set_threads,
    splat,
    target_from_base,
    write_flow,
)
from . import _warpcheck

__all__ = [
    "Camera", "CameraPath", "Dataset", "IncrementalDepthImageWarp", "IncrementalLinearizedFlow",
    "InputError", "Intrinsics", "LinearizedFlow", "Pair", "Scene", "compare", "depth_image_warp",
    "depth_image_warp_point", "ground_truth", "linearize", "load_camera", "load_path",
    "load_scene", "motion", "paper", "read_flow", "read_frame", "render", "run_experiment",
    "scale_factors", "set_threads", "splat", "target_from_base", "threads", "validate",
    "write_flow",
]

MASK_VISIBLE, MASK_OCCLUDED, MASK_OUT_OF_FRAME, MASK_BEHIND, MASK_SKY = 0, 1, 2, 3, 4


@contextlib.contextmanager
def threads(count: int):
    """Context manager: at most ``count`` worker threads inside the block (0 = all cores),
    as the CLI's ``--threads``; the module-wide setting is restored afterwards to all cores."""
    set_threads(count)
    try:
        yield
    finally:
        set_threads(0)


def _camera(intrinsics: Intrinsics, world_from_camera) -> Camera:
    return Camera(intrinsics.width, intrinsics.height, focal_px=intrinsics.fx,
                  principal_point=(intrinsics.cx, intrinsics.cy),
                  world_from_camera=world_from_camera)


class Pair:
    """One base-target pair of a :class:`Dataset`.

    Plain attributes: ``index`` (position in dataset.json), ``base`` and ``target`` (frame
    indices), ``p`` (6 float64, the point motion base -> target), ``p0`` (the linearization
    point of the dataset's lf models), ``base_camera`` and ``target_camera``. Arrays are read
    from the dataset's files on first access and then kept: ``base_rgb`` (H x W x 3 float32),
    ``base_depth`` (H x W float32, +inf = sky), ``target_rgb``, ``target_depth``, ``gt_flow``
    (H x W x 2 float32) and ``mask`` (H x W uint8, docs/design.md §5 values).
    """

    def __init__(self, dataset: "Dataset", index: int, base_rgb=None, base_depth=None):
        record = dataset._index.pairs[index]
        self._dataset = dataset
        self.index = index
        self.base = record.base
        self.target = record.target
        self.p = record.p
        self.p0 = record.p0
        self.base_camera = dataset.camera(record.base)
        self.target_camera = dataset.camera(record.target)
        self._flow_file = dataset._index.path_of(record.flow)
        self._base = None if base_depth is None else {"rgb": base_rgb, "depth": base_depth}
        self._target = None
        self._truth = None

    def _base_frame(self):
        if self._base is None:
            self._base = self._dataset.frame(self.base)
        return self._base

    def _target_frame(self):
        if self._target is None:
            self._target = self._dataset.frame(self.target)
        return self._target

    def _ground_truth(self):
        if self._truth is None:
            self._truth = read_flow(self._flow_file)
        return self._truth

    @property
    def base_rgb(self):
        return self._base_frame()["rgb"]

    @property
    def base_depth(self):
        return self._base_frame()["depth"]

    @property
    def target_rgb(self):
        return self._target_frame()["rgb"]

    @property
    def target_depth(self):
        return self._target_frame()["depth"]

    @property
    def gt_flow(self):
        return self._ground_truth()[0]

    @property
    def mask(self):
        return self._ground_truth()[1]

    def __repr__(self):
        return f"Pair(index={self.index}, base={self.base}, target={self.target})"


class Dataset:
    """A dataset directory written by ``warpcheck dataset`` (docs/design.md §5), read by the
    strict reader: ``dataset.json`` is validated up front (InputError on any problem), files
    are read when a pair's arrays are first used.

    ``len(ds)`` is the number of pairs, ``ds[i]`` and iteration give :class:`Pair` objects.
    Also: ``intrinsics``, ``fps``, ``refresh``, ``models``, ``frame_count``, ``camera(k)`` and
    ``frame(k)`` (a frame's arrays as from :func:`read_frame`).
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        self._index = _warpcheck._read_dataset_index(self.path)
        self.intrinsics = self._index.intrinsics
        self.fps = self._index.fps
        self.refresh = self._index.refresh
        self.models = list(self._index.models)
        self.scene_name = self._index.scene_name
        self.path_name = self._index.path_name
        self.frame_count = len(self._index.frames)

    def __len__(self):
        return len(self._index.pairs)

    def __getitem__(self, index: int) -> Pair:
        if index < 0:
            index += len(self)
        if not 0 <= index < len(self):
            raise IndexError(f"pair index {index} out of range for {len(self)} pairs")
        return Pair(self, index)

    def __iter__(self):
        return (Pair(self, i) for i in range(len(self)))

    def camera(self, frame: int) -> Camera:
        """The Camera of frame ``frame`` (dataset intrinsics and its world_from_camera)."""
        return _camera(self.intrinsics, self._index.frames[frame].world_from_camera)

    def frame(self, frame: int) -> dict:
        """Frame ``frame``'s EXR as arrays: 'rgb', 'depth' (and 'normal' if stored)."""
        return read_frame(self._index.path_of(self._index.frames[frame].image))

    def __repr__(self):
        return f"Dataset({self.path!r}, pairs={len(self)}, frames={self.frame_count})"


def _as_table(rows):
    try:
        import pandas
    except ImportError:
        return rows
    return pandas.DataFrame(rows)


def validate(dataset, fn, out=None, *, name: str = "python", description: str | None = None,
             report: bool = True, threads: int = 0):
    """Runs ``fn(pair) -> flow`` as the user's warp on every pair of ``dataset`` (a
    :class:`Dataset` or its directory) and judges it against the ground truth, the Python form
    of ``warpcheck validate``.

    ``fn`` gets a :class:`Pair` (its ``base_rgb``/``base_depth`` already loaded) and returns
    an H x W x 2 flow (u, v; NaN = no estimate), or None for "no estimate for this pair"
    (status missing). An exception raised by ``fn`` marks that pair failed, its message the
    exception's text; the other pairs still run. A returned array of the wrong shape or a
    non-floating dtype raises InputError for the whole run.

    Calls of ``fn`` run one at a time (they hold the GIL) in an order that is not fixed: the
    judging of the other pairs runs in parallel meanwhile. The results do not depend on the
    order or the thread count as long as ``fn``'s answer for a pair depends only on the pair.

    Returns one row per pair in dataset order, as a list of dicts (a pandas DataFrame if pandas
    is importable) with the columns of pairs.csv (base, target, offset, status, p_*,
    candidate_<set>_<stat>, candidate_<set>_density; NaN for pairs not ok) and 'message'.
    With ``out``, writes OUT/pairs.csv, OUT/results.json and (unless ``report=False``, the
    CLI's --no-report) the HTML report OUT/report/ exactly as the CLI.
    """
    if not isinstance(dataset, Dataset):
        dataset = Dataset(dataset)
    if description is None:
        description = f"Python callable {getattr(fn, '__qualname__', type(fn).__name__)}"

    def callback(index, base_rgb, base_depth):
        return fn(Pair(dataset, index, base_rgb, base_depth))

    rows = _warpcheck._validate(dataset._index, callback, name, description,
                                "" if out is None else os.fspath(out), report, threads)
    return _as_table(rows)
