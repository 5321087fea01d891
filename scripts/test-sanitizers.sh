#!/usr/bin/env bash
# The whole test suite in an AddressSanitizer + UndefinedBehaviorSanitizer build (Debian's
# clang 14), which also instruments for libFuzzer so that scripts/fuzz.sh reuses it.
#   scripts/test-sanitizers.sh            configure, build, run every CTest test
# Environment: VSERVO_SAN_BUILD_DIR (default build-san), VSERVO_JOBS (default: number of cores).
# The build is -O2 with assertions on (Eigen's bounds and size checks included) and without the
# benchmarks and tools/, which no test uses. Suppressions: tests/sanitizers/ (docs/robustness.md).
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
# The shipped-results regression (label shipped) runs in the Release suite only: the scenarios
# it runs are run under the sanitizers by the other tests too. So does the GNU parallel sweep
# (label cluster): the sharding and merging it runs are tested under the sanitizers by test_sweep.
# consumer_find_package only compiles three projects against the installed library (minutes under
# clang with ASan, nothing for the sanitizers to find that the examples' own tests do not run).
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" --timeout 1500 -LE 'shipped|cluster' -E '^consumer_find_package$'
echo "test-sanitizers: the whole suite passed under ASan + UBSan ($build_dir)"
