#!/usr/bin/env python3
"""The cost of calling vservo from Python (docs/performance.md, "Python call overhead").

One 4-point classic IBVS step (cV = -lambda L^+ e, normal equations: the library's default) timed
  1. in C++: bench_control's BM_Ibvs_ControlLaw_NormalEquations/4 (Google Benchmark), run here;
  2. called from Python: vservo.PointIbvs.step(xy, Z) with numpy inputs (conversion, the C++ step,
     the (status, cV) tuple);
  3. in NumPy: the same law written with numpy (stacked L, numpy.linalg.lstsq / pinv);
and one servo-loop cycle with a Python Robot and CameraSource against vservo's C++ simulated parts.
Python timings: timeit with the process CPU clock (time.process_time: other processes on a shared
machine do not inflate it), best of 7 repeats; the C++ number is Google Benchmark's CPU time.

  PYTHONPATH=build/python python3 bench/python/bench_call_overhead.py [--bench-control build/bench/bench_control]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np

import vservo

XY_STAR = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]])
XY = XY_STAR * 1.2 + np.array([[0.01], [-0.02]])
Z = np.array([0.7, 0.72, 0.69, 0.71])
Z_STAR = np.full(4, 0.6)
LAM = 0.5


def best(stmt, number, repeat=7):
    return min(timeit.repeat(stmt, number=number, repeat=repeat, timer=time.process_time)) / number


def numpy_law(xy, Z, xy_star, lam=LAM):
    x, y = xy
    iZ = 1.0 / Z
    L = np.empty((8, 6))
    L[0::2] = np.stack([-iZ, 0 * x, x * iZ, x * y, -(1 + x * x), y], axis=1)
    L[1::2] = np.stack([0 * x, -iZ, y * iZ, 1 + y * y, -x * y, -x], axis=1)
    e = (xy - xy_star).T.reshape(-1)
    return -lam * np.linalg.solve(L.T @ L, L.T @ e)  # normal equations, as the library's default


def numpy_law_pinv(xy, Z, xy_star, lam=LAM):
    L = np.vstack([vservo.point_interaction_matrix(a, b, z) for (a, b), z in zip(xy.T, Z)])
    return -lam * np.linalg.pinv(L) @ (xy - xy_star).T.reshape(-1)


def cpp_step_ns(bench_control):
    if not bench_control or not os.path.exists(bench_control):
        return None
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "bench.json")
        subprocess.run([bench_control, "--benchmark_filter=BM_Ibvs_ControlLaw_NormalEquations/4$",
                        "--benchmark_repetitions=5", f"--benchmark_out={out}", "--benchmark_out_format=json"],
                       capture_output=True, text=True, check=True)
        with open(out) as f:
            runs = [b for b in json.load(f)["benchmarks"] if b.get("run_type") == "iteration"]
    return min(b["cpu_time"] for b in runs)  # ns


def loop_cycles(python_parts, seconds=2.0):
    cam = vservo.CameraIntrinsics(800, 800, 320, 240, 640, 480)
    wP = np.vstack([XY_STAR, np.zeros(4)])
    start = vservo.pose([0.05, -0.03, -0.8], [0.1, -0.1, 0.3])
    if python_parts:
        class R(vservo.Robot):
            def __init__(self):
                super().__init__()
                self.bMc = start.copy()
            def name(self): return "py"
            def accepts(self): return [vservo.CommandKind.CameraTwist]
            def period_s(self): return 0.001
            def send(self, c): return None  # the cost of the call, not of a Python simulation
            def state(self, s): return None
            def stop(self): pass
        meas = vservo.Measurements(4, 0)
        cP = (np.linalg.inv(start) @ np.vstack([wP, np.ones(4)]))[:3]
        uv, xy, Zs, _ = vservo.project_points(cam, cP)
        class C(vservo.CameraSource):
            def name(self): return "py"
            def grab(self, req, frame):
                frame.has_features = True
                frame.capture_time_s = req.time_s
                frame.features.set_points(uv, xy, depth=Zs)
                return vservo.FrameStatus.New
        robot = R()
        camera = C()
    else:
        robot = vservo.FreeCameraRobot(start, 0.001)
        s = vservo.PointCameraSettings()
        s.camera = cam
        camera = vservo.PointCamera(s, wP, robot)
    ctl = vservo.PointIbvsController(vservo.PointIbvsSettings(), 4)
    ctl.set_desired(XY_STAR, Z_STAR)
    loop = vservo.ServoLoop(robot, camera, vservo.PassThroughExtractor(4))
    stop = vservo.StopRule()
    stop.max_time_s = 1e9
    stop.max_iterations = 20000 if python_parts else 200000
    t0 = time.process_time()
    r = loop.run(ctl, stop)
    dt = time.process_time() - t0
    return r.cycles / dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench-control", default=os.path.join("build", "bench", "bench_control"))
    args = ap.parse_args()
    ibvs = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)
    ibvs.set_desired(XY_STAR, Z_STAR)
    np.testing.assert_allclose(ibvs.step(XY, Z)[1], numpy_law(XY, Z, XY_STAR), atol=1e-12)
    np.testing.assert_allclose(ibvs.step(XY, Z)[1], numpy_law_pinv(XY, Z, XY_STAR), atol=1e-12)
    g = {"ibvs": ibvs, "XY": XY, "Z": Z, "XY_STAR": XY_STAR, "numpy_law": numpy_law, "numpy_law_pinv": numpy_law_pinv}
    rows = []
    cpp = cpp_step_ns(args.bench_control)
    rows.append(("C++ PointIbvs::step (bench_control, Google Benchmark)", cpp))
    rows.append(("Python: vservo.PointIbvs.step(xy, Z)", 1e9 * best(lambda: g["ibvs"].step(XY, Z), 20000)))
    rows.append(("Python: the same with lists as input", 1e9 * best(lambda: g["ibvs"].step(XY.tolist(), Z.tolist()), 20000)))
    rows.append(("NumPy law, normal equations (numpy.linalg.solve)", 1e9 * best(lambda: numpy_law(XY, Z, XY_STAR), 5000)))
    rows.append(("NumPy law, numpy.linalg.pinv (SVD)", 1e9 * best(lambda: numpy_law_pinv(XY, Z, XY_STAR), 5000)))
    print(f"vservo {vservo.__version__}, numpy {np.__version__}, Python {sys.version.split()[0]}, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (CPU times)")
    print(f"{'4-point classic IBVS step':<58} {'ns':>10}")
    for name, ns in rows:
        print(f"{name:<58} {('%.0f' % ns) if ns else 'n/a':>10}")
    for parts in (False, True):
        print(f"servo loop, {'Python robot + camera' if parts else 'C++ simulated robot + camera':<31} "
              f"{loop_cycles(parts) / 1e3:10.1f} k cycles/s")


if __name__ == "__main__":
    main()
