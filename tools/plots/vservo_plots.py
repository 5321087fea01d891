#!/usr/bin/python3
"""Figures of vservo runs: the papers' plots, as PNG files next to summary.json.

    /usr/bin/python3 tools/plots/vservo_plots.py RESULT_DIR [RESULT_DIR ...]

RESULT_DIR is what `vservo run --out` wrote (summary.json, trajectory.csv); a folder holding
several such run folders (e.g. results/) is also accepted. The figures depend on summary.json's
"kind" (docs/report.md lists them):

  ibvs      image_paths.png, feature_error.png, camera_path.png, velocity.png
  i4r       edge_errors.png, cartesian_error.png, joint_angles.png, velocity.png
  arm_ibvs, planning
            feature_error.png, six_features.png (when the columns exist), image_paths.png,
            camera_path.png, velocity.png, joint_angles.png; with controller.type predictive
            also predictive.png (image margin measured and predicted, solve times against the
            frame period, IPOPT iterations; docs/predictive.md)
  other     timeseries.png: every numeric column against time

Units follow the column names (SI, _mm, _deg, _px). Uses Debian's python3-matplotlib (Agg, no
display). Importable: plot_run(run_dir) -> list of written paths.
Exit status: 0 written, 2 bad input (no summary.json/trajectory.csv, malformed file).
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

DPI = 110
STAGE_NAMES = {0: "IBVS", 1: "depth estimation", 2: "planning", 3: "plan execution", 4: "AIBVS",
               5: "predictive control"}
STAGE_COLOURS = {0: "#ffffff", 1: "#fde8c8", 2: "#e0e0e0", 3: "#d8ecf8", 4: "#e3f4dc"}


class InputError(Exception):
    """A result folder that cannot be plotted (missing or malformed file)."""


# ----------------------------------------------------------------------------- reading


def read_run(run_dir: Path) -> tuple[dict, dict[str, np.ndarray], list[str]]:
    """summary (dict), numeric columns (name -> float array; text columns are left out) and
    the text column 'step_status' if present (list of str)."""
    summary_path = run_dir / "summary.json"
    traj_path = run_dir / "trajectory.csv"
    if not summary_path.is_file():
        raise InputError(f"{run_dir}: no summary.json (not a result folder of `vservo run`)")
    if not traj_path.is_file():
        raise InputError(f"{run_dir}: no trajectory.csv")
    try:
        summary = json.loads(summary_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{summary_path}: malformed JSON: {e}") from None
    if not isinstance(summary, dict) or not isinstance(summary.get("kind"), str):
        raise InputError(f"{summary_path}: no \"kind\" field")
    with traj_path.open(newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise InputError(f"{traj_path}: no data rows")
    header = rows[0]
    data = rows[1:]
    cols: dict[str, np.ndarray] = {}
    status: list[str] = []
    for j, name in enumerate(header):
        values = [r[j] if j < len(r) else "nan" for r in data]
        if name == "step_status":
            status = values
            continue
        try:
            cols[name] = np.array([float(v) for v in values])
        except ValueError:
            continue  # a text column
    if "time_s" not in cols:
        raise InputError(f"{traj_path}: no time_s column")
    return summary, cols, status


# ----------------------------------------------------------------------------- helpers


def _save(fig, path: Path) -> Path:
    """Writes atomically (temporary file in the same folder, then rename)."""
    fd, tmp = tempfile.mkstemp(prefix="." + path.stem, suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=DPI)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _title(fig, summary: dict, what: str) -> None:
    fig.suptitle(f"{summary.get('scenario', '?')}: {what}  [{summary.get('status', '?')}]", fontsize=11)


def _numbered(cols: dict, prefix: str, suffix: str) -> list[str]:
    """Columns prefix1suffix, prefix2suffix, ... in order."""
    out = []
    i = 1
    while f"{prefix}{i}{suffix}" in cols:
        out.append(f"{prefix}{i}{suffix}")
        i += 1
    return out


def _positive(a: np.ndarray) -> np.ndarray:
    """For log axes: non-positive values become NaN (gaps, not errors)."""
    b = np.array(a, dtype=float)
    b[~(b > 0)] = np.nan
    return b


def _rotvec_to_matrix(r: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(r))
    if th < 1e-12:
        return np.eye(3)
    k = r / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def _shade_stages(ax, t: np.ndarray, stage: np.ndarray | None) -> None:
    """Background bands for the stages of an arm run (column 'stage')."""
    if stage is None or len(t) == 0:
        return
    seen = set()
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or stage[i] != stage[start]:
            code = int(stage[start]) if np.isfinite(stage[start]) else -1
            end = t[i] if i < len(t) else t[-1]
            label = STAGE_NAMES.get(code, f"stage {code}")
            ax.axvspan(t[start], end, color=STAGE_COLOURS.get(code, "#f0f0f0"), alpha=0.8, zorder=0,
                       label=None if label in seen else label)
            seen.add(label)
            start = i


def _camera_frustum(ax, R: np.ndarray, t: np.ndarray, size: float, colour: str) -> None:
    """A small pyramid for a camera with rotation R (camera axes in the world) at t."""
    c = np.array([[-1, -0.75, 1.5], [1, -0.75, 1.5], [1, 0.75, 1.5], [-1, 0.75, 1.5]]) * size * 0.5
    w = (R @ c.T).T + t
    for k in range(4):
        ax.plot(*zip(t, w[k]), color=colour, lw=0.8)
        ax.plot(*zip(w[k], w[(k + 1) % 4]), color=colour, lw=0.8)


def _equal_3d(ax, pts: np.ndarray) -> None:
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid = (lo + hi) / 2
    r = max(float((hi - lo).max()) / 2, 1e-3) * 1.1
    ax.set_xlim(mid[0] - r, mid[0] + r)
    ax.set_ylim(mid[1] - r, mid[1] + r)
    ax.set_zlim(mid[2] - r, mid[2] + r)
    try:
        ax.set_box_aspect((1, 1, 1))
    except AttributeError:
        pass


def is_planar(points, rel_tol: float = 1e-6) -> bool:
    """True for at least 3 finite points on one plane: the smallest singular value of the centred
    points is at most rel_tol times the largest (a few points in a line count as planar)."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[0] < 3 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        return False
    sv = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
    return bool(sv[-1] <= rel_tol * max(sv[0], 1e-300))


