#!/usr/bin/env python3
"""The cost of one servo-loop cycle with a Robot and a CameraSource written in Python
(docs/performance.md, "Python call overhead"; issue 25 P12).

Simulated timing, 20 000 cycles of the 4-point classic IBVS with empty Python callbacks (state()
and send() return None, grab() sets four points): per cycle, the wall time (time.perf_counter),
the process CPU time (both threads, time.process_time) and the CPU time of the calling thread,
which only waits for the worker (time.thread_time); best of 5 runs. Then a 2 s wall-clock run at
1 kHz: the calling thread's CPU time while it waits.

  PYTHONPATH=build/python python3 bench/python/bench_loop_cycle.py
"""
import os
import sys
import time

import numpy as np

import vservo

CAM = vservo.CameraIntrinsics(800, 800, 320, 240, 640, 480)
XY_STAR = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]])
START = vservo.pose([0.05, -0.03, -0.8], [0.1, -0.1, 0.3])
cP = (np.linalg.inv(START) @ np.vstack([XY_STAR, np.zeros(4), np.ones(4)]))[:3]
UV, XY, ZS, _ = vservo.project_points(CAM, cP)


class Robot(vservo.Robot):
    def name(self): return "py"
    def accepts(self): return [vservo.CommandKind.CameraTwist]
    def period_s(self): return 0.001
    def send(self, c): return None  # the cost of the call, not of a Python simulation
    def state(self, s): return None
    def stop(self): pass


class Camera(vservo.CameraSource):
    def name(self): return "py"
    def grab(self, req, frame):
        frame.has_features = True
        frame.capture_time_s = req.time_s
        frame.features.set_points(UV, XY, depth=ZS)
        return vservo.FrameStatus.New


def one_run(cycles, wall_clock=False):
    ctl = vservo.PointIbvsController(vservo.PointIbvsSettings(), 4)
    ctl.set_desired(XY_STAR, np.full(4, 0.6))
    settings = vservo.LoopSettings()
    if wall_clock:
        settings.timing = vservo.LoopTiming.WallClock
    loop = vservo.ServoLoop(Robot(), Camera(), vservo.PassThroughExtractor(4), settings)
    stop = vservo.StopRule()
    stop.max_time_s = cycles * 0.001
    w0, p0, t0 = time.perf_counter(), time.process_time(), time.thread_time()
    r = loop.run(ctl, stop)
    w, p, t = time.perf_counter() - w0, time.process_time() - p0, time.thread_time() - t0
    return r.cycles, w, p, t


def main():
    print(f"vservo {vservo.__version__} ({os.path.dirname(vservo.__file__)}), Python {sys.version.split()[0]}, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    runs = [one_run(20000) for _ in range(5)]
    best = min(runs, key=lambda r: r[1])
    n = best[0]
    print(f"simulated, Python robot + camera, {n} cycles (best of 5 by wall time):")
    print(f"  wall time per cycle            {1e6 * best[1] / n:8.2f} us")
    print(f"  process CPU per cycle          {1e6 * best[2] / n:8.2f} us (both threads)")
    print(f"  calling thread's CPU per cycle {1e6 * best[3] / n:8.2f} us (it only waits)")
    n, w, p, t = one_run(2000, wall_clock=True)
    print(f"wall clock at 1 kHz, {n} cycles in {w:.2f} s: process CPU {p:.3f} s, calling thread's CPU {t:.3f} s "
          f"({100 * t / w:.1f} % of a core)")


if __name__ == "__main__":
    main()
