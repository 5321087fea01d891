#!/usr/bin/env python3
"""The table of docs/tasks.md ("The classic comparisons") from result folders of the free camera
(vservo run scenarios/classic_*.yaml --out DIR).

    tools/classic_table.py DIR...      one row per run

Measured from each folder's summary.json and trajectory.csv (one row per control step):
  status, steps and simulated time to the end of the run;
  camera path length (m): the sum of the camera's displacements (cam_x_m, cam_y_m, cam_z_m);
  largest camera distance from the target's origin (m), against the start's: the retreat;
  largest image excursion (px): the largest distance of a point's image path from the straight
  segment between its first and its desired pixel;
  steps with a point outside the image (u, v outside [0, width] x [0, height]) and the farthest a
  point went beyond a border (px);
  final errors: the largest point error (px), the camera position (m) and rotation (deg) errors.
"""
import csv
import json
import math
import sys


def segment_distance(p, a, b):
    ab = (b[0] - a[0], b[1] - a[1])
    n2 = ab[0] ** 2 + ab[1] ** 2
    t = 0.0 if n2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / n2))
    q = (a[0] + t * ab[0], a[1] + t * ab[1])
    return math.hypot(p[0] - q[0], p[1] - q[1])


def measure(folder):
    s = json.load(open(folder + "/summary.json"))
    g = s["geometry"]
    w, h = g["camera"]["width_px"], g["camera"]["height_px"]
    desired = g["desired_px"]
    n = len(desired)
    rows = list(csv.DictReader(open(folder + "/trajectory.csv")))
    path = 0.0
    prev = None
    dist0 = None
    dist_max = 0.0
    excursion = 0.0
    outside_steps = 0
    beyond = 0.0
    first = None
    for r in rows:
        c = (float(r["cam_x_m"]), float(r["cam_y_m"]), float(r["cam_z_m"]))
        if prev is not None:
            path += math.dist(c, prev)
        prev = c
        d = math.sqrt(sum(x * x for x in c))
        dist0 = d if dist0 is None else dist0
        dist_max = max(dist_max, d)
        uv = [(float(r[f"u{i}_px"]), float(r[f"v{i}_px"])) for i in range(1, n + 1)]
        if first is None:
            first = uv
        out = False
        for i, (u, v) in enumerate(uv):
            if not (math.isfinite(u) and math.isfinite(v)):
                out = True
                continue
            excursion = max(excursion, segment_distance((u, v), first[i], desired[i]))
            b = max(-u, u - w, -v, v - h)
            if b > 0:
                out = True
                beyond = max(beyond, b)
        outside_steps += out
    return {
        "name": s["scenario"],
        "law": s.get("controller", "ibvs") + (" " + s["pbvs_error"] if "pbvs_error" in s else ""),
        "status": s["status"],
        "steps": s["iterations"],
        "time_s": s["sim_time_s"],
        "path_m": path,
        "retreat_m": dist_max - dist0,
        "excursion_px": excursion,
        "outside_steps": outside_steps,
        "beyond_px": beyond,
        "final_px": s.get("final_feature_error_px_max"),
        "final_pos_m": s.get("final_position_error_m"),
        "final_rot_deg": s.get("final_rotation_error_deg"),
    }


def fmt(v, spec):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def main(folders):
    print("| run | law | status | steps (time) | camera path | retreat | largest image excursion |"
          " steps with a point outside (farthest) | final point error | final position / rotation error |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for f in folders:
        m = measure(f)
        print(f"| `{m['name']}` | {m['law']} | {m['status']} | {m['steps']} ({fmt(m['time_s'], '.2f')} s) |"
              f" {fmt(m['path_m'], '.3f')} m | {fmt(m['retreat_m'], '.3f')} m | {fmt(m['excursion_px'], '.1f')} px |"
              f" {m['outside_steps']} ({fmt(m['beyond_px'], '.1f')} px) | {fmt(m['final_px'], '.2g')} px |"
              f" {fmt(m['final_pos_m'], '.2g')} m / {fmt(m['final_rot_deg'], '.2g')} deg |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