def _pose(g: dict | None, key: str) -> tuple[np.ndarray, np.ndarray] | None:
    if not g or key not in g:
        return None
    return np.array(g[key]["R"], dtype=float), np.array(g[key]["t_m"], dtype=float)


# ----------------------------------------------------------------------------- shared figures


def fig_image_paths(summary, cols, out: Path) -> Path | None:
    us = _numbered(cols, "u", "_px")
    vs = _numbered(cols, "v", "_px")
    if not us or len(us) != len(vs):
        return None
    g = summary.get("geometry") or {}
    cam = g.get("camera")
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    if cam:
        ax.add_patch(Rectangle((0, 0), cam["width_px"], cam["height_px"], fill=False, ec="black", lw=1.5,
                               label="image border"))
    desired = g.get("desired_px") or summary.get("desired_pixels")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (uc, vc) in enumerate(zip(us, vs)):
        u, v = cols[uc], cols[vc]
        ok = np.isfinite(u) & np.isfinite(v)
        if not ok.any():
            continue
        col = colours[i % len(colours)]
        ax.plot(u[ok], v[ok], color=col, lw=1.2, label=f"point {i + 1}")
        ax.plot(u[ok][0], v[ok][0], "o", color=col, ms=5)
        ax.plot(u[ok][-1], v[ok][-1], "s", color=col, ms=5, mfc="none")
        if desired and i < len(desired):
            ax.plot(desired[i][0], desired[i][1], "x", color="black", ms=8, mew=1.5)
    ax.plot([], [], "o", color="gray", label="start")
    ax.plot([], [], "s", color="gray", mfc="none", label="end")
    if desired:
        ax.plot([], [], "x", color="black", label="desired")
    if cam:
        m = 0.05 * max(cam["width_px"], cam["height_px"])
        ax.set_xlim(-m, cam["width_px"] + m)
        ax.set_ylim(cam["height_px"] + m, -m)
    else:
        ax.invert_yaxis()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    _title(fig, summary, "feature paths in the image")
    fig.tight_layout()
    return _save(fig, out / "image_paths.png")


