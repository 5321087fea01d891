#!/usr/bin/env python3
"""Every public header is tested (issue 26): each include/vservo/<folder>/<name>.hpp is included,
by its own path, by at least one test source (tests/*.cpp, tests/*.hpp, tests/*/*.cpp), so that
what it declares is exercised where a reader looks for it and a header whose only users are other
headers cannot go untested. Exit status 1 with one line per header no test includes."""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
headers = sorted(p.relative_to(root / "include").as_posix() for p in (root / "include" / "vservo").rglob("*.hpp"))
if not headers:
    print(f"check_headers: no public header under {root / 'include' / 'vservo'}")
    sys.exit(1)
include = re.compile(r'^\s*#\s*include\s*"(vservo/[^"]+\.hpp)"', re.M)
included = set()
sources = [p for pattern in ("*.cpp", "*.hpp", "*/*.cpp", "*/*.hpp") for p in (root / "tests").glob(pattern)]
for src in sources:
    included.update(include.findall(src.read_text(encoding="utf-8", errors="replace")))
missing = [h for h in headers if h not in included]
for h in missing:
    print(f"include/{h}: no test includes it (add a test of what it declares under tests/)")
if missing:
    sys.exit(1)
print(f"check_headers: all {len(headers)} public headers are included by a test ({len(sources)} test sources)")
