#!/usr/bin/env bash
# Installs what is missing, then configures and builds vservo in build/ (Release).
#   scripts/build.sh [extra cmake -D options]
# Environment: VSERVO_BUILD_DIR (default build), VSERVO_JOBS (default: number of cores).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
"$root/scripts/install-deps.sh"
build_dir="${VSERVO_BUILD_DIR:-build}"
jobs="${VSERVO_JOBS:-$(nproc)}"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build_dir/Makefile" ]; then generator=(-G Ninja); fi
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs"