def fig_velocity(summary, cols, out: Path, stage=None) -> Path | None:
    t = cols["time_s"]
    lin = [c for c in ("vx_m_s", "vy_m_s", "vz_m_s", "Vx_m_s", "Vy_m_s", "Vz_m_s") if c in cols]
    ang = [c for c in ("wx_rad_s", "wy_rad_s", "wz_rad_s", "Wx_rad_s", "Wy_rad_s", "Wz_rad_s") if c in cols]
    if not lin and not ang:
        return None
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
    for ax, names, unit in ((axes[0], lin, "m/s"), (axes[1], ang, "rad/s")):
        _shade_stages(ax, t, stage)
        for c in names:
            ax.plot(t, cols[c], lw=1.1, label=c.split("_")[0])
        ax.set_ylabel(f"camera twist ({unit})" if "vx_m_s" in cols else f"V ({unit})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=4, loc="best")
    axes[1].set_xlabel("time (s)")
    _title(fig, summary, "velocity profile" + (" and stages" if stage is not None else ""))
    fig.tight_layout()
    return _save(fig, out / "velocity.png")


def fig_camera_path(summary, cols, out: Path) -> Path | None:
    names = ("cam_x_m", "cam_y_m", "cam_z_m")
    if not all(n in cols for n in names):
        return None
    p = np.stack([cols[n] for n in names], axis=1)
    ok = np.all(np.isfinite(p), axis=1)
    if not ok.any():
        return None
    g = summary.get("geometry") or {}
    fig = plt.figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(p[ok, 0], p[ok, 1], p[ok, 2], color="C0", lw=1.5, label="camera path")
    ax.scatter(*p[ok][0], color="C2", s=30, label="start")
    ax.scatter(*p[ok][-1], color="C3", s=30, label="end")
    pts = [p[ok]]
    target = g.get("points_m") or g.get("target_points_m")
    if target:
        tp = np.array(target, dtype=float)
        # the points, numbered; the outline only for a planar target, in the file's order (joining
        # the points of a 3D target in order draws edges it does not have: a bow-tie for a pyramid)
        ax.scatter(tp[:, 0], tp[:, 1], tp[:, 2], color="black", s=14, depthshade=False,
                   label="target" if not is_planar(tp) else None)
        for k, q in enumerate(tp):
            ax.text(q[0], q[1], q[2], f" {k + 1}", fontsize=7, color="black")
        if is_planar(tp):
            loop = np.vstack([tp, tp[:1]])
            ax.plot(loop[:, 0], loop[:, 1], loop[:, 2], color="black", lw=1.5, label="target")
        pts.append(tp)
    span = float(np.ptp(np.vstack(pts), axis=0).max()) or 0.1
    rc = ("cam_rx_rad", "cam_ry_rad", "cam_rz_rad")
    if all(n in cols for n in rc):
        idx = np.flatnonzero(ok)
        for i in (idx[0], idx[-1]):
            R = _rotvec_to_matrix(np.array([cols[n][i] for n in rc]))
            _camera_frustum(ax, R, p[i], 0.12 * span, "C2" if i == idx[0] else "C3")
    desired = _pose(g, "oMc_desired") or _pose(g, "bMc_desired")
    if desired:
        _camera_frustum(ax, desired[0], desired[1], 0.12 * span, "gray")
        ax.scatter(*desired[1], color="gray", marker="x", s=30, label="desired")
        pts.append(desired[1][None, :])
    ws = g.get("workspace")
    if ws:
        _draw_workspace(ax, ws)
        c = np.array(ws["centre_m"], dtype=float)
        r = float(ws["radius_max_m"])
        pts.append(np.array([c - r, c + r]))
    _equal_3d(ax, np.vstack(pts))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=8, loc="upper left")
    frame = g.get("frame", "world frame").split(",")[0]
    _title(fig, summary, f"camera path ({frame})")
    fig.tight_layout()
    return _save(fig, out / "camera_path.png")


def _draw_workspace(ax, ws: dict) -> None:
    """Wireframe of eq 18's region: R <= R_max, elevation and azimuth within their bounds."""
    c = np.array(ws["centre_m"], dtype=float)
    r = float(ws["radius_max_m"])
    el = np.linspace(ws.get("elevation_min_rad", 0.0), ws.get("elevation_max_rad", math.pi / 2), 12)
    az = np.linspace(ws.get("azimuth_min_rad", -math.pi), ws.get("azimuth_max_rad", math.pi), 25)
    A, E = np.meshgrid(az, el)
    x = c[0] + r * np.cos(E) * np.cos(A)
    y = c[1] + r * np.cos(E) * np.sin(A)
    z = c[2] + r * np.sin(E)
    ax.plot_wireframe(x, y, z, color="gray", lw=0.3, alpha=0.5)
    ax.plot([], [], color="gray", lw=0.5, label="workspace")


