#!/usr/bin/env bash
# A warpcheck sweep as a Slurm job array: one shard per array task (docs/sweeps.md).
#
#   sbatch --array=1-N scripts/warpcheck-sweep-array.sbatch SWEEP.json DIR [warpcheck sweep options]
#   # when every task is done (or from a job with --dependency=afterok:<array job id>):
#   warpcheck report DIR
#
# Task i of the array runs shard i/N: `warpcheck sweep` reads SLURM_ARRAY_TASK_ID, _MIN and
# _COUNT itself (i = ID - MIN + 1 of N = COUNT), so the array must be contiguous. --resume makes a
# requeued or re-submitted task skip the jobs it already completed and re-run only the job it
# was killed in (a job is complete once DIR/jobs/<id>/summary.json exists). The task that
# completes the last job of the sweep also writes DIR/sweep.csv and DIR/report/sweep.html.
# WARPCHECK names the executable (default: warpcheck on PATH). DIR must be on a file system every
# node sees.
#SBATCH --job-name=warpcheck-sweep
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --cpus-per-task=2
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=1-N $0 SWEEP.json DIR [warpcheck sweep options]" >&2
  exit 2
fi
sweep=$1 out=$2
shift 2
threads=${SLURM_CPUS_PER_TASK:-0}
exec "${WARPCHECK:-warpcheck}" --threads "$threads" sweep "$sweep" --out "$out" --resume "$@"
