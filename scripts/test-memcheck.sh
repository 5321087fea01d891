#!/usr/bin/env bash
# Valgrind memcheck on the Release build's unit tests of the numerical, vision and loop code:
# the binaries users get, checked for invalid reads and writes, uses of uninitialised values,
# mismatched or double frees, and definite leaks, with no second build. What CI runs after the
# README's test command (.ci/run); the whole suite under ASan + UBSan is
# scripts/test-sanitizers.sh (a second, instrumented build: 35 min on 2 cores, too long for CI's
# budget; docs/robustness.md).
#   scripts/test-memcheck.sh            after scripts/test.sh (uses build/)
# Environment: VSERVO_BUILD_DIR (default build), VSERVO_JOBS (default: number of cores).
# Wall-clock tests are left out (ServoLoopWallClock: valgrind runs threads one at a time and
# 20-50 times slower, so their timing bounds cannot hold); the command line's own memory is
# checked by the sanitizer suite, not here (child processes are not traced).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build_dir="${VSERVO_BUILD_DIR:-build}"
jobs="${VSERVO_JOBS:-$(nproc)}"
command -v valgrind >/dev/null || { echo "test-memcheck: valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
# executable  gtest filter (the longest first; a few slow tests of whole scenarios or many files
# are left out: under valgrind they cost minutes, and the sanitizer suite runs them)
tests=(
  "test_planning -Planner.TaskWhoseOnlySolutionViolatesARollLimitIsNotReached:Planner.GaussNewtonAndLimitedMemoryHessiansGiveTheSamePlan:Planner.SameInputGivesTheSamePlan"
  "test_arm -ArmScenario.*:ArmMeasurement.*"
  "test_distortion -LensDistortion.RodEdgesThroughAStrongLensWithinATenthOfADegree"
  "test_real_trackers -RealDots.EveryFifthAndTenthFrameOfTheMovingTargetGivesTheEveryFrameCentroids"
  "test_calibration -Calibration.RefusesBadImagesByName:Calibration.OpenCvsChessboardViewsGiveTheShippedIntrinsics"
  "test_i4r *"
  "test_mujoco_arm *"
  "test_image_sources *"
  "test_control *"
  "test_servo_loop -ServoLoopWallClock.*"
  "test_geometry *"
  "test_api_boundary *"
  "test_features *"
)
[ -f "$build_dir/tests/test_fast_numerics" ] && tests+=("test_fast_numerics *")
log_dir="$build_dir/memcheck"
rm -rf "$log_dir" && mkdir -p "$log_dir"
for t in "${tests[@]}"; do
  exe="${t%% *}"
  [ -x "$build_dir/tests/$exe" ] || { echo "test-memcheck: $build_dir/tests/$exe is missing: run scripts/test.sh first" >&2; exit 2; }
done
run_one() {
  local exe="$1" filter="$2" log="$log_dir/$1.log" start end rc=0
  start=$(date +%s)
  valgrind --tool=memcheck --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
    --show-leak-kinds=definite --track-origins=yes --num-callers=30 \
    --suppressions="$root/tests/sanitizers/valgrind.supp" \
    "$build_dir/tests/$exe" --gtest_filter="$filter" --gtest_brief=1 >"$log" 2>&1 || rc=$?
  end=$(date +%s)
  if [ "$rc" -eq 0 ]; then
    echo "memcheck: $exe passed ($((end - start)) s)"
  else
    echo "memcheck: $exe FAILED (exit $rc after $((end - start)) s; valgrind's report and the test output: $log)"
    grep -E '^==[0-9]+== (Invalid|Conditional|Use of|Mismatched|[0-9,]+ .*bytes in)|FAILED' "$log" | head -8 || true
    return 1
  fi
}
failed=0
running=0
for t in "${tests[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
  run_one ${t%% *} "${t#* }" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
if [ "$failed" -ne 0 ]; then
  echo "test-memcheck: memory errors or failed tests (logs in $log_dir)" >&2
  exit 1
fi
echo "test-memcheck: ${#tests[@]} test programs clean under valgrind memcheck (logs in $log_dir)"
