#!/usr/bin/env bash
# The report's browser test from real results (registered in CTest as report_browser):
#   report/test/run-browser-test.sh VSERVO_CLI
# installs report/node_modules if needed (npm ci), runs into a temporary folder ibvs_4pts (twice,
# into two folders: the table names rows by folder), i4r_paper, i4r_paper_noise02 (per-edge errors
# down to 1e-11: log axes), i4r_paper_pixel_one_rod (a joint-limit fault: NaN rows), planning_test1
# (the AIBVS stage not needed) and arm_ibvs_test3 (a joint-limit fault on the arm), a small sweep
# (ibvs_4pts with a short iteration budget: converged, max_iterations and invalid runs) with one
# run replayed into it, draws the PNG figures of ibvs_4pts, builds report.html with `vservo report` and checks
# it in headless Chromium (browser-test.mjs).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cli="${1:?usage: run-browser-test.sh VSERVO_CLI}"
bash "$root/report/install-node-modules.sh"
work="$(mktemp -d "${TMPDIR:-/tmp}/vservo-report-test.XXXXXX")"
trap 'rm -rf "$work"' EXIT
run() {  # run SCENARIO FOLDER
  local rc=0
  "$cli" run "$root/scenarios/$1.yaml" --out "$work/$2" --quiet || rc=$?
  [ "$rc" -le 1 ] || { echo "vservo run $1 failed ($rc)" >&2; exit 1; }
}
for sc in ibvs_4pts i4r_paper i4r_paper_noise02 i4r_paper_pixel_one_rod planning_test1 arm_ibvs_test3 hexapod_three_legs_singular; do run "$sc" "$sc"; done
run ibvs_4pts ibvs_4pts_again
sed 's/max_iterations: 3000/max_iterations: 1700/' "$root/scenarios/ibvs_4pts.yaml" > "$work/ibvs_short.yaml"
sweep=("$cli" sweep "$work/ibvs_short.yaml" --runs 4 --grid start_mm=0,100 --start-deg 10)
"${sweep[@]}" --out "$work/sweep_ibvs" --quiet
rc=0
"${sweep[@]}" --replay 1 --out "$work/sweep_ibvs/replay_1" --quiet || rc=$?
[ "$rc" -le 1 ] || { echo "vservo sweep --replay failed ($rc)" >&2; exit 1; }
# the PNG figures of one run (the report inlines them; tests/test_plots.py tests the figures)
/usr/bin/python3 "$root/tools/plots/vservo_plots.py" "$work/ibvs_4pts" >/dev/null
"$cli" report "$work"
node "$here/browser-test.mjs" "$work/report.html" --sweeps sweep_ibvs ${VSERVO_REPORT_SHOTS:+--screenshots "$VSERVO_REPORT_SHOTS"}
