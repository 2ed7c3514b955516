"""`cmake --install` puts the package into the interpreter's site-packages path (relative to the
install prefix), and it imports from there."""
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

BUILD_DIR = os.environ.get("WARPCHECK_BUILD_DIR")


@pytest.mark.skipif(not BUILD_DIR, reason="needs WARPCHECK_BUILD_DIR (set by ctest)")
def test_cmake_install_puts_an_importable_package_into_site_packages(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", BUILD_DIR, "--prefix", str(prefix)], check=True,
                   capture_output=True)
    platlib = Path(sysconfig.get_path("platlib"))
    # The interpreter's platlib under the default prefix maps to the same path under ours.
    relative = platlib.relative_to("/usr/local") if platlib.is_relative_to("/usr/local") else None
    installed = list(prefix.rglob("warpcheck/__init__.py"))
    assert len(installed) == 1
    site = installed[0].parent.parent
    if relative is not None:
        assert site == prefix / relative
    assert list(site.glob("warpcheck/_warpcheck*.so")) and (site / "warpcheck/__init__.pyi").exists()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    done = subprocess.run([sys.executable, "-c", "import warpcheck; print(warpcheck.__file__, "
                           "warpcheck.Camera(8, 6, hfov_deg=60).intrinsics.fx)"],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(str(site))
