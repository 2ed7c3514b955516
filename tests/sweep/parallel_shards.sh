#!/usr/bin/env bash
# GNU parallel runs 4 shards into one directory, `warpcheck report` merges them: sweep.csv equals
# the unsharded run's byte for byte outside the timing columns (docs/sweeps.md).
# Usage: parallel_shards.sh WARPCHECK_EXE DATA_DIR
source "$(dirname "$0")/sweep_test_lib.sh"
trap cleanup_scratch EXIT
command -v parallel >/dev/null || fail "GNU parallel is not installed (setup.sh installs it)"

"$EXE" sweep "$SWEEP" --out "$SCRATCH/whole" >/dev/null
# Shards finish in any order; --halt makes a failed shard fail the test.
parallel --will-cite --halt now,fail=1 "$EXE" --threads 1 sweep "$SWEEP" --out "$SCRATCH/sharded" \
  --shard {}/4 ::: 4 3 2 1 >/dev/null
"$EXE" report "$SCRATCH/sharded" >/dev/null
[ -f "$SCRATCH/sharded/report/sweep.html" ] || fail "no sweep report"
rows=$(($(wc -l <"$SCRATCH/sharded/sweep.csv") - 1))
[ "$rows" = 9 ] || fail "sweep.csv has $rows rows, expected 9"
same_results "$SCRATCH/whole/sweep.csv" "$SCRATCH/sharded/sweep.csv"
echo "parallel: 4 shards + merge == unsharded ($rows jobs)"
