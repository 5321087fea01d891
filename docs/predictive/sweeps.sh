#!/bin/bash
# The sweeps of docs/predictive.md (10 runs per point, seed 1), from the repository's root:
#   docs/predictive/sweeps.sh OUT_DIR      then tools/predictive_tables.py sweeps OUT_DIR/*
# (about 40 min of CPU; the predictive runs' IPOPT solves are serialised within one process.)
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
V=${VSERVO:-$root/build/app/vservo}
S=$root/scenarios
P=$root/docs/predictive
O=${1:?usage: sweeps.sh OUT_DIR}
run() { name=$1; shift; $V sweep "$@" --runs 10 --seed 1 --threads 2 --out $O/$name --overwrite --quiet --no-progress; echo "$name exit $?"; }
# pixel noise, Test 1
for m in "pred $P/predictive_test1_estimated.yaml" "plan $S/planning_test1.yaml" "ibvs $S/arm_ibvs_test1.yaml"; do set -- $m; run noise_$1 $2 --grid pixel_noise_px=0,1,2; done
# hand-eye, Test 1
for m in "pred $P/predictive_test1_estimated.yaml" "plan $S/planning_test1.yaml" "ibvs $S/arm_ibvs_test1.yaml"; do set -- $m; run handeye_$1 $2 --grid hand_eye_mm=5,10 --grid hand_eye_deg=2,5; done
# intrinsics, Test 4
for m in "pred $P/predictive_test4_estimated.yaml" "plan $S/planning_test4.yaml" "ibvs $S/arm_ibvs_test4.yaml"; do set -- $m; run intr_$1 $2 --grid intrinsics_pct=5,10; done
# start poses, Test 1 (and Test 2, whose start is 4 px from the border: most starts are invalid)
for m in "pred $P/predictive_test1_estimated.yaml" "plan $S/planning_test1.yaml" "ibvs $S/arm_ibvs_test1.yaml"; do set -- $m; run start1_$1 $2 --start-mm 20 --start-deg 10; done
for m in "pred $P/predictive_test2_estimated.yaml" "plan $S/planning_test2.yaml" "ibvs $S/arm_ibvs_test2.yaml"; do set -- $m; run start_$1 $2 --start-mm 20 --start-deg 10; done
