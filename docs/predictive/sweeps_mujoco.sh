#!/bin/bash
# The MuJoCo-plant sweeps of docs/predictive.md ("On the MuJoCo plant: sweeps"), from the
# repository's root:
#   docs/predictive/sweeps_mujoco.sh OUT_DIR      then tools/predictive_tables.py sweeps OUT_DIR/*/
#                                                 and tools/predictive_tables.py runs OUT_DIR/bw*/*
# Start poses and pixel noise on Test 1 for the three methods (10 runs each, seed 1), and the
# arm's dynamics: the servo bandwidth of every joint (simulation.mujoco.servo_bandwidth_hz,
# 25 Hz in the shipped files) lowered to 10, 5 and 2 Hz, one run per method and bandwidth (the
# runs are deterministic).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
V=${VSERVO:-$root/build/app/vservo}
S=$root/scenarios
P=$root/docs/predictive
O=${1:?usage: sweeps_mujoco.sh OUT_DIR}
mkdir -p "$O"
run() { name=$1; shift; $V sweep "$@" --runs 10 --seed 1 --threads 2 --out $O/$name --overwrite --quiet --no-progress; echo "$name exit $?"; }
methods=("pred $P/predictive_test1_mujoco.yaml" "plan $S/planning_test1_mujoco.yaml" "ibvs $S/arm_ibvs_test1_mujoco.yaml")
for m in "${methods[@]}"; do set -- $m; run mj_start_$1 $2 --start-mm 20 --start-deg 10; done
for m in "${methods[@]}"; do set -- $m; run mj_noise_$1 $2 --grid pixel_noise_px=1; done
# servo bandwidth: variants of the three Test 1 files
for bw in 10 5 2; do
  mkdir -p "$O/bw$bw"
  for m in "${methods[@]}"; do
    set -- $m
    f="$O/bw$bw/$1.yaml"
    # the files have `plant: mujoco` and no mujoco block: add one with the bandwidth
    sed "s/^  plant: mujoco.*/  plant: mujoco\n  mujoco:\n    servo_bandwidth_hz: $bw/" "$2" > "$f"
    $V run "$f" --out "$O/bw$bw/$1" --overwrite --quiet; echo "bw$bw $1 exit $?"
  done
done
