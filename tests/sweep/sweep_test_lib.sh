# Shared by the sweep shell tests (tests/sweep/*.sh): strict mode, a scratch directory removed
# on success, and sweep.csv without its timing columns.
set -euo pipefail
EXE=$(realpath "$1")
DATA=$(realpath "$2")
SWEEP=$DATA/tiny_sweep.json
SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/warpcheck_sweep_sh.XXXXXX")
cleanup_scratch() { [ "${KEEP_SCRATCH:-0}" = 1 ] || rm -rf "$SCRATCH"; }
fail() {
  echo "FAIL: $*" >&2
  KEEP_SCRATCH=1
  echo "scratch kept in $SCRATCH" >&2
  exit 1
}
# The last 3 columns of sweep.csv (gain_measured, gain_measured_vs_incremental_di, job_wall_s)
# are timings; everything else must match byte for byte.
without_timing() {
  python3 -c 'import csv, sys
for row in csv.reader(open(sys.argv[1], newline="")):
    print(",".join(row[:-3]))' "$1"
}
same_results() {
  diff <(without_timing "$1") <(without_timing "$2") >/dev/null ||
    fail "$1 and $2 differ outside the timing columns: $(diff <(without_timing "$1") <(without_timing "$2") | head -5)"
}
