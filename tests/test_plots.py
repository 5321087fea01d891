#!/usr/bin/python3
"""Tests of tools/plots/vservo_plots.py: the figures of real runs exist and show something.

Runs vservo (VSERVO_CLI) on shipped scenarios into a temporary folder, plots them and checks that
every expected PNG is written, is a real picture (not blank: enough non-white pixels and
colours) and that bad input is refused with exit status 2. Synthetic runs cover the arm kinds
(columns of src/simulation/arm_run_common.cpp) and a kind the module does not know.

    VSERVO_CLI=build/app/vservo /usr/bin/python3 tests/test_plots.py
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools" / "plots"))
import vservo_plots  # noqa: E402
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402

CLI = os.environ.get("VSERVO_CLI", str(ROOT / "build" / "app" / "vservo"))
SCRIPT = ROOT / "tools" / "plots" / "vservo_plots.py"


def run_scenario(name: str, out: Path) -> Path:
    d = out / name
    r = subprocess.run([CLI, "run", str(ROOT / "scenarios" / f"{name}.yaml"), "--out", str(d), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    return d


def picture_stats(path: Path) -> tuple[float, int]:
    """Share of non-white pixels and number of distinct colours."""
    img = mpimg.imread(path)[:, :, :3]
    q = (img * 255).astype(np.uint8).reshape(-1, 3)
    ink = float(np.mean(np.any(q < 245, axis=1)))
    colours = len(np.unique(q[:: max(1, len(q) // 50000)], axis=0))
    return ink, colours


class PlotsOfRealRuns(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="vservo-plots-")
        cls.dir = Path(cls.tmp.name)
        for name in ("ibvs_4pts", "i4r_paper_noise02", "i4r_paper_pixel_one_rod"):
            run_scenario(name, cls.dir)
        r = subprocess.run(["/usr/bin/python3", str(SCRIPT), str(cls.dir)], capture_output=True, text=True)
        cls.cli = r

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def assertPictures(self, run: str, names: list[str]):
        for n in names:
            p = self.dir / run / n
            self.assertTrue(p.is_file(), f"{p} missing; plotting said: {self.cli.stdout} {self.cli.stderr}")
            self.assertGreater(p.stat().st_size, 10_000, p)
            ink, colours = picture_stats(p)
            self.assertGreater(ink, 0.03, f"{p}: nearly blank ({ink:.3f} non-white)")
            self.assertGreater(colours, 20, f"{p}: only {colours} colours")

    def test_cli_plots_every_run_of_a_results_folder(self):
        self.assertEqual(self.cli.returncode, 0, self.cli.stderr)
        self.assertEqual(self.cli.stdout.count("figures"), 3, self.cli.stdout)

    def test_ibvs_figures(self):
        self.assertPictures("ibvs_4pts", ["image_paths.png", "feature_error.png", "camera_path.png", "velocity.png"])

    def test_i4r_figures(self):
        self.assertPictures("i4r_paper_noise02", ["edge_errors.png", "cartesian_error.png", "joint_angles.png"])

    def test_i4r_run_ending_in_nan_rows_still_plots(self):
        self.assertPictures("i4r_paper_pixel_one_rod", ["edge_errors.png", "cartesian_error.png", "joint_angles.png"])

    def test_edge_errors_have_one_curve_per_edge(self):
        summary, cols, _ = vservo_plots.read_run(self.dir / "i4r_paper_noise02")
        edges = [c for c in cols if c.startswith("eTe_")]
        self.assertEqual(len(edges), 16)  # 4 legs x 2 rods x 2 edges
        self.assertEqual(summary["kind"], "i4r")


def synthetic_run(d: Path, kind: str, n: int = 120) -> Path:
    """A run folder with the arm runs' columns (src/simulation/arm_run_common.cpp)."""
    d.mkdir(parents=True)
    t = np.linspace(0, 3, n)
    cols = {"time_s": t, "stage": np.where(t < 1, 1, np.where(t < 1.2, 2, 3)), "frame": np.arange(n)}
    for i in range(1, 5):
        cols[f"u{i}_px"] = 320 + 100 * math.cos(i) * np.exp(-t)
        cols[f"v{i}_px"] = 240 + 100 * math.sin(i) * np.exp(-t)
    for i in range(1, 5):
        cols[f"err{i}_px"] = 50 * np.exp(-2 * t) + 1e-6
    cols["feature_error"] = 0.1 * np.exp(-2 * t)
    cols["cam_x_m"], cols["cam_y_m"], cols["cam_z_m"] = 0.4 + 0.1 * t, 0.1 * np.sin(t), 0.6 - 0.05 * t
    cols["cam_rx_rad"], cols["cam_ry_rad"], cols["cam_rz_rad"] = np.pi + 0 * t, 0.1 * t, 0 * t
    for i in range(1, 7):
        cols[f"q{i}_rad"] = 0.2 * i * np.cos(t)
    for c in ("vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"):
        cols[c] = np.gradient(cols["cam_x_m"], t) * (1 + len(c) % 3)
    for c in vservo_plots.SIX:
        cols[c] = 0.2 * np.exp(-t) * (1 + len(c) % 4)
    names = list(cols)
    rows = [",".join(f"{cols[c][k]:.9g}" for c in names) + ",ok" for k in range(n)]
    (d / "trajectory.csv").write_text(",".join(names) + ",step_status\n" + "\n".join(rows) + "\n")
    geometry = {
        "frame": "base b, metres, radians",
        "camera": {"fx_px": 800, "fy_px": 800, "u0_px": 320, "v0_px": 240, "width_px": 640, "height_px": 480},
        "dh": [{"theta_offset_rad": 0, "d_m": 0.3, "a_m": 0.1, "alpha_rad": -1.57, "q_min_rad": -2.5,
                "q_max_rad": 2.5, "qdot_max_rad_s": 3}] * 6,
        "target_points_m": [[0.5, -0.05, 0], [0.6, -0.05, 0], [0.6, 0.05, 0], [0.5, 0.05, 0]],
        "workspace": {"centre_m": [0, 0, 0], "radius_max_m": 0.9, "elevation_min_rad": 0,
                      "elevation_max_rad": 1.57, "azimuth_min_rad": -3.14, "azimuth_max_rad": 3.14},
    }
    (d / "summary.json").write_text(json.dumps({"kind": kind, "scenario": d.name, "status": "converged",
                                                "geometry": geometry,
                                                "desired_pixels": [[300, 200], [340, 200], [340, 280], [300, 280]]}))
    return d


