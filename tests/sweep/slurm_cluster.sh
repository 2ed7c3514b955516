#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine (docs/sweeps.md): munged, slurmctld and slurmd
# from a slurm.conf generated in a temporary directory (localhost, free loopback ports,
# proctrack/linuxproc, task/none, every state and key file in the temporary directory); the tiny
# sweep submitted as `sbatch --array=1-4` with the shipped array script; wait; merge; compare
# with the unsharded run. Only the daemons this script started are stopped, by their pid.
# Needs root (slurmd runs jobs as their users) and slurm-wlm + munge (setup.sh test installs them).
# Usage: slurm_cluster.sh WARPCHECK_EXE DATA_DIR ARRAY_SCRIPT
source "$(dirname "$0")/sweep_test_lib.sh"
ARRAY_SCRIPT=$(realpath "$3")
for tool in munged slurmctld slurmd sbatch squeue; do
  command -v "$tool" >/dev/null || fail "$tool is not installed (setup.sh test installs slurm-wlm and munge)"
done
[ "$(id -u)" = 0 ] || { echo "SKIP: the Slurm test needs root"; exit 77; }

pids=()
stop_daemons() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
    kill -9 "$pid" 2>/dev/null || true
  done
  cleanup_scratch
}
trap stop_daemons EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
wait_for() {  # wait_for SECONDS WHAT COMMAND...
  local seconds=$1 what=$2
  shift 2
  for _ in $(seq 1 $((seconds * 10))); do "$@" >/dev/null 2>&1 && return 0; sleep 0.1; done
  fail "timed out waiting for $what"
}

c=$SCRATCH/cluster
mkdir -p "$c/state" "$c/spool" "$c/munge"
chmod 700 "$c/munge"
# A fresh random key for this cluster only (munge reads it; nothing under /etc is touched).
head -c 1024 /dev/urandom >"$c/munge/munge.key"
chmod 400 "$c/munge/munge.key"
munged --force --foreground --socket="$c/munge/munge.sock" --key-file="$c/munge/munge.key" \
  --pid-file="$c/munge/munged.pid" --log-file="$c/munge/munged.log" \
  --seed-file="$c/munge/munged.seed" 2>"$c/munge/munged.err" &
pids+=($!)
wait_for 10 munged test -S "$c/munge/munge.sock"

ctld_port=$(free_port)
slurmd_port=$(free_port)
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$(free_port)
hw=$(slurmd -C | head -1 | sed 's/^NodeName=[^ ]* //; s/ RealMemory=[0-9]*//')
cat >"$c/slurm.conf" <<CONF
ClusterName=warpchecktest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$c/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$c/state
SlurmdSpoolDir=$c/spool
SlurmctldPidFile=$c/slurmctld.pid
SlurmdPidFile=$c/slurmd.pid
SlurmctldLogFile=$c/slurmctld.log
SlurmdLogFile=$c/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=30
NodeName=localhost NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$c/slurm.conf
slurmctld -D -i -f "$c/slurm.conf" >"$c/slurmctld.out" 2>&1 &
pids+=($!)
wait_for 30 slurmctld scontrol ping
slurmd -D -f "$c/slurm.conf" -N localhost >"$c/slurmd.out" 2>&1 &
pids+=($!)
wait_for 30 "the node to be idle" bash -c 'sinfo -h -n localhost -o %t | grep -q idle'

"$EXE" sweep "$SWEEP" --out "$SCRATCH/whole" >/dev/null
out=$SCRATCH/slurm
# --wait: sbatch returns when every task of the array has ended, with a non-zero exit if one failed.
WARPCHECK=$EXE timeout 300 sbatch --wait --array=1-4 --cpus-per-task=1 \
  --output="$c/task-%A_%a.out" --chdir="$SCRATCH" \
  "$ARRAY_SCRIPT" "$SWEEP" "$out" >"$c/sbatch.out" 2>&1 ||
  fail "the array failed: $(cat "$c/sbatch.out" "$c"/task-*.out 2>/dev/null | tail -20)"
tasks=$(grep -l "ran [0-9]* jobs" "$c"/task-*.out | wc -l)
[ "$tasks" = 4 ] || fail "$tasks of 4 array tasks reported their shard"
grep -h "^shard" "$c"/task-*.out | sort
"$EXE" report "$out" >/dev/null
same_results "$SCRATCH/whole/sweep.csv" "$out/sweep.csv"
echo "slurm: sbatch --array=1-4 + merge == unsharded"
