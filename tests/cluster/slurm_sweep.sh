#!/usr/bin/env bash
# tests/cluster/slurm_sweep.sh VSERVO - the Slurm recipe of docs/robustness.md, for real, on a
# one-node cluster started on this machine for the test and shut down after it.
#
# As root (the daemons are started as root). Needs Debian's slurm-wlm and munge
# (scripts/install-deps.sh). It
#   1. writes a munge key, starts munged on its own socket, writes a slurm.conf for this host
#      (one node, every core, one partition; ports 16817/16818 unless VSERVO_SLURM_PORT=P is
#      given, then P and P+1), starts slurmctld and slurmd, waits for the node to be idle;
#   2. for each sweep of tests/cluster/common.sh: runs it once on this machine (--threads 2),
#      then submits it as a job array (`sbatch --array=1-4`, one shard per task, --shard
#      $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT) and the merge as a job depending on it
#      (`--dependency=afterok:<array job>`), waits for the merge, and checks that the merged
#      folder equals the single-machine one bit for bit (common.sh: same_sweep);
#   3. shuts the cluster down (scontrol shutdown, then the pid files, munged last) on any exit,
#      and checks that none of its daemons is left.
# Everything lives in one temporary folder (removed at the end unless VSERVO_SLURM_KEEP=1), no
# system file is touched (no /etc/slurm, /etc/munge or systemd unit). Exit 0 when every sweep is
# reproduced, 1 when one is not (or a job failed), 2 when something is missing.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
src="$(cd "$here/../.." && pwd)"
# shellcheck source=common.sh
. "$here/common.sh"
[ $# -ge 1 ] || { echo "usage: $0 VSERVO" >&2; exit 2; }
vservo="$(realpath "$1")"
[ -x "$vservo" ] || { echo "slurm_sweep: '$1' is not an executable" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "slurm_sweep: run as root (it starts munged, slurmctld and slurmd)" >&2; exit 2; }
for t in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$t" >/dev/null || { echo "slurm_sweep: '$t' not found: install slurm-wlm and munge (scripts/install-deps.sh)" >&2; exit 2; }
done
port="${VSERVO_SLURM_PORT:-16817}"
work="$(mktemp -d /tmp/vservo-slurm.XXXXXX)"
chmod 755 "$work"
host="$(hostname -s)"
export SLURM_CONF="$work/slurm.conf"
log() { echo "slurm_sweep: $*"; }

pid_of() { [ -s "$1" ] && cat "$1" 2>/dev/null || true; }
stop_cluster() {
  local rc=$? p f
  set +e
  if [ -n "$(pid_of "$work/slurmctld.pid")" ]; then scontrol shutdown >/dev/null 2>&1; fi
  for f in slurmd slurmctld munged; do
    p="$(pid_of "$work/$f.pid")"
    [ -n "$p" ] || continue
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; [ "$f" = munged ] && kill "$p" 2>/dev/null; sleep 0.1; done
    if kill -0 "$p" 2>/dev/null; then kill "$p" 2>/dev/null; sleep 0.5; kill -9 "$p" 2>/dev/null; fi
    if kill -0 "$p" 2>/dev/null; then echo "slurm_sweep: $f (pid $p) is still running" >&2; rc=1; fi
  done
  if [ "$rc" != 0 ] && [ -d "$work" ]; then
    for f in "$work"/*.log; do [ -f "$f" ] && { echo "--- $f (last lines)" >&2; tail -n 15 "$f" >&2; }; done
  fi
  if [ "${VSERVO_SLURM_KEEP:-0}" = 1 ]; then log "kept $work"; else rm -rf "$work"; fi
  exit "$rc"
}
trap stop_cluster EXIT
trap 'exit 130' INT TERM

# --- munge: its own key, socket, pid and log (munged refuses keys readable by others).
mkdir -p "$work/munge"
chmod 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
munged --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munged.pid" --log-file="$work/munged.log" --seed-file="$work/munge/munge.seed" --force
for _ in $(seq 50); do [ -S "$work/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$work/munge/munge.socket" ] || { echo "slurm_sweep: munged did not start" >&2; exit 1; }

# --- slurm.conf: one node (this host, every core), no accounting, no cgroups.
mkdir -p "$work/state" "$work/spool" "$work/out"
cpus="$(nproc)"
mem_mb="$(awk '/MemTotal/ { print int($2 / 1024 / 2) }' /proc/meminfo)"
cat > "$SLURM_CONF" <<CONF
ClusterName=vservo-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/munge.socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
MpiDefault=none
ReturnToService=2
MailProg=/bin/true
PlugStackConfig=$work/plugstack.conf
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
: > "$work/plugstack.conf"
slurmctld -f "$SLURM_CONF" -i
slurmd -f "$SLURM_CONF" -N "$host"
for _ in $(seq 150); do
  state="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || { echo "slurm_sweep: node '$host' is '$state', not idle" >&2; exit 1; }
log "one-node cluster up: $host, $cpus CPUs, $(sinfo -V)"

# wait_job ID TIMEOUT_S: until the job (all its array tasks) left the queue; prints its state.
wait_job() {
  local id="$1" t=0
  while squeue -h -j "$id" 2>/dev/null | grep -q .; do
    sleep 0.5; t=$((t + 1))
    [ "$t" -lt $(($2 * 2)) ] || { echo "TIMEOUT"; return; }
  done
  scontrol show job "$id" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | tr '\n' ' '
}

status=0
cd "$src"
for s in $SWEEPS; do
  args="$(sweep_args "$s")"
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$vservo" sweep $args --threads 2 --out "$work/$s.single" > /dev/null
  t1=$(date +%s.%N)
  # The documented recipe (docs/robustness.md), with this sweep's arguments and folders.
  cat > "$work/$s.sbatch" <<JOB
#!/bin/bash
#SBATCH --array=1-4
#SBATCH --cpus-per-task=1
#SBATCH --job-name=vservo-$s
#SBATCH --output=$work/out/$s-%A_%a.out
cd "$src"
exec "$vservo" sweep $args --threads "\$SLURM_CPUS_PER_TASK" \\
    --shard "\$SLURM_ARRAY_TASK_ID/\$SLURM_ARRAY_TASK_COUNT" --out "$work/$s/shard_\$SLURM_ARRAY_TASK_ID"
JOB
  mkdir -p "$work/$s"
  jid="$(sbatch --parsable "$work/$s.sbatch")"
  mid="$(sbatch --parsable --dependency="afterok:$jid" --job-name="vservo-$s-merge" \
    --output="$work/out/$s-merge.out" --wrap "\"$vservo\" merge \"$work/$s\"/shard_* --out \"$work/$s.merged\"")"
  array_state="$(wait_job "$jid" 600)"
  merge_state="$(wait_job "$mid" 120)"
  t2=$(date +%s.%N)
  awk -v s="$s" -v a="$t0" -v b="$t1" -v c="$t2" -v j="$jid" -v m="$mid" -v as="$array_state" -v ms="$merge_state" \
    'BEGIN { printf "%s: single machine %.1f s; Slurm array %s (4 tasks: %s) + merge %s (%s) %.1f s\n", s, b - a, j, as, m, ms, c - b }'
  if [ "$array_state" != "COMPLETED " ] || [ "$merge_state" != "COMPLETED " ]; then
    echo "slurm_sweep: $s: the array ($array_state) or the merge ($merge_state) did not complete" >&2
    cat "$work/out/$s"-*.out >&2 2>/dev/null || true
    status=1
    continue
  fi
  same_sweep "$work/$s.single" "$work/$s.merged" || status=1
  same_sweep_detects "$work/$s.merged" || status=1
done
exit "$status"
