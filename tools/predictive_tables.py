#!/usr/bin/env python3
"""Tables of docs/predictive.md from result folders (vservo run ... --out DIR).

    tools/predictive_tables.py runs DIR...      one row per run: status, time to converge,
                                                smallest image margin, time out of view, smallest
                                                joint margin, camera path length, final error
    tools/predictive_tables.py sweeps DIR...    one row per grid point of each sweep folder
                                                (runs.csv): success rate and medians

The smallest image margin of a run is computed from trajectory.csv: at every camera frame, the
smallest distance of a measured point to the image border (px; negative: outside, or not seen).
"""
import csv
import json
import math
import statistics
import sys


def image_margin(folder, width, height):
    best = math.inf
    with open(folder + "/trajectory.csv") as f:
        for row in csv.DictReader(f):
            if row["frame"] in ("", "nan", "-1"):
                continue
            for i in range(1, 5):
                u, v = float(row[f"u{i}_px"]), float(row[f"v{i}_px"])
                if not (math.isfinite(u) and math.isfinite(v)):
                    best = min(best, -math.inf)
                    continue
                best = min(best, u, v, width - u, height - v)
    return best


def fmt(v, digits=1):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-" if v is None or math.isnan(v) else ("out" if v < 0 else "inf")
    return f"{v:.{digits}f}"


def runs(folders):
    print("| run | status | time to converge (s) | smallest image margin (px) | time out of view (s) "
          "| smallest joint margin (deg) | camera path (m) | final error (px) |")
    print("|---|---|---|---|---|---|---|---|")
    for d in folders:
        s = json.load(open(d + "/summary.json"))
        cam = s["geometry"]["camera"]
        m = image_margin(d, cam["width_px"], cam["height_px"])
        t = s["sim_time_s"] if s["status"] == "converged" else None
        print(f"| {s['scenario']} | {s['status']} | {fmt(t)} | {fmt(m)} | {fmt(s['time_out_of_view_s'])} "
              f"| {fmt(s['joint_limit_margins']['min_deg'])} | {fmt(s['camera']['path_length_m'], 2)} "
              f"| {fmt(s['final_feature_error_px_max'])} |")


def median(xs):
    xs = [x for x in xs if math.isfinite(x)]
    return statistics.median(xs) if xs else float("nan")


def sweeps(folders):
    print("| sweep | grid point | converged | other outcomes | time to converge p50 (s) "
          "| smallest image margin p50 / min (px) | time out of view p50 (s) "
          "| smallest joint margin p50 (deg) | camera path p50 (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for d in folders:
        spec = json.load(open(d + "/sweep.json"))
        rows = list(csv.DictReader(open(d + "/runs.csv")))
        gkeys = [k for k in rows[0] if k.startswith("grid_") and k != "grid_index"]
        points = {}
        for r in rows:
            points.setdefault(r["grid_index"], []).append(r)
        name = d.rstrip("/").split("/")[-1]
        for g, rs in sorted(points.items(), key=lambda kv: int(kv[0])):
            where = ", ".join(f"{k[5:]} {rs[0][k]}" for k in gkeys) or ", ".join(
                f"{k} {v}" for k, v in spec.get("spec", spec).get("params", {}).items())
            ok = [r for r in rs if r["converged"] in ("1", "true")]
            other = {}
            for r in rs:
                if r not in ok:
                    other[r["status"]] = other.get(r["status"], 0) + 1
            f = lambda key, sel=rs: [float(r[key]) for r in sel]
            margins = f("min_image_margin_px")
            print(f"| {name} | {where} | {len(ok)}/{len(rs)} | "
                  f"{', '.join(f'{k} {v}' for k, v in sorted(other.items())) or '-'} | "
                  f"{fmt(median(f('sim_time_s', ok)))} | {fmt(median(margins))} / {fmt(min(margins))} | "
                  f"{fmt(median(f('time_out_of_view_s')), 2)} | {fmt(median(f('min_joint_margin_deg')))} | "
                  f"{fmt(median(f('camera_path_m')), 2)} |")


if __name__ == "__main__":
    if len(sys.argv) < 3 or sys.argv[1] not in ("runs", "sweeps"):
        sys.exit(__doc__)
    (runs if sys.argv[1] == "runs" else sweeps)(sys.argv[2:])
