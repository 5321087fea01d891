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
for arg in "$@"; do case "$arg" in -DVSERVO_TESTS=*) tests_set=() ;; esac; done
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "${tests_set[@]}" "$@" >/dev/null
targets=()
for t in ${VSERVO_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build_dir" -j "$jobs" "${targets[@]}"
