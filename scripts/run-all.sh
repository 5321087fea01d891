#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs every shipped scenario and writes the
# results under results/<scenario>/ (trajectory.csv, summary.json).
#   scripts/run-all.sh [scenario.yaml ...]     (default: every scenarios/*.yaml)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
"$root/scripts/build.sh"
build_dir="${VSERVO_BUILD_DIR:-build}"
vservo="$build_dir/app/vservo"
results="${VSERVO_RESULTS:-results}"
mkdir -p "$results"

if [ "$#" -gt 0 ]; then scenarios=("$@"); else scenarios=(scenarios/*.yaml); fi
failed=0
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
done
echo
if [ "$failed" -ne 0 ]; then
  echo "run-all: some scenarios could not be run (see the messages above)" >&2
  exit 1
fi
echo "run-all: results are in $root/$results/"
