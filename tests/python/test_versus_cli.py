"""Every function of the package against the C++ CLI on the same input, bit for bit: the module
is a front-end over the same libraries, so it must give the very numbers the CLI writes."""
import csv
import json
import math

import numpy as np
import pytest

import warpcheck
from conftest import run_cli, same_bits


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_render_equals_cli_frame_exr(inputs, scene, tmp_path):
    out = tmp_path / "f.exr"
    run_cli("render", inputs["scene"], "--camera", inputs["camera"], "--out", out)
    camera = warpcheck.load_camera(str(inputs["camera"]))
    frame = warpcheck.render(scene, camera)
    stored = warpcheck.read_frame(str(out))
    assert frame["rgb"].shape == (48, 64, 3) and frame["rgb"].dtype == np.float32
    assert frame["depth"].shape == (48, 64) and frame["id"].dtype == np.uint32
    assert same_bits(frame["depth"], stored["depth"])  # Z is stored as float
    # R, G, B are stored as half (docs/design.md §5): equal after the same rounding.
    assert same_bits(frame["rgb"].astype(np.float16).astype(np.float32), stored["rgb"])
    assert np.isinf(frame["depth"]).any() and np.isfinite(frame["depth"]).any()
    assert stored["camera"].intrinsics == camera.intrinsics
    np.testing.assert_array_equal(stored["camera"].world_from_camera, camera.world_from_camera)
    depth_only = warpcheck.render(scene, camera, depth_only=True)
    assert set(depth_only) == {"depth", "id", "object"}
    # No objects in the scene: 0 on the terrain and trees, 0xFFFFFFFF on the sky.
    sky = np.isinf(depth_only["depth"])
    assert (depth_only["object"][sky] == 0xFFFFFFFF).all() and (depth_only["object"][~sky] == 0).all()
    assert same_bits(depth_only["depth"], frame["depth"])


def test_cameras_and_motion_equal_the_dataset_index(dataset, inputs, scene):
    path = warpcheck.load_path(str(inputs["path"]), scene)
    assert len(path) == dataset.frame_count == 6 and path.fps == 30
    for k, cam in enumerate(path.cameras):
        np.testing.assert_array_equal(cam.world_from_camera, dataset.camera(k).world_from_camera)
    for pair in dataset:
        assert same_bits(warpcheck.motion(pair.base_camera, pair.target_camera), pair.p)
        assert same_bits(path.motion(pair.base, pair.target), pair.p)


def test_ground_truth_and_models_equal_the_dataset_flows(dataset, scene):
    assert len(dataset) > 0
    for pair in dataset:
        depth = pair.base_depth
        flow, mask = warpcheck.ground_truth(depth, pair.base_camera, pair.target_camera, scene)
        assert flow.shape == (48, 64, 2) and flow.dtype == np.float32 and mask.dtype == np.uint8
        assert same_bits(flow, pair.gt_flow)
        np.testing.assert_array_equal(mask, pair.mask)
        flow_file = dataset._index.path_of(dataset._index.pairs[pair.index].flow)
        di, _ = warpcheck.read_flow(flow_file, exr_model="di")
        assert same_bits(warpcheck.depth_image_warp(depth, pair.base_camera, pair.p), di)
        lf_stored, _ = warpcheck.read_flow(flow_file, exr_model="lf")
        lf = warpcheck.linearize(depth, pair.base_camera, pair.p0)
        assert same_bits(lf.evaluate(pair.p), lf_stored)
    # Every class occurs somewhere in the tiny dataset, occlusion included.
    classes = set()
    for pair in dataset:
        classes |= set(np.unique(pair.mask).tolist())
    assert {0, 1, 2, 4} <= classes


def test_read_flow_reads_every_format_the_cli_wrote(dataset_dir, dataset):
    index = dataset._index
    for record in index.pairs[:3]:
        gt, mask = warpcheck.read_flow(index.path_of(record.flow))
        assert mask is not None
        flo, flo_mask = warpcheck.read_flow(index.path_of(record.flo))
        assert flo_mask is None and same_bits(flo, gt)
        kitti, _ = warpcheck.read_flow(index.path_of(record.kitti))
        valid = mask == 0  # the KITTI file marks Visible pixels only as valid
        assert np.all(np.isnan(kitti[~valid]))
        assert np.max(np.abs(kitti[valid] - gt[valid])) <= 1 / 128 + 1e-6


