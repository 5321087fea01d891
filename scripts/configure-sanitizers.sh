#!/usr/bin/env bash
# Configures the ASan + UBSan + libFuzzer build (Debian's clang 14) shared by
# scripts/test-sanitizers.sh and scripts/fuzz.sh: the unit tests only (VSERVO_TESTS=sanitizers),
# -O1 (ASan's usual level, quicker to compile than -O2) with assertions on (Eigen's bounds and size
# checks included), without the benchmarks, tools/ and ViSP, which no test uses, and without the
# Python bindings (an ASan-instrumented extension module cannot be loaded by Debian's python3
# without preloading the ASan runtime; docs/python.md). Two choices for a 2-core CI machine
# (docs/robustness.md, "What CI runs"): a unity build (CMake joins the sources of a target in
# batches of 6, about a quarter less compile time) and VSERVO_TEST_SHARDS=4 (each test program runs
# as 4 CTest tests of a quarter of its cases, instead of one ASan process start per case).
#   scripts/configure-sanitizers.sh BUILD_DIR
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build_dir="${1:?usage: scripts/configure-sanitizers.sh BUILD_DIR}"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build_dir/Makefile" ]; then generator=(-G Ninja); fi
CC=clang CXX=clang++ cmake -S . -B "$build_dir" "${generator[@]}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DVSERVO_TESTS=sanitizers \
  -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=6 -DVSERVO_TEST_SHARDS=4 \
  -DVSERVO_SANITIZE=ON -DVSERVO_FUZZ=ON -DVSERVO_BUILD_BENCH=OFF -DVSERVO_BUILD_TOOLS=OFF \
  -DVSERVO_WITH_VISP=OFF -DVSERVO_PYTHON=OFF >/dev/null
