#!/usr/bin/env bash
# Configures the ASan + UBSan + libFuzzer build (Debian's clang 14) shared by
# scripts/test-sanitizers.sh and scripts/fuzz.sh: the unit tests only (VSERVO_TESTS=sanitizers),
# -O1 (ASan's usual level, quicker to compile than -O2) with assertions on (Eigen's bounds and size
# checks included), without the benchmarks, tools/ and ViSP, which no test uses, and without the
# Python bindings (an ASan-instrumented extension module cannot be loaded by Debian's python3
# without preloading the ASan runtime; docs/python.md).
#   scripts/configure-sanitizers.sh BUILD_DIR
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build_dir="${1:?usage: scripts/configure-sanitizers.sh BUILD_DIR}"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build_dir/Makefile" ]; then generator=(-G Ninja); fi
CC=clang CXX=clang++ cmake -S . -B "$build_dir" "${generator[@]}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DVSERVO_TESTS=sanitizers \
  -DVSERVO_SANITIZE=ON -DVSERVO_FUZZ=ON -DVSERVO_BUILD_BENCH=OFF -DVSERVO_BUILD_TOOLS=OFF \
  -DVSERVO_WITH_VISP=OFF -DVSERVO_PYTHON=OFF >/dev/null
