#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs every shipped scenario and writes the
# results under results/<scenario>/ (trajectory.csv, summary.json, the PNG figures), then the
# interactive report results/report.html (docs/report.md). The last line says where it is.
#   scripts/run-all.sh [scenario.yaml ...]     (default: every scenarios/*.yaml)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# Only what this job runs: the command line (with its libraries and the image-codec plugin) and
# the report's bundle, not the tests, benchmarks, tools or Python bindings.
targets="vservo_cli"
if [ -f "$root/report/package.json" ]; then targets+=" vservo_report_bundle"; fi
VSERVO_BUILD_TARGETS="$targets" "$root/scripts/build.sh"
build_dir="${VSERVO_BUILD_DIR:-build}"
vservo="$build_dir/app/vservo"
results="${VSERVO_RESULTS:-results}"
mkdir -p "$results"

if [ "$#" -gt 0 ]; then scenarios=("$@"); else scenarios=(scenarios/*.yaml); fi
failed=0
plotted=()
printf '\n%-28s %-16s %s\n' "scenario" "status" "summary"
for sc in "${scenarios[@]}"; do
  name="$(basename "$sc" .yaml)"
  set +e
  "$vservo" run "$sc" --out "$results/$name" --overwrite --quiet
  rc=$?
  set -e
  if [ "$rc" -ge 2 ]; then
    printf '%-28s %-16s %s\n' "$name" "ERROR ($rc)" "-"
    failed=1
    continue
  fi
  status="$(sed -n 's/^  "status": "\(.*\)",\{0,1\}$/\1/p' "$results/$name/summary.json")"
  printf '%-28s %-16s %s\n' "$name" "$status" "$results/$name/summary.json"
  plotted+=("$results/$name")
done
echo
# The papers' figures of every run (PNG next to summary.json), then the report of every run in
# the results folder.
if [ "${#plotted[@]}" -gt 0 ] && ! /usr/bin/python3 tools/plots/vservo_plots.py "${plotted[@]}" >/dev/null; then
  echo "run-all: some figures could not be drawn (see the messages above)" >&2
  failed=1
fi
if ! "$vservo" report "$results" --quiet; then
  echo "run-all: the report could not be built (see the message above)" >&2
  exit 1
fi
echo "run-all: results are in $root/$results/"
if [ "$failed" -ne 0 ]; then
  echo "run-all: some scenarios could not be run (see the messages above)" >&2
fi
echo "run-all: report: $(cd "$results" && pwd)/report.html"
exit "$failed"
