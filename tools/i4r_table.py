#!/usr/bin/env python3
"""Rebuilds the Table II comparison of docs/i4r.md: the tail amplitude of the Cartesian error of
the I4R paper task under edge noise, for one or both rods per leg and the camera- or pixel-frame
error, over several seeds.

    tools/i4r_table.py [--vservo build/app/vservo] [--seeds 20]

Runs the shipped scenarios scenarios/i4r_paper*_noise0{2,4}.yaml with the seed replaced, prints a
Markdown table (median and worst tail amplitude over the seeds) and the run statuses.
"""
import argparse
import json
import pathlib
import re
import statistics
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent

CONFIGS = [  # (label, scenario, error frame override)
    ("one rod, camera frame", "i4r_paper_one_rod_noise{n}.yaml", None),
    ("both rods, camera frame", "i4r_paper_noise{n}.yaml", None),
    ("one rod, pixel frame (paper)", "i4r_paper_one_rod_noise{n}.yaml", "pixel"),
    ("both rods, pixel frame", "i4r_paper_noise{n}.yaml", "pixel"),
]
PAPER = {"02": (0.0, 0.298, 0.0, 0.779), "04": (0.235, 0.698, 0.01, 2.75)}


def run(vservo, text, workdir, tag):
    scen = workdir / f"{tag}.yaml"
    scen.write_text(text)
    out = workdir / tag
    subprocess.run([vservo, "run", str(scen), "--out", str(out), "--overwrite", "--quiet"],
                   check=False)
    return json.loads((out / "summary.json").read_text())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vservo", default=str(ROOT / "build/app/vservo"))
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args()
    print("| noise | configuration | runs ok | tx (mm) | ty (mm) | tz (mm) | theta (deg) |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        for n in ("02", "04"):
            p = PAPER[n]
            print(f"| 0.{n[1]} deg | paper (Table II) | - | ±{p[0]} | ±{p[1]} | ±{p[2]} | ±{p[3]} |")
            for label, scen, frame in CONFIGS:
                base = (ROOT / "scenarios" / scen.format(n=n)).read_text()
                if frame:
                    base = re.sub(r"error_frame: \w+", f"error_frame: {frame}", base)
                tails, statuses = [], {}
                for seed in range(1, args.seeds + 1):
                    text = re.sub(r"^seed: \d+", f"seed: {seed}", base, flags=re.M)
                    s = run(args.vservo, text, work, f"{n}_{seed}")
                    statuses[s["status"]] = statuses.get(s["status"], 0) + 1
                    if s["status"] == "converged":
                        t = s["tail"]
                        tails.append((t["tx_mm"], t["ty_mm"], t["tz_mm"], t["theta_deg"]))
                ok = statuses.get("converged", 0)
                if tails:
                    cells = []
                    for k in range(4):
                        vals = [t[k] for t in tails]
                        cells.append(f"±{statistics.median(vals):.3f} (max {max(vals):.3f})")
                    print(f"| 0.{n[1]} deg | {label} | {ok}/{args.seeds} | " + " | ".join(cells) + " |")
                else:
                    what = ", ".join(f"{k} x{v}" for k, v in sorted(statuses.items()))
                    print(f"| 0.{n[1]} deg | {label} | 0/{args.seeds} ({what}) | - | - | - | - |")


if __name__ == "__main__":
    main()
