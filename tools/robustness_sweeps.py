#!/usr/bin/python3
"""Runs the robustness sweeps of docs/robustness.md with `vservo sweep` and plots them.

    /usr/bin/python3 tools/robustness_sweeps.py [--vservo build/app/vservo] [--out /tmp/vservo-robustness]
        [--figures docs/figures/robustness] [--i4r-runs 100] [--arm-runs 50] [--processes 2]
        [--only NAME ...] [--plot-only]

Every sweep is one `vservo sweep` command (printed before it runs) writing OUT/NAME/{sweep.json,
runs.csv, aggregate.json}. The planning sweeps (IPOPT/MUMPS is not thread-safe, so one planning
run at a time per process) are split into --processes shards run side by side and combined with
`vservo merge`, as a cluster job array would. Then the figures are drawn from the aggregate.json
files into --figures, and OUT/tables.md gets the tables quoted in docs/robustness.md, and
OUT/timings.json the wall time of every sweep.

Uses Debian's python3-matplotlib: run it with /usr/bin/python3.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DPI = 110

# The I4R sweeps: base scenario i4r_paper_noise02.yaml (0.2 deg of edge noise, both rods,
# camera-frame error, 15 s runs, tail = last 5 s). (name, grid options, what the x axis is)
I4R_SWEEPS = [
    ("i4r_noise", ["--grid", "noise_deg=0,0.1,0.2,0.3,0.4,0.5,0.6,0.8,1.0"], "edge noise (deg)"),
    ("i4r_kin_mm", ["--grid", "kin_mm=0,1,2,3,4,5"], "kinematic length / motor point error (mm)"),
    ("i4r_kin_deg", ["--grid", "kin_deg=0,0.5,1,1.5,2"], "motor axis error (deg)"),
    ("i4r_intrinsics", ["--grid", "intrinsics_pct=0,1,2,3,4,5"], "intrinsics error (%)"),
    ("i4r_camera_pose", ["--grid", "cam_mm=0,1,2,3,4,5", "--grid", "cam_deg=0,0.4,0.8,1.2,1.6,2.0"],
     "camera pose error (mm; deg = mm x 0.4)"),
    ("i4r_all", ["--grid", "kin_mm=0,1,2,3,4,5", "--grid", "kin_deg=0,0.4,0.8,1.2,1.6,2.0",
                 "--grid", "intrinsics_pct=0,1,2,3,4,5", "--grid", "cam_mm=0,1,2,3,4,5",
                 "--grid", "cam_deg=0,0.4,0.8,1.2,1.6,2.0"],
     "all together (kin, cam mm = intrinsics %; deg = 0.4 x)"),
    # Beyond the ranges above: where the I4R stops converging.
    ("i4r_kin_mm_wide", ["--grid", "kin_mm=0,5,10,20,30,50,75,100"], "kinematic length / motor point error (mm)"),
    ("i4r_kin_deg_wide", ["--grid", "kin_deg=0,2,5,10,15,20,30,40"], "motor axis error (deg)"),
    ("i4r_intrinsics_wide", ["--grid", "intrinsics_pct=0,5,10,20,30,40,50"], "intrinsics error (%)"),
    ("i4r_camera_pose_wide", ["--grid", "cam_mm=0,10,25,50,100,150,200", "--grid", "cam_deg=0,2,5,10,20,30,40"],
     "camera pose error (mm; deg = mm / 5)"),
    ("i4r_start", ["--grid", "start_mm=0,50,100,150,200", "--grid", "start_deg=0,5,10,15,20"],
     "start pose offset (mm; theta deg = mm / 10)"),
]
ARM_GRID = ["--grid", "start_mm=0,5,10,20,40", "--grid", "start_deg=0,1.25,2.5,5,10"]
# Arm sweeps at the nominal start: (name suffix, grid options, x label, figure file, title).
ARM_SWEEPS = [
    ("", ARM_GRID, "start offset (mm; deg = mm / 4)", "arm_start_poses.png",
     "Random start poses around the four rebuilt Table II tests (the same starts for both methods)"),
    ("_noise", ["--grid", "pixel_noise_px=0,0.25,0.5,1,2"], "pixel noise, standard deviation (px)",
     "arm_pixel_noise.png", "Pixel noise on the four rebuilt Table II tests (nominal starts; the same noise seeds "
     "for both methods)"),
    ("_intrinsics", ["--grid", "intrinsics_pct=0,1,2,5,10"], "controller's intrinsics error (%)",
     "arm_intrinsics.png", "Errors of the controller's intrinsics on the four rebuilt Table II tests (nominal "
     "starts; the same errors for both methods)"),
]
# The planned method with depth_estimate.frames = 10 (images before and after the lateral motion
# averaged over 10 frames at rest), under the same pixel noise: planning only, drawn with "_noise".
AVG_FRAMES = 10
AVG_SUFFIX = f"_noise_avg{AVG_FRAMES}"
TESTS = [1, 2, 3, 4]
PAPER_TABLE_II = {0.2: (0.0, 0.298, 0.0, 0.779), 0.4: (0.235, 0.698, 0.01, 2.75)}  # tx ty tz mm, theta deg


def run(cmd: list[str]) -> None:
    print("$ " + " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def sweep(vservo: str, out: Path, name: str, scenario: str, runs: int, extra: list[str], processes: int,
          planning: bool) -> float:
    t0 = time.monotonic()
    path = Path(scenario) if Path(scenario).is_absolute() else ROOT / "scenarios" / scenario
    base = [vservo, "sweep", str(path), "--runs", str(runs), "--seed", "1", *extra,
            "--no-progress", "--quiet"]
    if planning and processes > 1:
        shards = [out / f"{name}.shard{k}" for k in range(1, processes + 1)]
        procs = []
        for k, d in enumerate(shards, 1):
            cmd = base + ["--threads", "1", "--shard", f"{k}/{processes}", "--out", str(d), "--overwrite"]
            print("$ " + " ".join(cmd) + " &", flush=True)
            procs.append(subprocess.Popen(cmd))
        if any(p.wait() != 0 for p in procs):
            raise SystemExit(f"{name}: a shard failed")
        run([vservo, "merge", *map(str, shards), "--out", str(out / name), "--overwrite", "--quiet"])
    else:
        run(base + ["--out", str(out / name), "--overwrite"])
    return time.monotonic() - t0


def load(out: Path, name: str) -> dict:
    return json.loads((out / name / "aggregate.json").read_text())


def xvalues(agg: dict) -> list[float]:
    key = agg["grid_keys"][0]
    return [p["values"][key] for p in agg["points"]]


def metric(agg: dict, name: str, level: str) -> list[float]:
    out = []
    for p in agg["points"]:
        v = p["metrics"][name][level]
        out.append(float("nan") if v is None else v)
    return out


def success(agg: dict) -> list[float]:
    return [float("nan") if p["success_rate"] is None else 100.0 * p["success_rate"] for p in agg["points"]]


def save(fig, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.stem, suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=DPI)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    print(f"wrote {path}")


def i4r_row(axs, agg: dict, xlabel: str, paper: bool = False) -> None:
    x = xvalues(agg)
    n = agg["runs_per_point"]
    axs[0].plot(x, success(agg), "o-", color="k")
    axs[0].set_ylim(-5, 105)
    axs[0].set_ylabel(f"success (% of {n} runs)")
    for name, colour in (("tail_x_mm", "C0"), ("tail_y_mm", "C1"), ("tail_z_mm", "C2")):
        axs[1].plot(x, metric(agg, name, "p50"), "o-", color=colour, label=name.split("_")[1] + " p50")
        axs[1].plot(x, metric(agg, name, "p90"), "--", color=colour, label=name.split("_")[1] + " p90")
    axs[1].set_ylabel("tail amplitude (mm)")
    axs[2].plot(x, metric(agg, "tail_theta_deg", "p50"), "o-", color="C3", label="theta p50")
    axs[2].plot(x, metric(agg, "tail_theta_deg", "p90"), "--", color="C3", label="theta p90")
    axs[2].plot(x, metric(agg, "tail_theta_deg", "max"), ":", color="C3", label="theta max")
    axs[2].set_ylabel("tail amplitude (deg)")
    if paper:
        for nz, (tx, ty, tz, th) in PAPER_TABLE_II.items():
            axs[1].plot([nz], [ty], "s", mfc="none", color="C1", ms=8, label="paper ty" if nz == 0.2 else None)
            axs[2].plot([nz], [th], "s", mfc="none", color="C3", ms=8, label="paper theta" if nz == 0.2 else None)
    axs[1].set_ylim(bottom=0)
    axs[2].set_ylim(bottom=0)
    for ax in axs:
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    axs[1].legend(fontsize=7, ncol=2)
    axs[2].legend(fontsize=7)


def plot_i4r(out: Path, figs: Path, names: list[str], file: str, title: str, paper: bool = False) -> None:
    labels = {n: lab for n, _, lab in I4R_SWEEPS}
    fig, axs = plt.subplots(len(names), 3, figsize=(13, 3.2 * len(names)), squeeze=False)
    for row, name in zip(axs, names):
        agg = load(out, name)
        i4r_row(row, agg, labels[name], paper)
        row[0].set_title(name, fontsize=9, loc="left")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    save(fig, figs / file)


def plot_arm(out: Path, figs: Path, suffix: str, xlabel: str, file: str, title: str) -> None:
    fig, axs = plt.subplots(2, 4, figsize=(15, 5.2), sharey="row", sharex=True,
                            gridspec_kw={"height_ratios": [3, 1]})
    for col, t in enumerate(TESTS):
        ax, bx = axs[0][col], axs[1][col]
        for name, label, style in ((f"planning_test{t}{suffix}", "planner + AIBVS", "o-"),
                                   (f"arm_ibvs_test{t}{suffix}", "classic IBVS", "s--")):
            agg = load(out, name)
            x = xvalues(agg)
            ax.plot(x, success(agg), style, label=label)
        avg = out / f"planning_test{t}{AVG_SUFFIX}" / "aggregate.json"
        if suffix == "_noise" and avg.exists():
            agg = load(out, f"planning_test{t}{AVG_SUFFIX}")
            ax.plot(xvalues(agg), success(agg), "^:", label=f"planner + AIBVS, {AVG_FRAMES}-frame depth images")
        ibvs = load(out, f"arm_ibvs_test{t}{suffix}")
        valid = [p["valid"] for p in ibvs["points"]]
        n = ibvs["runs_per_point"]
        bx.bar(x, valid, width=0.06 * (max(x) - min(x)), color="0.6")
        for xi, v in zip(x, valid):
            bx.annotate(f"{v}", (xi, v), ha="center", va="bottom", fontsize=7)
        bx.set_ylim(0, n * 1.35)
        ax.set_title(f"Test {t}", fontsize=10)
        bx.set_xlabel(xlabel)
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
        bx.grid(alpha=0.3, axis="y")
    axs[0][0].set_ylabel("success (% of valid starts)")
    axs[1][0].set_ylabel(f"valid starts\n(of {n})")
    axs[0][0].legend(fontsize=8, loc="center left")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    save(fig, figs / file)


def fmt(v, digits=3) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def tables(out: Path) -> str:
    lines = []
    for name, _, label in I4R_SWEEPS:
        if not (out / name / "aggregate.json").exists():
            continue
        agg = load(out, name)
        keys = agg["grid_keys"]
        lines.append(f"\n#### {name}: {label}, {agg['runs_per_point']} runs per point\n")
        lines.append("| " + " | ".join(keys) + " | converged | statuses | tail x p50/p90 (mm) | tail y p50/p90 (mm) "
                     "| tail z p50/p90 (mm) | tail theta p50/p90/max (deg) |")
        lines.append("|" + "---|" * (len(keys) + 6))
        for p in agg["points"]:
            m = p["metrics"]
            st = ", ".join(f"{k} {v}" for k, v in p["statuses"].items() if k != "converged") or "-"
            cells = [f"{p['values'][k]:g}" for k in keys]
            cells += [f"{p['converged']}/{p['valid']}", st]
            for k in ("tail_x_mm", "tail_y_mm", "tail_z_mm"):
                cells.append(f"{fmt(m[k]['p50'])} / {fmt(m[k]['p90'])}")
            cells.append(f"{fmt(m['tail_theta_deg']['p50'])} / {fmt(m['tail_theta_deg']['p90'])} / "
                         f"{fmt(m['tail_theta_deg']['max'])}")
            lines.append("| " + " | ".join(cells) + " |")
    for suffix, _, xlabel, _, _ in ARM_SWEEPS:
        if not all((out / f"{k}_test{t}{suffix}" / "aggregate.json").exists()
                   for t in TESTS for k in ("planning", "arm_ibvs")):
            continue
        keys = load(out, f"planning_test1{suffix}")["grid_keys"]
        lines.append(f"\n#### Arm: planner + AIBVS against classic IBVS, {xlabel}\n")
        lines.append(f"| test | {' / '.join(keys)} | valid | planner + AIBVS converged | its other outcomes "
                     "| final true error p50 / max (px) | classic IBVS converged | its other outcomes "
                     "| final true error p50 / max (px) |")
        lines.append("|---|---|---|---|---|---|---|---|---|")
        for t in TESTS:
            pa, ia = load(out, f"planning_test{t}{suffix}"), load(out, f"arm_ibvs_test{t}{suffix}")
            for pp, ip in zip(pa["points"], ia["points"]):
                v = pp["values"]

                def other(p):
                    return ", ".join(f"{k} {n}" for k, n in p["statuses"].items()
                                     if k not in ("converged", "invalid")) or "-"

                def err(p):
                    m = p["metrics"]["final_error_px"]
                    return f"{fmt(m['p50'], 2)} / {fmt(m['max'], 2)}"
                assert pp["valid"] == ip["valid"], (t, pp["valid"], ip["valid"])
                lines.append(f"| {t} | {' / '.join(f'{v[k]:g}' for k in keys)} | {pp['valid']}/{pp['runs']} | "
                             f"{pp['converged']}/{pp['valid']} | {other(pp)} | {err(pp)} | "
                             f"{ip['converged']}/{ip['valid']} | {other(ip)} | {err(ip)} |")
    if all((out / f"planning_test{t}{AVG_SUFFIX}" / "aggregate.json").exists() for t in TESTS):
        lines.append(f"\n#### Arm: planner + AIBVS with depth_estimate.frames = {AVG_FRAMES}, pixel noise\n")
        lines.append("| test | pixel_noise_px | converged | other outcomes | final true error p50 / max (px) |")
        lines.append("|---|---|---|---|---|")
        for t in TESTS:
            for p in load(out, f"planning_test{t}{AVG_SUFFIX}")["points"]:
                m = p["metrics"]["final_error_px"]
                others = ", ".join(f"{k} {n}" for k, n in p["statuses"].items()
                                   if k not in ("converged", "invalid")) or "-"
                lines.append(f"| {t} | {p['values']['pixel_noise_px']:g} | {p['converged']}/{p['valid']} | {others} "
                             f"| {fmt(m['p50'], 2)} / {fmt(m['max'], 2)} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vservo", default=str(ROOT / "build/app/vservo"))
    ap.add_argument("--out", default="/tmp/vservo-robustness", type=Path)
    ap.add_argument("--figures", default=ROOT / "docs/figures/robustness", type=Path)
    ap.add_argument("--i4r-runs", type=int, default=100)
    ap.add_argument("--arm-runs", type=int, default=50, help="runs per point of the arm start-pose sweeps")
    ap.add_argument("--arm-noise-runs", type=int, default=20,
                    help="runs per point of the arm pixel-noise and intrinsics sweeps")
    ap.add_argument("--processes", type=int, default=os.cpu_count() or 1,
                    help="shards run side by side for the planning sweeps (default: the number of cores)")
    ap.add_argument("--only", nargs="*", help="run only these sweeps (names as in OUT/)")
    ap.add_argument("--plot-only", action="store_true", help="draw from the aggregate.json files already in OUT")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    timings_path = args.out / "timings.json"
    timings = json.loads(timings_path.read_text()) if timings_path.exists() else {}

    todo = [(n, "i4r_paper_noise02.yaml", args.i4r_runs, g, False) for n, g, _ in I4R_SWEEPS]
    for suffix, grid, _, _, _ in ARM_SWEEPS:
        runs = args.arm_runs if suffix == "" else args.arm_noise_runs
        for t in TESTS:
            todo.append((f"planning_test{t}{suffix}", f"planning_test{t}.yaml", runs, grid, True))
            todo.append((f"arm_ibvs_test{t}{suffix}", f"arm_ibvs_test{t}.yaml", runs, grid, False))
    for t in TESTS:  # the same planning tests with averaged depth images (a copy of the file)
        text = (ROOT / "scenarios" / f"planning_test{t}.yaml").read_text()
        head, sep, tail = text.partition("\ndepth_estimate:")
        line_end = tail.index("\n")
        copy = args.out / "scenarios" / f"planning_test{t}_frames{AVG_FRAMES}.yaml"
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_text(head + sep + tail[:line_end] + f"\n  frames: {AVG_FRAMES}" + tail[line_end:])
        todo.append((f"planning_test{t}{AVG_SUFFIX}", str(copy), args.arm_noise_runs, ARM_SWEEPS[1][1], True))
    if not args.plot_only:
        for name, scen, runs, grid, planning in todo:
            if args.only and name not in args.only:
                continue
            dt = sweep(args.vservo, args.out, name, scen, runs, grid, args.processes, planning)
            agg = load(args.out, name)
            timings[name] = {"wall_s": round(dt, 1), "runs": agg["total_runs"],
                             "processes": args.processes if planning else 1}
            print(f"  {name}: {agg['total_runs']} runs in {dt:.1f} s", flush=True)
            timings_path.write_text(json.dumps(timings, indent=2) + "\n")

    have = lambda names: all((args.out / n / "aggregate.json").exists() for n in names)  # noqa: E731
    if have(["i4r_noise"]):
        plot_i4r(args.out, args.figures, ["i4r_noise"], "i4r_noise.png",
                 f"I4R against edge noise (i4r_paper_noise02 task, both rods, tail = last 5 s of 15 s; squares: "
                 f"the paper's Table II)", paper=True)
    calib = ["i4r_kin_mm", "i4r_kin_deg", "i4r_intrinsics", "i4r_camera_pose", "i4r_all"]
    if have(calib):
        plot_i4r(args.out, args.figures, calib, "i4r_calibration.png",
                 "I4R against calibration errors of the controller's model (0.2 deg of edge noise)")
    wide = ["i4r_kin_mm_wide", "i4r_kin_deg_wide", "i4r_intrinsics_wide", "i4r_camera_pose_wide", "i4r_start"]
    if have(wide):
        plot_i4r(args.out, args.figures, wide, "i4r_calibration_wide.png",
                 "I4R: larger calibration errors and start offsets (0.2 deg of edge noise)")
    for suffix, _, xlabel, file, title in ARM_SWEEPS:
        if have([f"{k}_test{t}{suffix}" for t in TESTS for k in ("planning", "arm_ibvs")]):
            plot_arm(args.out, args.figures, suffix, xlabel, file, title)
    (args.out / "tables.md").write_text(tables(args.out))
    print(f"wrote {args.out / 'tables.md'}")
    for name, t in timings.items():
        print(f"  {name}: {t['runs']} runs, {t['wall_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
