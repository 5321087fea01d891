#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs every test through CTest.
#   scripts/test.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
"$root/scripts/build.sh"
build_dir="${VSERVO_BUILD_DIR:-build}"
ctest --test-dir "$build_dir" --output-on-failure -j "${VSERVO_JOBS:-$(nproc)}"
