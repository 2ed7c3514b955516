"""The README's example script runs and prints what it says (so it cannot rot), and its EPE is
the mean endpoint error computed here in numpy."""
import os
import re
import subprocess
import sys

import numpy as np

import warpcheck
from conftest import SOURCE_DIR


def test_quickstart_example_runs_and_prints_its_epe():
    script = SOURCE_DIR / "examples" / "python_quickstart.py"
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env=dict(os.environ), timeout=300)
    assert done.returncode == 0, done.stderr
    match = re.search(r"naive warp: mean EPE ([0-9.]+) px \(noc\)", done.stdout)
    assert match, done.stdout
    printed = float(match.group(1))
    assert 0.1 < printed < 10  # a naive warp of a small motion: visibly wrong, not absurd

    # The same numbers recomputed with numpy from the module's arrays.
    namespace = {"__file__": str(script)}
    exec(compile(script.read_text().replace("print(", "(lambda *a, **k: None)("), str(script),
                 "exec"), namespace)
    flow, mask, naive, depth = (namespace[k] for k in ("flow", "mask", "naive", "frame"))
    depth = depth["depth"]
    noc = (mask == 0) & np.isfinite(depth) & np.isfinite(naive[..., 0])
    epe = np.hypot(*(naive[noc] - flow[noc]).astype(np.float64).T)
    assert abs(epe.mean() - namespace["stats"]["noc_mean_px"]) < 1e-9
    assert abs(round(epe.mean(), 3) - printed) < 1e-9
