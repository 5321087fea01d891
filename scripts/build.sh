#!/usr/bin/env bash
# Installs what is missing, then configures and builds vservo in build/ (Release).
#   scripts/build.sh [extra cmake -D options]
# Environment: VSERVO_BUILD_DIR (default build), VSERVO_JOBS (default: number of cores),
# VSERVO_BUILD_TARGETS (default: everything; e.g. "vservo_cli vservo_report_bundle", what
# scripts/run-all.sh needs).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
"$root/scripts/install-deps.sh"
build_dir="${VSERVO_BUILD_DIR:-build}"
jobs="${VSERVO_JOBS:-$(nproc)}"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build_dir/Makefile" ]; then generator=(-G Ninja); fi
# Every test unless the caller chooses (scripts/test.sh: -DVSERVO_TESTS=release), so that a
# build after scripts/test.sh does not keep its smaller test set from the cache.
tests_set=(-DVSERVO_TESTS=all)
# A unity build (CMake compiles the sources of each target in batches of 6): about a quarter less
# compile time from scratch on 2 cores (docs/robustness.md, "What CI runs"). A developer who
# rebuilds after each edit passes -DCMAKE_UNITY_BUILD=OFF (one file recompiled, not its batch).
unity=(-DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=6)
for arg in "$@"; do
  case "$arg" in
    -DVSERVO_TESTS=*) tests_set=() ;;
    -DCMAKE_UNITY_BUILD=*) unity=() ;;
  esac
done
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "${tests_set[@]}" "${unity[@]}" "$@" >/dev/null
targets=()
for t in ${VSERVO_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build_dir" -j "$jobs" "${targets[@]}"
