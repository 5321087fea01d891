#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs every test through CTest, each in
# the build that checks it best (the core tests in both; docs/robustness.md, "What CI runs"):
#   1. the Release build users get (build/, gcc): the allocation counts, the shipped results, the
#      report's tests, the package and its consumers, Python, the checks of
#      the sources, and the core tests (which valgrind memcheck also runs: scripts/test-memcheck.sh);
#   2. the AddressSanitizer + UndefinedBehaviorSanitizer build (build-san/, clang): every unit test
#      of the numerical, vision, loop and parser code and of the command line (scripts/test-sanitizers.sh).
#   scripts/test.sh
# Environment: VSERVO_BUILD_DIR (default build), VSERVO_SAN_BUILD_DIR (default build-san),
# VSERVO_JOBS (default: number of cores).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
"$root/scripts/build.sh" -DVSERVO_TESTS=release
build_dir="${VSERVO_BUILD_DIR:-build}"
echo "test.sh: the Release build's tests ($build_dir)"
ctest --test-dir "$build_dir" --output-on-failure -j "${VSERVO_JOBS:-$(nproc)}"
echo "test.sh: the unit tests under ASan + UBSan"
"$root/scripts/test-sanitizers.sh"