# ----------------------------------------------------------------------------- per kind


def plots_ibvs(summary, cols, status, out: Path) -> list[Path]:
    t = cols["time_s"]
    files = [fig_image_paths(summary, cols, out)]
    fig, ax = plt.subplots(figsize=(7, 4))
    if "feature_error" in cols:
        ax.semilogy(t, _positive(cols["feature_error"]), lw=1.5, label="|s - s*| (normalised)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|s - s*|")
    ax.grid(alpha=0.3, which="both")
    if "feature_error_px_max" in cols:
        ax2 = ax.twinx()
        ax2.semilogy(t, _positive(cols["feature_error_px_max"]), color="C1", lw=1.0, ls="--",
                     label="largest point error (px)")
        ax2.set_ylabel("px")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=8)
    _title(fig, summary, "feature error")
    fig.tight_layout()
    files.append(_save(fig, out / "feature_error.png"))
    files.append(fig_camera_path(summary, cols, out))
    files.append(fig_velocity(summary, cols, out))
    return [f for f in files if f]


def plots_i4r(summary, cols, status, out: Path) -> list[Path]:
    t = cols["time_s"]
    files = []
    edges = [c for c in cols if c.startswith("eTe_")]
    if edges:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        cmap = plt.get_cmap("tab20")
        for k, c in enumerate(edges):
            label = c[4:].replace("leg", "leg ").replace("_rod", ", rod ").replace("_edge", ", edge ")
            ax.semilogy(t, _positive(cols[c]), lw=0.9, color=cmap(k % 20), label=label)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(r"$e_{ij}^T e_{ij}$")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6, ncol=2 if len(edges) > 8 else 1, loc="upper right")
        _title(fig, summary, f"per-edge error ({len(edges)} edges)")
        fig.tight_layout()
        files.append(_save(fig, out / "edge_errors.png"))
    if all(c in cols for c in ("ex_mm", "ey_mm", "ez_mm", "etheta_deg")):
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
        for c, lab in (("ex_mm", "x"), ("ey_mm", "y"), ("ez_mm", "z")):
            axes[0].plot(t, cols[c], lw=1.1, label=lab)
        axes[0].set_ylabel("position error (mm)")
        axes[1].plot(t, cols["etheta_deg"], lw=1.1, color="C3", label=r"$\theta$")
        axes[1].set_ylabel("orientation error (deg)")
        axes[1].set_xlabel("time (s)")
        tail = summary.get("tail")
        for ax in axes:
            ax.grid(alpha=0.3)
            if tail and tail.get("start_s", 0) > 0:
                ax.axvspan(tail["start_s"], tail["end_s"], color="#eeeeee", zorder=0,
                           label="tail (Table II)" if ax is axes[0] else None)
            ax.legend(fontsize=8, ncol=4)
        _title(fig, summary, "Cartesian error")
        fig.tight_layout()
        files.append(_save(fig, out / "cartesian_error.png"))
    qs = _numbered(cols, "q", "_rad")
    if qs:
        files.append(_joint_figure(summary, cols, qs, out))
    files.append(fig_velocity(summary, cols, out))
    return [f for f in files if f]


def _joint_limits(summary) -> list[tuple[float, float]] | None:
    g = summary.get("geometry") or {}
    if "joint_range_rad" in g:  # i4r: one range for every joint
        lo, hi = g["joint_range_rad"]
        return [(lo, hi)] * 4
    if "dh" in g:
        return [(j["q_min_rad"], j["q_max_rad"]) for j in g["dh"]]
    return None


