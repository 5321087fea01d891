"""Python robots and cameras in the ServoLoop, and Ctrl-C during long calls."""
import json
import os
import signal
import threading

import numpy as np
import pytest
import yaml

import vservo

CAM = vservo.CameraIntrinsics(800, 800, 320, 240, 640, 480)
WP = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1], [0.0, 0, 0, 0]])
START = vservo.pose([0.05, -0.03, -0.8], [0.1, -0.1, 0.3])  # bMc
GOAL = vservo.pose([0.0, 0.0, -0.6])


class PyFreeCamera(vservo.Robot):
    """A camera that integrates its twist, as a driver of a velocity-controlled robot would."""
    def __init__(self, bMc, dt):
        super().__init__()
        self.bMc, self.dt, self.stops, self.sent = bMc.copy(), dt, 0, 0
    def name(self): return "py_free_camera"
    def accepts(self): return [vservo.CommandKind.CameraTwist]
    def period_s(self): return self.dt
    def send(self, command):
        self.sent += 1
        self.bMc = vservo.integrate_body_twist(self.bMc, command.value, self.dt)
        return vservo.StepStatus.Ok
    def state(self, s):
        s.bMc = self.bMc
        return vservo.StepStatus.Ok
    def stop(self): self.stops += 1


class PyPointCamera(vservo.CameraSource):
    def __init__(self, robot):
        super().__init__()
        self.robot = robot
    def name(self): return "py_point_camera"
    def grab(self, request, frame):
        cP = (np.linalg.inv(self.robot.bMc) @ np.vstack([WP, np.ones(4)]))[:3]
        uv, xy, Z, vis = vservo.project_points(CAM, cP)
        frame.has_features = True
        frame.capture_time_s = request.time_s
        frame.features.set_points(uv, xy, depth=Z, status=[vservo.FeatureStatus.Ok if v == vservo.Visibility.InView
                                                           else vservo.FeatureStatus.OutOfView for v in vis])
        return vservo.FrameStatus.New


def desired():
    cP = (np.linalg.inv(GOAL) @ np.vstack([WP, np.ones(4)]))[:3]
    uv, xy, Z, _ = vservo.project_points(CAM, cP)
    return uv, xy, Z


def controller():
    s = vservo.PointIbvsSettings()
    s.lambda_ = 1.0
    c = vservo.PointIbvsController(s, 4)
    _, xy, Z = desired()
    c.set_desired(xy, Z)
    return c


def stop_rule(t=20.0):
    s = vservo.StopRule()
    s.feature_error = 1e-6
    s.max_time_s = t
    return s


def test_a_python_robot_and_camera_run_in_the_loop_like_the_cpp_parts():
    robot = PyFreeCamera(START, 0.01)
    loop = vservo.ServoLoop(robot, PyPointCamera(robot), vservo.PassThroughExtractor(4))
    ctl = controller()
    seen = []
    r = loop.run(ctl, stop_rule(), observer=lambda c: seen.append(c.time_s))
    assert r.status == vservo.RunStatus.Converged
    assert ctl.error_norm() < 1e-6 and robot.stops == 1
    np.testing.assert_allclose(robot.bMc, GOAL, atol=1e-5)
    assert len(seen) >= r.cycles and seen[-1] == pytest.approx(r.time_s) and np.all(np.diff(seen) > 0)
    # The same task with vservo's own simulated camera robot and point camera: the same run.
    cpp = vservo.FreeCameraRobot(START, 0.01)
    settings = vservo.PointCameraSettings()
    settings.camera = CAM
    loop2 = vservo.ServoLoop(cpp, vservo.PointCamera(settings, WP, cpp), vservo.PassThroughExtractor(4))
    ctl2 = controller()
    r2 = loop2.run(ctl2, stop_rule())
    assert r2.status == vservo.RunStatus.Converged and r2.cycles == r.cycles
    np.testing.assert_allclose(cpp.bMc, robot.bMc, atol=1e-9)


