#!/usr/bin/env bash
# The unit tests of the numerical, vision, loop and parser code (VSERVO_TESTS=sanitizers:
# tests/CMakeLists.txt) in an AddressSanitizer + UndefinedBehaviorSanitizer build (Debian's clang
# 14), which also instruments for libFuzzer so that scripts/fuzz.sh reuses it. The second half of
# scripts/test.sh (the README's test command, run by CI).
#   scripts/test-sanitizers.sh            configure, build, run the build's CTest tests
# Environment: VSERVO_SAN_BUILD_DIR (default build-san), VSERVO_JOBS (default: number of cores).
# The build is -O1 with assertions on (Eigen's bounds and size checks included) and without the
# benchmarks, tools/ and Python, which no test of this set uses. Suppressions: tests/sanitizers/
# (docs/robustness.md).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
"$root/scripts/install-deps.sh"
build_dir="${VSERVO_SAN_BUILD_DIR:-build-san}"
jobs="${VSERVO_JOBS:-$(nproc)}"
"$root/scripts/configure-sanitizers.sh" "$build_dir"
cmake --build "$build_dir" -j "$jobs"
# Sanitizer reports end the test that triggered them (halt_on_error, abort_on_error); LSan
# reports leaks at exit. Third-party noise is suppressed narrowly by the files named here.
export ASAN_OPTIONS="abort_on_error=1:halt_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$root/tests/sanitizers/ubsan.supp"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
# Can the sanitizers run here? A sanitized program that cannot start says why, rather than every
# test failing alike.
if ! "$build_dir/tests/test_geometry" --gtest_list_tests >/dev/null 2>"$build_dir/sanitizer-probe.log"; then
  echo "test-sanitizers: a program built with ASan + UBSan cannot start on this machine:" >&2
  head -n 5 "$build_dir/sanitizer-probe.log" >&2
  echo "  (ASan needs its shadow memory mapped: a limit on virtual memory, ulimit -v, or a kernel without" >&2
  echo "  overcommit stops it; run it where ulimit -v is unlimited)" >&2
  exit 1
fi
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" --timeout 1500
echo "test-sanitizers: the unit tests passed under ASan + UBSan ($build_dir)"