def _joint_figure(summary, cols, qs, out: Path, stage=None) -> Path:
    t = cols["time_s"]
    limits = _joint_limits(summary)
    n = len(qs)
    ncol = 2 if n > 3 else 1
    nrow = math.ceil(n / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(7.5, 1.7 * nrow + 1), sharex=True, squeeze=False)
    for k, c in enumerate(qs):
        ax = axes[k // ncol][k % ncol]
        _shade_stages(ax, t, stage)
        ax.plot(t, np.degrees(cols[c]), lw=1.2, color="C0")
        if limits and k < len(limits):
            lo, hi = np.degrees(limits[k][0]), np.degrees(limits[k][1])
            ax.axhline(lo, color="C3", ls="--", lw=1)
            ax.axhline(hi, color="C3", ls="--", lw=1)
            y = np.degrees(cols[c][np.isfinite(cols[c])])
            if len(y):
                pad = 0.1 * (hi - lo)
                ax.set_ylim(min(lo, y.min()) - pad, max(hi, y.max()) + pad)
        ax.set_ylabel(f"q{k + 1} (deg)")
        ax.grid(alpha=0.3)
    for k in range(n, nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    _title(fig, summary, "joint angles" + (" and their limits (dashed)" if limits else ""))
    fig.tight_layout()
    return _save(fig, out / "joint_angles.png")


SIX = ("e_xc", "e_yc", "e_pz", "e_thx_rad", "e_thy_rad", "e_thz_rad")


def plots_arm(summary, cols, status, out: Path) -> list[Path]:
    t = cols["time_s"]
    stage = cols.get("stage")
    files = []
    errs = _numbered(cols, "err", "_px")
    if errs or "feature_error" in cols:
        fig, ax = plt.subplots(figsize=(7, 4))
        _shade_stages(ax, t, stage)
        for i, c in enumerate(errs):
            ax.semilogy(t, _positive(cols[c]), lw=1.1, label=f"point {i + 1}")
        if not errs:
            ax.semilogy(t, _positive(cols["feature_error"]), lw=1.1, label="|s - s*|")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("feature position error (px)" if errs else "|s - s*|")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, ncol=3)
        _title(fig, summary, "feature position error")
        fig.tight_layout()
        files.append(_save(fig, out / "feature_error.png"))
    six = [c for c in SIX if c in cols]
    if six:
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
        for c in six:
            ax = axes[1] if c.endswith("_rad") else axes[0]
            ax.plot(t, cols[c], lw=1.1, label=c.replace("_rad", ""))
        axes[0].set_ylabel("x_c, y_c, p_z error")
        axes[1].set_ylabel("angle error (rad)")
        axes[1].set_xlabel("time (s)")
        for ax in axes:
            _shade_stages(ax, t, None)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, ncol=3)
        _title(fig, summary, "the six selected features' error")
        fig.tight_layout()
        files.append(_save(fig, out / "six_features.png"))
    files.append(fig_image_paths(summary, cols, out))
    files.append(fig_camera_path(summary, cols, out))
    files.append(fig_velocity(summary, cols, out, stage=stage))
    qs = _numbered(cols, "q", "_rad")
    if qs:
        files.append(_joint_figure(summary, cols, qs, out, stage=stage))
    if summary.get("controller") == "predictive" and "mpc_solve_ms" in cols:
        files.append(fig_predictive(summary, cols, out))
    return [f for f in files if f]


def fig_predictive(summary, cols, out: Path) -> Path:
    """The predictive controller's frames: image margin (measured, and the smallest predicted
    along each solve's horizon), solve wall time against the camera period, IPOPT iterations."""
    t = cols["time_s"]
    frames = np.isfinite(cols["frame"]) if "frame" in cols else np.ones_like(t, dtype=bool)
    fig, axes = plt.subplots(3, 1, figsize=(7, 6.6), sharex=True)
    ax = axes[0]
    ax.plot(t[frames], cols["image_margin_px"][frames], lw=1.1, label="measured")
    ax.plot(t, cols["mpc_min_image_margin_px"], ".", ms=2, label="predicted (smallest along the horizon)")
    margin = summary.get("predictive", {}).get("visibility_margin_px")
    if margin is not None:
        ax.axhline(margin, color="k", lw=0.8, ls="--", label=f"visibility margin {margin:g} px")
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set_ylabel("image margin (px)")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.semilogy(t, _positive(cols["mpc_solve_ms"]), ".", ms=2)
    fps = summary.get("camera_fps")
    if fps:
        ax.axhline(1e3 / fps, color="r", lw=0.8, label=f"frame period {1e3 / fps:.1f} ms")
        ax.legend(fontsize=8)
    ax.set_ylabel("solve wall time (ms)")
    ax = axes[2]
    ax.plot(t, cols["mpc_iterations"], ".", ms=2)
    ax.set_ylabel("IPOPT iterations")
    ax.set_xlabel("time (s)")
    for a in axes:
        a.grid(alpha=0.3, which="both")
    _title(fig, summary, "visual predictive control")
    fig.tight_layout()
    return _save(fig, out / "predictive.png")


