# tests/cluster/common.sh - shared by parallel_sweep.sh and slurm_sweep.sh (sourced, not run).
#
# The sweep both scripts distribute, the single-machine reference run and the bit-for-bit check.
# The sweep is the I4R paper task with edge noise (15 s simulated per run) on two noise levels,
# plus a small sweep of the planned arm method (IPOPT in every run: the solves are serialised
# inside one process, so shards in separate processes are the way to run them in parallel).
# Every command runs from the source folder with the same relative scenario path, so every shard,
# the merge and the single-machine run hash the same spec.

# sweep_args NAME: the arguments of `vservo sweep` (without --threads, --shard, --out) for NAME.
sweep_args() {
  case "$1" in
    i4r) echo "scenarios/i4r_paper_noise02.yaml --runs 12 --grid noise_deg=0,0.4 --kin-mm 1 --no-progress" ;;
    planning) echo "scenarios/planning_test1.yaml --runs 3 --grid start_mm=0,10 --grid start_deg=0,2.5 --no-progress" ;;
    *) echo "sweep_args: unknown sweep '$1'" >&2; return 2 ;;
  esac
}
SWEEPS="i4r planning"

# same_sweep A B: succeeds when folders A and B hold the same sweep: sweep.json and aggregate.json
# byte for byte, runs.csv byte for byte once its last column (wall_s, the run's own wall time, the
# only column that may differ) is removed. Prints what differs otherwise.
same_sweep() {
  local a="$1" b="$2" f ok=0
  for f in sweep.json aggregate.json; do
    if ! cmp -s "$a/$f" "$b/$f"; then echo "DIFFERENT: $a/$f and $b/$f" >&2; diff "$a/$f" "$b/$f" | head -20 >&2; ok=1; fi
  done
  if ! cmp -s <(sed 's/,[^,]*$//' "$a/runs.csv") <(sed 's/,[^,]*$//' "$b/runs.csv"); then
    echo "DIFFERENT: $a/runs.csv and $b/runs.csv (wall_s ignored)" >&2
    diff <(sed 's/,[^,]*$//' "$a/runs.csv") <(sed 's/,[^,]*$//' "$b/runs.csv") | head -20 >&2
    ok=1
  fi
  # The comparison must not be vacuous: a header and one row per run.
  local rows
  rows=$(($(wc -l < "$a/runs.csv") - 1))
  if [ "$rows" -lt 2 ]; then echo "DIFFERENT: $a/runs.csv has $rows runs" >&2; ok=1; fi
  [ "$ok" = 0 ] && echo "same sweep: $a == $b ($rows runs; sweep.json, aggregate.json, runs.csv up to wall_s)"
  return "$ok"
}

# same_sweep_detects DIR: the comparison is not vacuous: a copy of DIR with one value of runs.csv
# changed in its last digit (the first metric of the first run) must be reported as different.
same_sweep_detects() {
  local d="$1" t
  t="$(mktemp -d "${TMPDIR:-/tmp}/vservo-mutant.XXXXXX")"
  cp "$d"/sweep.json "$d"/aggregate.json "$d"/runs.csv "$t/"
  awk -F, -v OFS=, 'NR == 2 { for (i = 1; i <= NF; i++) if ($i ~ /^-?[0-9]+\.[0-9]+$/) {
      d = substr($i, length($i), 1); $i = substr($i, 1, length($i) - 1) ((d + 1) % 10); break } }
    { print }' "$d/runs.csv" > "$t/runs.csv"
  if cmp -s "$d/runs.csv" "$t/runs.csv"; then echo "same_sweep_detects: could not change $d/runs.csv" >&2; rm -rf "$t"; return 1; fi
  if same_sweep "$d" "$t" >/dev/null 2>&1; then
    echo "same_sweep_detects: a changed digit in runs.csv was not detected" >&2; rm -rf "$t"; return 1
  fi
  rm -rf "$t"
}
