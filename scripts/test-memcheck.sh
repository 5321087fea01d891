#!/usr/bin/env bash
# Valgrind memcheck on the Release build's tests of vservo::core (tests/memcheck_tests.txt): the
# binaries users get, checked for invalid reads and writes, uses of uninitialised values,
# mismatched or double frees, and definite leaks. What CI runs after the README's test command
# (.ci/run), whose second half runs every unit test under ASan + UBSan (scripts/test-sanitizers.sh);
# memcheck adds what ASan does not see (uninitialised values). Only programs that load no image
# codec: valgrind cannot run the codecs' load-time code on every CPU (docs/robustness.md).
#   scripts/test-memcheck.sh            after scripts/test.sh (uses build/)
# Environment: VSERVO_BUILD_DIR (default build), VSERVO_JOBS (default: number of cores).
# A machine whose CPU valgrind cannot run fails here with the reason, before any test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build_dir="${VSERVO_BUILD_DIR:-build}"
jobs="${VSERVO_JOBS:-$(nproc)}"
command -v valgrind >/dev/null || { echo "test-memcheck: valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
# The programs and their gtest filters: tests/memcheck_tests.txt (why these: the file's header).
tests=()
while IFS= read -r line || [ -n "$line" ]; do
  line="${line%$'\r'}"
  line="$(printf '%s' "$line" | sed -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//')"
  case "$line" in ''|'#'*) continue ;; esac
  case "$line" in *' '*) ;; *) line="$line *" ;; esac  # no filter: every test
  tests+=("$line")
done <"$root/tests/memcheck_tests.txt"
[ "${#tests[@]}" -gt 0 ] || { echo "test-memcheck: tests/memcheck_tests.txt lists no program" >&2; exit 2; }
# Can valgrind run here at all? It emulates the CPU it finds: on a CPU it does not support it
# stops at the first instruction it cannot decode. Checked on a program of the suite before its
# libraries' code runs any test, so that such a failure says what it is rather than failing 13
# programs with exit 132.
probe="$build_dir/tests/test_geometry"
[ -x "$probe" ] || { echo "test-memcheck: $probe is missing: run scripts/test.sh first" >&2; exit 2; }
probe_log="$(mktemp)"
if ! valgrind --tool=none --error-exitcode=99 "$probe" --gtest_list_tests >"$probe_log" 2>&1; then
  echo "test-memcheck: valgrind cannot run the test programs on this machine's CPU, so memory checking with" >&2
  echo "  valgrind is impossible here (its report: $(grep -m1 -E 'unhandled instruction|SIGILL|valgrind: ' "$probe_log" || tail -n 1 "$probe_log"))." >&2
  echo "  What to do: look at which library runs the instruction (the report's stack, $probe_log); if a test" >&2
  echo "  program links a library it does not need, make it link only what it tests (tests/CMakeLists.txt)." >&2
  exit 1
fi
rm -f "$probe_log"
# A program under memcheck that reaches the image codecs at run time fails on every machine alike
# (vision/image_files.hpp), not only on the CPUs whose codec start-up code valgrind cannot run.
export VSERVO_IMAGE_CODECS=off
log_dir="$build_dir/memcheck"
rm -rf "$log_dir" && mkdir -p "$log_dir"
for t in "${tests[@]}"; do
  exe="${t%% *}"
  [ -x "$build_dir/tests/$exe" ] || { echo "test-memcheck: $build_dir/tests/$exe is missing: run scripts/test.sh first" >&2; exit 2; }
done
run_one() {
  local exe="$1" filter="$2" log="$log_dir/$1.log" start end rc=0
  start=$(date +%s)
  valgrind --tool=memcheck --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
    --show-leak-kinds=definite --track-origins=yes --num-callers=30 \
    --suppressions="$root/tests/sanitizers/valgrind.supp" \
    "$build_dir/tests/$exe" --gtest_filter="$filter" --gtest_brief=1 >"$log" 2>&1 || rc=$?
  end=$(date +%s)
  if [ "$rc" -eq 0 ] && ! grep -qE '^\[  PASSED  \] [1-9][0-9]* test' "$log"; then
    echo "memcheck: $exe ran no test (filter '$filter' matches none: tests/memcheck_tests.txt; log $log)"
    return 1
  fi
  if [ "$rc" -eq 0 ]; then
    echo "memcheck: $exe passed ($((end - start)) s)"
  else
    echo "memcheck: $exe FAILED (exit $rc after $((end - start)) s; valgrind's report and the test output: $log)"
    grep -E '^==[0-9]+== (Invalid|Conditional|Use of|Mismatched|[0-9,]+ .*bytes in)|FAILED' "$log" | head -8 || true
    return 1
  fi
}
failed=0
running=0
for t in "${tests[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
  run_one ${t%% *} "${t#* }" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
if [ "$failed" -ne 0 ]; then
  echo "test-memcheck: memory errors or failed tests (logs in $log_dir)" >&2
  exit 1
fi
echo "test-memcheck: ${#tests[@]} test programs clean under valgrind memcheck (logs in $log_dir)"
