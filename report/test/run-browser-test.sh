#!/usr/bin/env bash
# The report's browser test from real results (registered in CTest as report_browser):
#   report/test/run-browser-test.sh VSERVO_CLI
# installs report/node_modules if needed (npm ci), runs ibvs_4pts, i4r_paper and
# i4r_paper_pixel_one_rod (a run that ends in a joint-limit fault: NaN rows) into a temporary
# folder, adds a synthetic arm run (kind planning, tests/test_plots.py), draws the PNG figures,
# builds report.html with `vservo report` and checks it in headless Chromium (browser-test.mjs).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cli="${1:?usage: run-browser-test.sh VSERVO_CLI}"
bash "$root/report/install-node-modules.sh"
work="$(mktemp -d "${TMPDIR:-/tmp}/vservo-report-test.XXXXXX")"
trap 'rm -rf "$work"' EXIT
for sc in ibvs_4pts i4r_paper i4r_paper_pixel_one_rod; do
  rc=0
  "$cli" run "$root/scenarios/$sc.yaml" --out "$work/$sc" --quiet || rc=$?
  [ "$rc" -le 1 ] || { echo "vservo run $sc failed ($rc)" >&2; exit 1; }
done
/usr/bin/python3 -c "import sys; sys.path[:0] = ['$root/tests', '$root/tools/plots']; import test_plots, pathlib; test_plots.synthetic_run(pathlib.Path('$work/synthetic_planning'), 'planning')"
/usr/bin/python3 "$root/tools/plots/vservo_plots.py" "$work" >/dev/null
"$cli" report "$work"
node "$here/browser-test.mjs" "$work/report.html" ${VSERVO_REPORT_SHOTS:+--screenshots "$VSERVO_REPORT_SHOTS"}