@pytest.mark.parametrize("ext", ["exr", "flo", "npy", "pfm", "png"])
def test_write_flow_round_trips_and_matches_cli_bytes(dataset, tmp_path, ext):
    pair = dataset[0]
    out = tmp_path / f"f.{ext}"
    warpcheck.write_flow(str(out), pair.gt_flow, pair.mask if ext == "exr" else None)
    back, mask = warpcheck.read_flow(str(out))
    if ext == "png":
        finite = np.isfinite(pair.gt_flow[..., 0])
        assert np.max(np.abs(back[finite] - pair.gt_flow[finite])) <= 1 / 128 + 1e-6
    else:
        assert same_bits(back, pair.gt_flow)
    if ext == "exr":
        np.testing.assert_array_equal(mask, pair.mask)
    if ext == "flo":  # the CLI's own .flo of the same pair, byte for byte
        cli_flo = dataset._index.path_of(dataset._index.pairs[0].flo)
        assert out.read_bytes() == open(cli_flo, "rb").read()
    if ext == "npy":  # a plain numpy file
        assert same_bits(np.load(out), pair.gt_flow)


def test_compare_equals_cli_validate_columns(dataset_dir, dataset, tmp_path):
    out = tmp_path / "v"
    run_cli("validate", dataset_dir, "--model", "di", "--out", out)
    rows = read_csv(out / "pairs.csv")
    assert len(rows) == len(dataset)
    for pair, row in zip(dataset, rows):
        di = warpcheck.depth_image_warp(pair.base_depth, pair.base_camera, pair.p)
        stats = warpcheck.compare(pair.gt_flow, pair.mask, di, pair.base_depth)
        for key, value in stats.items():
            column = f"candidate_{key}"
            if column not in row:
                assert key.endswith(("_count", "_missing"))
                continue
            expected = float(row[column])
            assert (math.isnan(value) and math.isnan(expected)) or value == expected, column
        assert stats["noc_mean_px"] > 0


def test_validate_equals_cli_validate(dataset_dir, dataset, tmp_path):
    """validate() with the depth-image warp written in Python: the same pairs.csv bytes as
    `warpcheck validate --model di`."""
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    run_cli("validate", dataset_dir, "--model", "di", "--out", cli_out)

    def di(pair):
        return warpcheck.depth_image_warp(pair.base_depth, pair.base_camera, pair.p)

    table = warpcheck.validate(dataset, di, out=py_out)
    assert (py_out / "pairs.csv").read_bytes() == (cli_out / "pairs.csv").read_bytes()
    results = json.loads((py_out / "results.json").read_text())
    assert results["format"] == "warpcheck-validation" and results["candidate"]["name"] == "python"
    rows = table.to_dict("records") if hasattr(table, "to_dict") else table
    cli_rows = read_csv(cli_out / "pairs.csv")
    assert [r["status"] for r in rows] == ["ok"] * len(dataset)
    for row, cli_row in zip(rows, cli_rows):
        assert row["candidate_noc_mean_px"] == float(cli_row["candidate_noc_mean_px"])
        assert row["p_tz"] == float(cli_row["p_tz"])


def test_paper_and_run_experiment_write_the_cli_files(tmp_path):
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    run_cli("paper", "--out", cli_out, "--frames", 3, "--no-report")
    files = warpcheck.paper(str(py_out), frames=3, report=False)
    assert files["table3_csv"] == f"{py_out}/table3.csv" and files["wall_seconds"] > 0
    cli_rows, py_rows = read_csv(cli_out / "frames.csv"), read_csv(py_out / "frames.csv")
    assert len(py_rows) == len(cli_rows) == 7 * 3
    # Every error statistic equal (timings differ from run to run by nature).
    for cli_row, py_row in zip(cli_rows, py_rows):
        for column, value in cli_row.items():
            if "_mean_px" in column or "_max_px" in column or column in ("sequence", "frame"):
                assert py_row[column] == value, column
    experiment = warpcheck.run_experiment(
        str(warpcheck_source("scenes/experiments/paper.json")), str(tmp_path / "run"), frames=2,
        report=False)
    assert "table3_csv" not in experiment
    assert len(read_csv(tmp_path / "run" / "frames.csv")) == 7 * 2


def warpcheck_source(relative):
    from conftest import SOURCE_DIR
    return SOURCE_DIR / relative
