#!/usr/bin/env bash
# warpcheck set-up: installs missing Debian 12 packages, configures and builds (Release), then
#   ./setup.sh run    runs the main job (`warpcheck paper`, the paper's Table 3) and prints where
#                     the report is;
#   ./setup.sh test   runs the whole test suite (ctest).
# Run as root (or a user with sudo) on Debian 12 with the package registry reachable.
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-run}
case "$mode" in run|test|build) ;; *) echo "usage: $0 [run|test|build]" >&2; exit 2 ;; esac

packages=(build-essential cmake git pkg-config
  libembree-dev libopenexr-dev libimath-dev libopenimageio-dev openimageio-tools libglm-dev
  libassimp-dev
  libtbb-dev nlohmann-json3-dev libcli11-dev libfmt-dev libgtest-dev libgmock-dev
  libbenchmark-dev ccache python3 python3-numpy
  python3-dev pybind11-dev python3-pybind11 python3-pytest)
# The report tests load the HTML report in a real headless browser.
[ "$mode" = test ] && packages+=(chromium)
# The mesh loader's sweep reads every glTF 2.0 and OBJ sample of assimp's test models.
[ "$mode" = test ] && packages+=(assimp-testmodels)
# The sweep tests run shards with GNU parallel and on a real single-node Slurm cluster.
[ "$mode" = test ] && packages+=(parallel slurm-wlm munge)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  as_root=(env DEBIAN_FRONTEND=noninteractive)
  [ "$(id -u)" -ne 0 ] && as_root=(sudo env DEBIAN_FRONTEND=noninteractive)
  "${as_root[@]}" apt-get update -q
  "${as_root[@]}" apt-get install -y -q "${missing[@]}"
fi

jobs=$(nproc)
# ccache (CMakeLists.txt uses it when installed) with paths relative to the checkout, so that a
# second clone of the same sources reuses the first one's objects.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"

case "$mode" in
  run)
    ./build/release/validate/warpcheck paper --out reports/paper
    echo "setup: report written to $(pwd)/reports/paper" ;;
  test)
    ctest --preset release -j "$jobs" ;;
esac