def plots_generic(summary, cols, status, out: Path) -> list[Path]:
    """A kind this module does not know: every numeric, non-constant column against time."""
    t = cols["time_s"]
    names = [c for c in cols if c not in ("time_s", "iteration", "frame")
             and np.isfinite(cols[c]).any() and np.nanmax(cols[c]) != np.nanmin(cols[c])][:24]
    if not names:
        return []
    ncol = 3
    nrow = math.ceil(len(names) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(10, 1.8 * nrow + 0.8), sharex=True, squeeze=False)
    for k, c in enumerate(names):
        ax = axes[k // ncol][k % ncol]
        ax.plot(t, cols[c], lw=1)
        ax.set_title(c, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for k in range(len(names), nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    _title(fig, summary, f"time series (kind '{summary.get('kind')}')")
    fig.tight_layout()
    return [_save(fig, out / "timeseries.png")]


def _hexapod_figure_3d(summary, cols, out: Path) -> Path | None:
    """The hexapod at the start, the goal and where it ended, with the camera and the platform
    origin's path (base frame)."""
    g = summary.get("geometry") or {}
    need = ("base_points_m", "platform_points_m", "bMp_start", "bMp_goal", "cMb")
    if not all(k in g for k in need) or not all(c in cols for c in ("x_m", "y_m", "z_m", "rx_deg", "ry_deg", "rz_deg")):
        return None
    base = np.array(g["base_points_m"], dtype=float)
    plat = np.array(g["platform_points_m"], dtype=float)

    def pose(block):
        return np.array(block["R"], dtype=float), np.array(block["t_m"], dtype=float)

    fin = np.isfinite(cols["x_m"])
    last = int(np.nonzero(fin)[0][-1]) if fin.any() else None
    poses = [("start", *pose(g["bMp_start"]), "C0", "--"), ("goal", *pose(g["bMp_goal"]), "C2", ":")]
    if last is not None:
        r = np.radians([cols["rx_deg"][last], cols["ry_deg"][last], cols["rz_deg"][last]])
        t = np.array([cols["x_m"][last], cols["y_m"][last], cols["z_m"][last]])
        poses.append(("end", _rotvec_to_matrix(r), t, "C3", "-"))
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(111, projection="3d")
    loop = list(range(6)) + [0]
    ax.plot(base[loop, 0], base[loop, 1], base[loop, 2], color="0.3", lw=2, label="base joints")
    for name, R, t, colour, style in poses:
        p = (R @ plat.T).T + t
        ax.plot(p[loop, 0], p[loop, 1], p[loop, 2], color=colour, lw=2, ls=style, label=f"platform ({name})")
        for i in range(6):
            ax.plot([base[i, 0], p[i, 0]], [base[i, 1], p[i, 1]], [base[i, 2], p[i, 2]], color=colour, lw=1,
                    ls=style, alpha=0.8)
    ax.plot(cols["x_m"][fin], cols["y_m"][fin], cols["z_m"][fin], color="k", lw=1, label="platform origin path")
    cR, ct = pose(g["cMb"])
    cam = -cR.T @ ct  # the camera centre in the base frame
    axis = cR.T @ np.array([0.0, 0.0, 0.25])
    ax.scatter([cam[0]], [cam[1]], [cam[2]], color="C1", s=30, label="camera")
    ax.quiver(cam[0], cam[1], cam[2], axis[0], axis[1], axis[2], color="C1")
    for i in range(6):
        ax.text(base[i, 0], base[i, 1], base[i, 2] - 0.05, str(i + 1), fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    span = max(np.ptp(base[:, 0]), np.ptp(base[:, 1]), 1.0)
    ax.set_xlim(-span / 2, span / 2)
    ax.set_ylim(-span / 2, span / 2)
    ax.set_zlim(min(0.0, cam[2]) - 0.05, span)
    ax.legend(fontsize=7, loc="upper left")
    legs = summary.get("legs_observed")
    _title(fig, summary, f"the hexapod (legs observed: {', '.join(str(k) for k in legs) if legs else '?'})")
    fig.tight_layout()
    return _save(fig, out / "hexapod_3d.png")


def plots_hexapod(summary, cols, status, out: Path) -> list[Path]:
    t = cols["time_s"]
    files = []
    if all(c in cols for c in ("ex_mm", "ey_mm", "ez_mm", "erot_deg", "feature_error")):
        fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        axes[0].semilogy(t, _positive(cols["feature_error"]), lw=1.2, label="|e| of the law")
        axes[0].set_ylabel("|e|")
        for c, lab in (("ex_mm", "x"), ("ey_mm", "y"), ("ez_mm", "z")):
            axes[1].plot(t, cols[c], lw=1.1, label=lab)
        axes[1].set_ylabel("position error (mm)")
        axes[2].plot(t, cols["erot_deg"], lw=1.1, color="C3", label="rotation angle")
        axes[2].set_ylabel("rotation error (deg)")
        axes[2].set_xlabel("time (s)")
        tail = summary.get("tail")
        for ax in axes:
            ax.grid(alpha=0.3, which="both")
            if tail and tail.get("start_s", 0) > 0 and ax is not axes[0]:
                ax.axvspan(tail["start_s"], tail["end_s"], color="#eeeeee", zorder=0)
            ax.legend(fontsize=8, ncol=3)
        _title(fig, summary, "platform error (against the truth) and the law's error")
        fig.tight_layout()
        files.append(_save(fig, out / "cartesian_error.png"))
    if "sigma_min" in cols and np.isfinite(cols["sigma_min"]).any():
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.semilogy(t, _positive(cols["sigma_min"]), lw=1.3, label=r"$\sigma_{min}$ of the stacked matrix")
        hr = summary.get("hidden_robot") or {}
        if hr.get("min_sigma_threshold"):
            ax.axhline(hr["min_sigma_threshold"], color="C3", ls="--", lw=1, label="controller.min_sigma (stop)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(r"$\sigma_{min}$")
        ax.grid(alpha=0.3, which="both")
        if "condition" in cols:
            ax2 = ax.twinx()
            ax2.semilogy(t, _positive(cols["condition"]), color="C1", lw=1.0, ls=":", label="condition")
            ax2.set_ylabel("condition")
            h1, l1 = ax.get_legend_handles_labels()
            h2, l2 = ax2.get_legend_handles_labels()
            ax.legend(h1 + h2, l1 + l2, fontsize=8)
        else:
            ax.legend(fontsize=8)
        _title(fig, summary, "the hidden robot's conditioning")
        fig.tight_layout()
        files.append(_save(fig, out / "hidden_robot.png"))
    qs = _numbered(cols, "q", "_m")
    if qs:
        fig, ax = plt.subplots(figsize=(7, 4))
        for k, c in enumerate(qs):
            ax.plot(t, np.asarray(cols[c]) * 1e3, lw=1.1, label=f"leg {k + 1}")
        stroke = (summary.get("geometry") or {}).get("stroke_m")
        if stroke:
            for v in stroke:
                ax.axhline(v * 1e3, color="k", ls="--", lw=0.8)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("leg length (mm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=3)
        _title(fig, summary, "leg lengths (dashed: the stroke)")
        fig.tight_layout()
        files.append(_save(fig, out / "leg_lengths.png"))
    files.append(_hexapod_figure_3d(summary, cols, out))
    files.append(fig_velocity(summary, cols, out))
    return [f for f in files if f]


PLOTTERS = {"ibvs": plots_ibvs, "i4r": plots_i4r, "hexapod": plots_hexapod, "arm_ibvs": plots_arm, "planning": plots_arm}


def plot_run(run_dir) -> list[Path]:
    """Writes the figures of one run folder; returns their paths. Raises InputError."""
    run_dir = Path(run_dir)
    summary, cols, status = read_run(run_dir)
    plotter = PLOTTERS.get(summary["kind"], plots_generic)
    return plotter(summary, cols, status, run_dir)


def run_dirs(path: Path) -> list[Path]:
    """path itself if it is a run folder, else its sub-folders that hold a summary.json."""
    if (path / "summary.json").is_file():
        return [path]
    if not path.is_dir():
        raise InputError(f"{path}: no such folder")
    found = sorted(p.parent for p in path.glob("*/summary.json"))
    if not found:
        raise InputError(f"{path}: no summary.json in it or in its sub-folders")
    return found


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    try:
        dirs = [d for a in argv for d in run_dirs(Path(a))]
    except InputError as e:
        print(f"vservo_plots: {e}", file=sys.stderr)
        return 2
    bad = 0
    for d in dirs:
        try:
            files = plot_run(d)
            print(f"{d}: {len(files)} figures ({', '.join(f.name for f in files)})")
        except InputError as e:
            print(f"vservo_plots: {e}", file=sys.stderr)
            bad += 1
    return 2 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
