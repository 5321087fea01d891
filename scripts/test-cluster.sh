#!/usr/bin/env bash
# The sweep recipes of docs/robustness.md on real cluster engines, against the single-machine sweep:
#   scripts/test-cluster.sh [VSERVO]     (as root; default VSERVO: build/app/vservo)
# GNU parallel (tests/cluster/parallel_sweep.sh, also in CTest as cluster_parallel_sweep) and a
# one-node Slurm cluster started and stopped by tests/cluster/slurm_sweep.sh (not in CI: it
# starts munged, slurmctld and slurmd as root). Installs GNU parallel, Slurm and munge if missing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
vservo="${1:-$root/${VSERVO_BUILD_DIR:-build}/app/vservo}"
[ -x "$vservo" ] || { echo "test-cluster: no '$vservo': build first (scripts/build.sh)" >&2; exit 2; }
echo "== GNU parallel"
bash "$root/tests/cluster/parallel_sweep.sh" "$vservo" 2
echo "== Slurm (one-node cluster on this machine)"
bash "$root/tests/cluster/slurm_sweep.sh" "$vservo"
echo "test-cluster: both engines reproduced the single-machine sweeps bit for bit"
