#!/usr/bin/env python3
"""The folders of vservo show the data flow, and no folder includes one above it
(docs/architecture.md). Checks every header and source of the library:
  1. a file in folder F includes vservo/<G>/... only for G at or below F in LAYERS;
  2. the public headers of the light layers (LIGHT) include neither OpenCV nor nlohmann/json.
Exit status 1 with one line per violation."""
import pathlib
import re
import sys

LAYERS = ["core", "geometry", "features", "robots", "control", "planning", "vision", "loop",
          "simulation", "experiments", "io"]
LIGHT = ["core", "geometry", "features", "robots", "control", "planning", "loop"]
HEAVY = re.compile(r'#\s*include\s*[<"](opencv2/|nlohmann/)')
INC = re.compile(r'#\s*include\s*"vservo/([a-z_]+)/')

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
errors = []
files = list((root / "include" / "vservo").rglob("*.hpp")) + list((root / "src").rglob("*.[ch]pp"))
for f in files:
    rel = f.relative_to(root)
    parts = rel.parts
    folder = parts[2] if parts[0] == "include" else parts[1]
    if folder not in LAYERS:
        errors.append(f"{rel}: folder '{folder}' is not one of the layers {LAYERS}")
        continue
    level = LAYERS.index(folder)
    for n, line in enumerate(f.read_text().splitlines(), 1):
        m = INC.search(line)
        if m and m.group(1) in LAYERS and LAYERS.index(m.group(1)) > level:
            errors.append(f"{rel}:{n}: {folder}/ includes {m.group(1)}/, a layer above it")
        if parts[0] == "include" and folder in LIGHT and HEAVY.search(line):
            errors.append(f"{rel}:{n}: a {folder}/ public header includes {line.strip()}")
for e in errors:
    print(e)
print(f"check_layers: {len(files)} files, {len(errors)} violations")
sys.exit(1 if errors else 0)