def test_a_python_robot_wrapping_the_simulated_arm_runs_arm_ibvs():
    arm = vservo.denso_vs6556g()
    q0 = np.radians([0, 20, 80, 0, 60, 0])
    eMc = np.eye(4)
    sim = vservo.EyeInHandArm(arm, eMc, q0)

    class Wrapper(vservo.Robot):  # stands in for ur_rtde / franky / an rclpy node
        def __init__(self):
            super().__init__()
            self.calls = 0
        def name(self): return "wrapped_arm"
        def accepts(self): return [vservo.CommandKind.CameraTwist]
        def period_s(self): return sim.period_s()
        def send(self, c):
            self.calls += 1
            return sim.send(c)
        def state(self, s): return sim.state(s)
        def stop(self): sim.stop()

    bMc0 = sim.bMc
    wP = (bMc0 @ np.vstack([WP * 0.3 + np.array([[0], [0], [0.4]]), np.ones(4)]))[:3]  # a 6 cm square 0.4 m ahead
    goal = bMc0 @ vservo.pose([0.01, -0.01, 0.05], [0, 0, 0.1])
    cP = (np.linalg.inv(goal) @ np.vstack([wP, np.ones(4)]))[:3]
    _, xy_star, Z_star, _ = vservo.project_points(CAM, cP)
    s = vservo.PointIbvsSettings()
    s.lambda_ = 2.0
    ctl = vservo.PointIbvsController(s, 4)
    ctl.set_desired(xy_star, Z_star)
    w = Wrapper()
    cs = vservo.PointCameraSettings()
    cs.camera = CAM
    cs.fps, cs.rate_hz = 30.0, 1000.0
    loop = vservo.ServoLoop(w, vservo.PointCamera(cs, wP, sim), vservo.PassThroughExtractor(4))
    r = loop.run(ctl, stop_rule(10.0))
    assert r.status == vservo.RunStatus.Converged, r
    assert w.calls == r.cycles
    np.testing.assert_allclose(sim.bMc[:3, 3], goal[:3, 3], atol=1e-4)


def interrupt_after(seconds):
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


def test_ctrl_c_stops_a_scenario_run_and_leaves_interrupted_results(scenarios, tmp_path):
    data = yaml.safe_load((scenarios / "ibvs_4pts.yaml").read_text())
    data["simulation"]["dt_s"] = 0.0001
    data["stop"] = {"feature_error": 1e-30, "max_iterations": 2000000, "max_time_s": 200}  # about 10 s
    t = interrupt_after(0.3)
    with pytest.raises(vservo.Interrupted) as e:
        vservo.run(data, out=tmp_path)
    t.join()
    assert isinstance(e.value, KeyboardInterrupt)
    assert e.value.result.status == vservo.RunStatus.Interrupted
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["iterations"] > 0
    assert (tmp_path / "trajectory.csv").exists()


def test_ctrl_c_stops_the_servo_loop_with_a_python_robot():
    robot = PyFreeCamera(START, 0.01)
    loop = vservo.ServoLoop(robot, PyPointCamera(robot), vservo.PassThroughExtractor(4))
    rule = stop_rule(1.0e6)
    rule.feature_error = 0.0  # never converges: runs until interrupted
    t = interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt) as e:
        loop.run(controller(), rule)
    t.join()
    assert e.value.result.status == vservo.RunStatus.Interrupted
    assert robot.stops >= 1 and robot.sent > 0


def test_ctrl_c_stops_a_sweep_and_writes_nothing(scenarios, tmp_path):
    t = interrupt_after(0.5)
    with pytest.raises(vservo.Interrupted) as e:
        vservo.sweep(scenarios / "i4r_paper_noise02.yaml", runs=200, threads=1, out=tmp_path / "sweep")
    t.join()
    partial = e.value.result
    assert partial.interrupted and len(partial.records) == 200
    done = [r for r in partial.records if r["status"] not in ("", "interrupted")]
    assert len(done) < 200
    assert not (tmp_path / "sweep").exists()
