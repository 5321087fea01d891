#!/usr/bin/env bash
# Builds vservo and runs its benchmarks (docs/performance.md). With ViSP installed
# (scripts/install-deps.sh --visp, or pass --visp here) bench_control also times ViSP's vpServo
# on the same task in the same run and prints the ratios.
#   scripts/bench.sh [--visp] [--quick]
# Results (JSON, one file per program) go to results/bench/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
reps=5
for arg in "$@"; do
  case "$arg" in
    --visp) "$root/scripts/install-deps.sh" --visp ;;
    --quick) reps=1 ;;
    *) echo "bench.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done
"$root/scripts/build.sh" -DVSERVO_BUILD_BENCH=ON
build_dir="${VSERVO_BUILD_DIR:-build}"
out="$root/results/bench"
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"
for b in bench_control bench_planning bench_vision bench_sweep; do
  [ -x "$build_dir/bench/$b" ] || continue
  echo "== $b"
  "$build_dir/bench/$b" --benchmark_repetitions="$reps" --benchmark_report_aggregates_only=true \
    --benchmark_out="$out/$b.json" --benchmark_out_format=json
done
echo "bench: results in $out/"
