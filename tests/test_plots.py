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
import matplotlib.pyplot as plt  # noqa: E402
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
        for name in ("ibvs_4pts", "i4r_paper_noise02", "i4r_paper_pixel_one_rod", "arm_ibvs_test3",
                     "hexapod_three_legs_singular"):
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
        self.assertEqual(self.cli.stdout.count("figures"), 5, self.cli.stdout)

    def test_ibvs_figures(self):
        self.assertPictures("ibvs_4pts", ["image_paths.png", "feature_error.png", "camera_path.png", "velocity.png"])

    def test_i4r_figures(self):
        self.assertPictures("i4r_paper_noise02", ["edge_errors.png", "cartesian_error.png", "joint_angles.png"])

    def test_hexapod_figures_and_the_value_that_stopped_the_run(self):
        self.assertPictures("hexapod_three_legs_singular",
                            ["cartesian_error.png", "hidden_robot.png", "leg_lengths.png", "hexapod_3d.png", "velocity.png"])
        summary, cols, _ = vservo_plots.read_run(self.dir / "hexapod_three_legs_singular")
        sigma = cols["sigma_min"][np.isfinite(cols["sigma_min"])]
        # the run stopped because sigma_min fell below controller.min_sigma: the trajectory shows it
        self.assertLess(sigma.min(), summary["hidden_robot"]["min_sigma_threshold"])
        self.assertEqual(summary["last_step_status"], "singular")

    def test_i4r_run_ending_in_nan_rows_still_plots(self):
        self.assertPictures("i4r_paper_pixel_one_rod", ["edge_errors.png", "cartesian_error.png", "joint_angles.png"])

    def test_arm_run_writes_the_geometry_its_figures_use(self):
        # a real arm run (it ends at joint 5's limit): summary.json has the geometry block the
        # figures and the report draw from, and every arm figure is written
        summary, cols, _ = vservo_plots.read_run(self.dir / "arm_ibvs_test3")
        g = summary.get("geometry") or {}
        for key in ("dh", "camera", "target_points_m", "workspace", "bMc_start", "bMc_desired", "eMc"):
            self.assertIn(key, g)
        self.assertEqual(len(g["dh"]), 6)
        self.assertTrue(vservo_plots.is_planar(g["target_points_m"]))
        self.assertPictures("arm_ibvs_test3", ["feature_error.png", "image_paths.png", "camera_path.png",
                                               "velocity.png", "joint_angles.png"])

    def test_edge_errors_have_one_curve_per_edge(self):
        summary, cols, _ = vservo_plots.read_run(self.dir / "i4r_paper_noise02")
        edges = [c for c in cols if c.startswith("eTe_")]
        self.assertEqual(len(edges), 16)  # 4 legs x 2 rods x 2 edges
        self.assertEqual(summary["kind"], "i4r")


def synthetic_run(d: Path, kind: str, n: int = 120, target=None) -> Path:
    """A run folder with the arm runs' columns (src/simulation/arm_run_common.cpp); `target`
    replaces the geometry's target points (a 10 cm square at z = 0 by default)."""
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
        "target_points_m": target or [[0.5, -0.05, 0], [0.6, -0.05, 0], [0.6, 0.05, 0], [0.5, 0.05, 0]],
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


def camera_path_figure(d: Path):
    """fig_camera_path on the run in d (what plot_run draws as camera_path.png), its figure kept
    open: returns its 3D axes."""
    kept = {}
    save = vservo_plots._save
    vservo_plots._save = lambda fig, path: kept.setdefault("fig", fig) and path
    try:
        summary, cols, _ = vservo_plots.read_run(d)
        vservo_plots.fig_camera_path(summary, cols, d)
    finally:
        vservo_plots._save = save
    return kept["fig"].axes[0]


def closed_target_polygons(ax, target) -> list[np.ndarray]:
    """The lines of `ax` that close on themselves through target points only."""
    tp = np.asarray(target, dtype=float)
    found = []
    for line in ax.lines:
        xyz = np.array(line.get_data_3d(), dtype=float).T
        if len(xyz) < 4 or not np.allclose(xyz[0], xyz[-1]):
            continue
        if all(np.min(np.linalg.norm(tp - q, axis=1)) < 1e-12 for q in xyz):
            found.append(xyz)
    return found


def drawn_points(ax) -> np.ndarray:
    """Every point of the scatter collections of `ax` (x, y, z rows)."""
    pts = [np.array(c._offsets3d, dtype=float).T for c in ax.collections if hasattr(c, "_offsets3d")]
    return np.vstack(pts) if pts else np.zeros((0, 3))


class CameraPathTarget(unittest.TestCase):
    """camera_path.png draws the target's points, and its outline only for a planar target."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="vservo-plots-target-")
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()
        plt.close("all")

    def assertPointsDrawn(self, ax, target):
        pts = drawn_points(ax)
        for q in np.asarray(target, dtype=float):
            self.assertTrue(len(pts) and np.min(np.linalg.norm(pts - q, axis=1)) < 1e-12, f"point {q} not drawn")

    def test_a_pyramid_target_gets_its_points_and_no_closed_polygon(self):
        pyramid = [[0.5, -0.05, 0], [0.6, -0.05, 0], [0.6, 0.05, 0], [0.5, 0.05, 0], [0.55, 0, 0.08]]
        tetrahedron = [[0.5, -0.05, 0], [0.6, 0.05, 0], [0.6, -0.05, 0.06], [0.5, 0.05, 0.06]]  # the bow-tie
        for name, target in (("pyramid", pyramid), ("tetrahedron", tetrahedron)):
            with self.subTest(target=name):
                ax = camera_path_figure(synthetic_run(self.dir / name, "planning", target=target))
                self.assertEqual(closed_target_polygons(ax, target), [], f"{name}: the target's points joined in a loop")
                self.assertPointsDrawn(ax, target)

    def test_a_planar_square_still_gets_its_outline_in_its_order(self):
        square = [[0.5, -0.05, 0], [0.6, -0.05, 0], [0.6, 0.05, 0], [0.5, 0.05, 0]]
        tilted = [[0.5, -0.05, 0], [0.6, -0.05, 0.03], [0.6, 0.05, 0.03], [0.5, 0.05, 0]]  # planar, not level
        for name, target in (("square", square), ("tilted", tilted)):
            with self.subTest(target=name):
                ax = camera_path_figure(synthetic_run(self.dir / name, "planning", target=target))
                loops = closed_target_polygons(ax, target)
                self.assertEqual(len(loops), 1, name)
                np.testing.assert_allclose(loops[0][:-1], np.asarray(target, dtype=float), atol=1e-12)
                self.assertPointsDrawn(ax, target)

    def test_planarity(self):
        self.assertTrue(vservo_plots.is_planar([[0, 0, 0], [1, 0, 0], [0, 1, 0]]))
        self.assertTrue(vservo_plots.is_planar([[0, 0, 1], [1, 0, 1], [1, 1, 1 + 1e-12], [0, 1, 1]]))
        self.assertFalse(vservo_plots.is_planar([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1e-3]]))
        self.assertFalse(vservo_plots.is_planar([[0, 0, 0], [1, 0, 0]]))  # too few to outline
        self.assertFalse(vservo_plots.is_planar([[0, 0, 0], [1, 0, 0], [0, float("nan"), 0]]))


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
