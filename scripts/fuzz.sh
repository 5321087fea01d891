#!/usr/bin/env bash
# Fuzzes the scenario parser (tests/fuzz/fuzz_scenario.cpp) with libFuzzer under ASan + UBSan.
#   scripts/fuzz.sh                 60 s (CI runs VSERVO_FUZZ_SEED=1 scripts/fuzz.sh 30 on each target)
#   scripts/fuzz.sh 3600            an hour; or VSERVO_FUZZ_SECONDS=3600 scripts/fuzz.sh
#   scripts/fuzz.sh 0               until stopped (Ctrl-C) or a crash
# VSERVO_FUZZ_TARGET=tracking fuzzes the tracking-file parser (tests/fuzz/fuzz_tracking.cpp; seeds
# tests/data/bad_tracking/ and examples/tracking/) instead of the scenario parser.
# VSERVO_FUZZ_SEED=N fixes libFuzzer's random seed (CI sets 1, so that its minute explores the same
# inputs for the same build); unset, every run explores differently.
# Builds the sanitizer build (scripts/test-sanitizers.sh's, without running its tests) when the
# fuzz target is missing. Seeds: scenarios/*.yaml and tests/data/bad_scenarios/*.yaml; the
# growing corpus is kept in $VSERVO_SAN_BUILD_DIR/fuzz-corpus (reused by the next run). A crash,
# hang (-timeout), memory blow-up (-rss_limit_mb, -malloc_limit_mb) or sanitizer report stops
# the run with status 1 and leaves the input in $VSERVO_SAN_BUILD_DIR/fuzz-artifacts/: fix the
# bug, then copy the input to tests/fuzz/regressions/ (replayed by CTest fuzz_regressions).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
seconds="${1:-${VSERVO_FUZZ_SECONDS:-60}}"
build_dir="${VSERVO_SAN_BUILD_DIR:-build-san}"
jobs="${VSERVO_JOBS:-$(nproc)}"
target="${VSERVO_FUZZ_TARGET:-scenario}"
case "$target" in
  scenario) binary=fuzz_scenario; seeds=(scenarios tests/data/bad_scenarios tests/fuzz/regressions); dict=tests/fuzz/scenario.dict ;;
  tracking) binary=fuzz_tracking; seeds=(examples/tracking tests/data/bad_tracking); dict=tests/fuzz/tracking.dict ;;
  *) echo "fuzz.sh: VSERVO_FUZZ_TARGET must be scenario or tracking, not '$target'" >&2; exit 2 ;;
esac
if [ ! -x "$build_dir/tests/fuzz/$binary" ]; then
  "$root/scripts/install-deps.sh"
  "$root/scripts/configure-sanitizers.sh" "$build_dir"
fi
cmake --build "$build_dir" -j "$jobs" --target "$binary"
suffix=""
if [ "$target" != scenario ]; then suffix="-$target"; fi
corpus="$build_dir/fuzz-corpus$suffix"
artifacts="$build_dir/fuzz-artifacts$suffix"
mkdir -p "$corpus" "$artifacts"
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$root/tests/sanitizers/ubsan.supp"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
echo "fuzz ($target): $seconds s (0 = unbounded) on $jobs worker(s); corpus $corpus, crashes in $artifacts/"
seed=()
if [ -n "${VSERVO_FUZZ_SEED:-}" ]; then seed=(-seed="$VSERVO_FUZZ_SEED"); fi
set +e
"$build_dir/tests/fuzz/$binary" "$corpus" "${seeds[@]}" "${seed[@]}" \
  -dict="$dict" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -malloc_limit_mb=1024 -max_len=16384 -print_final_stats=1 -artifact_prefix="$artifacts/" \
  2>&1 | tail -n 40
rc=${PIPESTATUS[0]}
set -e
if [ "$rc" -ne 0 ]; then
  echo "fuzz: FAILED (status $rc): the input is in $artifacts/ (reproduce: $build_dir/tests/fuzz/$binary FILE)" >&2
  exit 1
fi
echo "fuzz: no crash, hang or sanitizer report in $seconds s"
