"""validate(dataset, fn): a Python warp judged like `warpcheck validate` (docs/python.md)."""
import csv
import math

import numpy as np
import pytest

import warpcheck


def rows_of(table):
    return table.to_dict("records") if hasattr(table, "to_dict") else table


def test_dataset_reader(dataset):
    assert len(dataset) == 5 and dataset.refresh == 3 and dataset.models[0] == "gt"
    pairs = list(dataset)
    assert [(p.base, p.target) for p in pairs] == [(0, 1), (0, 2), (0, 3), (3, 4), (3, 5)]
    pair = dataset[-1]
    assert pair.base_depth.shape == (48, 64) and pair.base_rgb.shape == (48, 64, 3)
    assert pair.target_rgb.shape == (48, 64, 3) and pair.gt_flow.shape == (48, 64, 2)
    assert pair.base_camera.intrinsics == dataset.intrinsics
    with pytest.raises(IndexError):
        dataset[5]


def test_truth_plus_a_quarter_pixel_has_mean_epe_a_quarter(dataset):
    def shifted(pair):
        flow = np.array(pair.gt_flow)
        flow[..., 0] += 0.25
        return flow

    rows = rows_of(warpcheck.validate(dataset, shifted))
    assert len(rows) == len(dataset)
    for row in rows:
        assert row["status"] == "ok"
        # float32 flows of up to ~20 px: u + 0.25 rounds by ≤ 1 ulp (1e-6 px).
        assert row["candidate_noc_mean_px"] == pytest.approx(0.25, abs=1e-5)
        assert row["candidate_all_mean_px"] == pytest.approx(0.25, abs=1e-5)
        assert row["candidate_noc_max_px"] == pytest.approx(0.25, abs=1e-5)
        assert row["candidate_noc_over05_frac"] == 0.0
        assert row["candidate_noc_density"] == 1.0


def test_an_exception_fails_its_pair_only(dataset, tmp_path):
    def flaky(pair):
        if pair.target == 2:
            raise ValueError("no flow for frame 2")
        if pair.target == 4:
            return None
        return pair.gt_flow

    out = tmp_path / "v"
    rows = rows_of(warpcheck.validate(dataset, flaky, out=out))
    status = {(r["base"], r["target"]): r["status"] for r in rows}
    assert status == {(0, 1): "ok", (0, 2): "failed", (0, 3): "ok", (3, 4): "missing",
                      (3, 5): "ok"}
    failed = next(r for r in rows if r["status"] == "failed")
    assert failed["message"] == "no flow for frame 2"
    assert math.isnan(failed["candidate_noc_mean_px"])
    for row in rows:
        if row["status"] == "ok":
            assert row["candidate_noc_mean_px"] == 0.0
    with open(out / "pairs.csv", newline="") as f:
        written = list(csv.DictReader(f))
    assert [w["status"] for w in written] == [r["status"] for r in rows]
    assert written[1]["candidate_noc_mean_px"] == ""
    assert (out / "report" / "index.html").is_file()
    quiet = tmp_path / "quiet"
    warpcheck.validate(dataset, flaky, out=quiet, report=False)
    assert sorted(p.name for p in quiet.iterdir()) == ["pairs.csv", "results.json"]


def test_a_flow_of_the_wrong_shape_is_an_input_error(dataset):
    with pytest.raises(warpcheck.InputError, match="flow returned by fn: expected"):
        warpcheck.validate(dataset, lambda pair: np.zeros((10, 10, 2), np.float32))
    with pytest.raises(warpcheck.InputError, match="dtype must be floating"):
        warpcheck.validate(dataset, lambda pair: np.zeros((48, 64, 2), np.int32))


def test_results_do_not_depend_on_threads(dataset):
    def di(pair):
        return warpcheck.depth_image_warp(pair.base_depth, pair.base_camera, pair.p)

    one = rows_of(warpcheck.validate(dataset, di, threads=1))
    all_threads = rows_of(warpcheck.validate(dataset, di))
    for a, b in zip(one, all_threads):
        for key in a:
            assert a[key] == b[key] or (isinstance(a[key], float) and math.isnan(a[key])
                                        and math.isnan(b[key])), key


def test_an_exception_message_with_a_surrogate_fails_its_pair_only(dataset, tmp_path):
    # Issue 25 item 4: os.fsdecode of a Latin-1 file name holds a lone surrogate; converting the
    # message to UTF-8 raised UnicodeEncodeError out of validate().
    import os

    def latin1(pair):
        if pair.target == 2:
            raise FileNotFoundError(os.fsdecode(b"caf\xe9.flo"))
        return pair.gt_flow

    out = tmp_path / "v"
    rows = rows_of(warpcheck.validate(dataset, latin1, out=out, report=False))
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "ok", "ok"]
    assert rows[1]["message"] == "caf\\udce9.flo"
    assert "caf\\\\udce9.flo" in (out / "results.json").read_text(encoding="utf-8")


def test_an_out_of_foreign_files_is_refused_before_fn_is_called(dataset, tmp_path):
    # Issue 25 item 17: fn ran on every pair, then validate raised.
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    calls = []

    def fn(pair):
        calls.append(pair.target)
        return pair.gt_flow

    with pytest.raises(warpcheck.InputError, match="thesis.tex"):
        warpcheck.validate(dataset, fn, out=out)
    assert calls == []
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]
