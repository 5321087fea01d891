#!/usr/bin/env bash
# tests/cluster/parallel_sweep.sh VSERVO [JOBS] - the GNU parallel recipe of docs/robustness.md,
# for real: each sweep of tests/cluster/common.sh run once on one machine (vservo sweep --threads
# JOBS), then as 4 shards (--shard K/4, --threads 1) launched by GNU parallel (Debian `parallel`,
# JOBS at a time, default 2), merged with vservo merge, and compared bit for bit with the single
# run (common.sh: same_sweep). Exit 0 when every sweep is reproduced, 1 otherwise, 2 when
# something is missing. Also a CTest test (cluster_parallel_sweep), docs/robustness.md.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
src="$(cd "$here/../.." && pwd)"
# shellcheck source=common.sh
. "$here/common.sh"
[ $# -ge 1 ] || { echo "usage: $0 VSERVO [JOBS]" >&2; exit 2; }
vservo="$(realpath "$1")"
jobs="${2:-2}"
[ -x "$vservo" ] || { echo "parallel_sweep: '$1' is not an executable" >&2; exit 2; }
command -v parallel >/dev/null || { echo "parallel_sweep: GNU parallel is not installed (scripts/install-deps.sh)" >&2; exit 2; }
work="$(mktemp -d "${TMPDIR:-/tmp}/vservo-parallel.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$src"
status=0
for s in $SWEEPS; do
  read -r -a args <<< "$(sweep_args "$s")"
  t0=$(date +%s.%N)
  "$vservo" sweep "${args[@]}" --threads "$jobs" --out "$work/$s/single" > /dev/null
  t1=$(date +%s.%N)
  # -q: each argument stays one word; --halt: a failed shard fails the whole run at once.
  parallel --will-cite -q -j "$jobs" --halt now,fail=1 \
    "$vservo" sweep "${args[@]}" --threads 1 --shard '{}/4' --out "$work/$s/shard_{}" ::: 1 2 3 4 > /dev/null
  "$vservo" merge "$work/$s"/shard_* --out "$work/$s/merged" > /dev/null
  t2=$(date +%s.%N)
  awk -v s="$s" -v j="$jobs" -v a="$t0" -v b="$t1" -v c="$t2" \
    'BEGIN { printf "%s: single machine %.1f s, GNU parallel (4 shards, -j %s) + merge %.1f s\n", s, b - a, j, c - b }'
  same_sweep "$work/$s/single" "$work/$s/merged" || status=1
  same_sweep_detects "$work/$s/merged" || status=1
done
exit "$status"