class PlotsOfOtherKinds(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="vservo-plots-kinds-")
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_planning_run_has_the_papers_figures(self):
        d = synthetic_run(self.dir / "planning_run", "planning")
        names = sorted(p.name for p in vservo_plots.plot_run(d))
        self.assertEqual(names, sorted(["feature_error.png", "six_features.png", "image_paths.png", "camera_path.png",
                                        "velocity.png", "joint_angles.png"]))
        for n in names:
            ink, colours = picture_stats(d / n)
            self.assertGreater(ink, 0.03, n)

    def test_unknown_kind_gets_a_generic_time_series(self):
        d = synthetic_run(self.dir / "future", "kind_from_the_future")
        files = vservo_plots.plot_run(d)
        self.assertEqual([p.name for p in files], ["timeseries.png"])
        ink, colours = picture_stats(files[0])
        self.assertGreater(ink, 0.05)


class BadInput(unittest.TestCase):
    def run_cli(self, *args):
        return subprocess.run(["/usr/bin/python3", str(SCRIPT), *args], capture_output=True, text=True)

    def test_missing_folder_is_exit_2(self):
        r = self.run_cli("/nonexistent/vservo/results")
        self.assertEqual(r.returncode, 2)
        self.assertIn("no such folder", r.stderr)

    def test_malformed_summary_is_exit_2_and_writes_no_figure(self):
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp) / "run"
            d.mkdir()
            (d / "summary.json").write_text("{\"kind\": ")
            (d / "trajectory.csv").write_text("time_s,x\n0,1\n")
            r = self.run_cli(str(d))
            self.assertEqual(r.returncode, 2)
            self.assertIn("malformed JSON", r.stderr)
            self.assertEqual(sorted(p.name for p in d.iterdir()), ["summary.json", "trajectory.csv"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
