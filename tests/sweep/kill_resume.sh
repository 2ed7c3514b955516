#!/usr/bin/env bash
# kill -9 of a sweep in the middle of a job, then --resume: the results equal an uninterrupted
# run's, and no file under a final name was ever truncated (docs/design.md §8, docs/sweeps.md).
# Usage: kill_resume.sh WARPCHECK_EXE DATA_DIR
source "$(dirname "$0")/sweep_test_lib.sh"
trap cleanup_scratch EXIT
SWEEP=$DATA/kill_sweep.json
out=$SCRATCH/killed

# Every file under a final name is whole: each job directory is complete (summary.json parses,
# frames.csv has its 8 rows), and nothing else is there but hidden staging directories.
check_no_truncation() {
  python3 - "$1" <<'PY' || fail "a file under a final name is truncated or a job is partial"
import csv, json, os, sys
out = sys.argv[1]
json.load(open(os.path.join(out, "sweep.json")))
for name in os.listdir(os.path.join(out, "jobs")):
    if name.startswith(".wc-"):
        continue  # a staging directory: not a final name
    job = os.path.join(out, "jobs", name)
    summary = json.load(open(os.path.join(job, "summary.json")))
    assert summary["id"] == name and summary["status"] == "ok", (name, summary)
    rows = list(csv.reader(open(os.path.join(job, "frames.csv"), newline="")))
    assert len(rows) == 9, (name, len(rows))
    json.load(open(os.path.join(job, "job.json")))
    for f in os.listdir(job):
        assert not f.startswith(".wc-"), (name, f)
PY
}

"$EXE" sweep "$SWEEP" --out "$SCRATCH/uninterrupted" >/dev/null

"$EXE" --threads 1 sweep "$SWEEP" --out "$out" >/dev/null 2>&1 &
pid=$!
# Wait until at least two jobs are complete and another is being written, then kill -9.
killed=0
for _ in $(seq 1 3000); do
  done_jobs=$(find "$out/jobs" -mindepth 2 -maxdepth 2 -name summary.json 2>/dev/null | wc -l || true)
  staging=$(find "$out/jobs" -mindepth 1 -maxdepth 1 -name '.wc-stage-*' 2>/dev/null | wc -l || true)
  if [ "$done_jobs" -ge 2 ] && [ "$staging" -ge 1 ]; then
    kill -9 "$pid"
    killed=1
    break
  fi
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.01
done
wait "$pid" 2>/dev/null || true
[ "$killed" = 1 ] || fail "the sweep finished before it could be killed in the middle of a job"
[ ! -e "$out/sweep.csv" ] || fail "a killed sweep wrote sweep.csv"
complete=$(find "$out/jobs" -mindepth 2 -maxdepth 2 -name summary.json | wc -l)
[ "$complete" -lt 12 ] || fail "every job was complete when killed"
check_no_truncation "$out"
"$EXE" report "$out" >/dev/null 2>&1 && fail "report merged an incomplete sweep"

resumed=$("$EXE" sweep "$SWEEP" --out "$out" --resume)
echo "$resumed" | grep -q "skipped $complete complete" || fail "resume did not skip the $complete complete jobs: $resumed"
check_no_truncation "$out"
[ -z "$(find "$out/jobs" -mindepth 1 -maxdepth 1 -name '.wc-*')" ] || fail "a staging directory was left after resume"
same_results "$SCRATCH/uninterrupted/sweep.csv" "$out/sweep.csv"
echo "kill -9 after $complete of 12 jobs, then --resume == uninterrupted"
