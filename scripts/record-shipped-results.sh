#!/usr/bin/env bash
# Re-records tests/data/shipped_results.json, the reference of tests/test_shipped_scenarios.cpp,
# from the current build (scripts/build.sh first). Only for an intended change of a shipped result:
# say in the commit which results changed and why.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${VSERVO_BUILD_DIR:-build}"
record="$root/tests/data/shipped_results.json"
rm -f "$record".*
VSERVO_RECORD_SHIPPED=1 "$root/$build_dir/tests/test_shipped_scenarios" --gtest_filter='Scenarios/*' >/dev/null
/usr/bin/python3 - "$record" <<'PY'
import glob, json, os, sys
record = sys.argv[1]
out = {}
for f in sorted(glob.glob(record + ".*")):
    out[f[len(record) + 1:]] = json.load(open(f))
    os.remove(f)
with open(record, "w") as fh:
    json.dump(out, fh, indent=0, sort_keys=True)
    fh.write("\n")
print(f"record-shipped-results: {len(out)} scenarios -> {record}")
PY
