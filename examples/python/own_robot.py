"""Bring your own robot: a Robot written in Python in vservo's ServoLoop (docs/python.md).

MyArm stands in for a driver (ur_rtde, franky, an rclpy node): here it forwards every command to
vservo's simulated DENSO arm, as a driver would transmit it, and reads the state back. The camera is
vservo's simulated point camera (30 fps beside the 1 kHz arm); the law is classic IBVS; the loop,
the stop rule, the safety (refused commands stop the robot) are vservo's.

Frames: b the arm's base, e the flange, c the camera (eMc = identity here); twists in the camera
frame (m/s, rad/s); the target points in b (m).
Run: PYTHONPATH=build/python python3 examples/python/own_robot.py
"""
import sys

import numpy as np

import vservo

sim = vservo.EyeInHandArm(vservo.denso_vs6556g(), np.eye(4), np.radians([0, 20, 80, 0, 60, 0]))


class MyArm(vservo.Robot):
    def name(self):
        return "my_arm"

    def accepts(self):
        return [vservo.CommandKind.CameraTwist]

    def period_s(self):
        return 0.001                 # the driver's command period, s (1 kHz)

    def send(self, command):         # command.value: cV (6,), camera frame
        return sim.send(command)     # a driver: rtde.speedL(...) / robot.move(...) / publisher.publish(...)

    def state(self, s):              # fill in what the driver knows: q, q_dot, bMc, cV
        return sim.state(s)

    def stop(self):
        sim.stop()                   # a driver: a zero twist / speedStop()


camera = vservo.CameraIntrinsics(800, 800, 320, 240, 640, 480)
bMc0 = sim.bMc
square = np.array([[-0.03, 0.03, 0.03, -0.03], [-0.03, -0.03, 0.03, 0.03], [0.4, 0.4, 0.4, 0.4], [1, 1, 1, 1]])
bP = (bMc0 @ square)[:3]                                     # a 6 cm square 0.4 m in front of the camera
goal = bMc0 @ vservo.pose([0.01, -0.01, 0.05], [0, 0, 0.1])  # the camera pose to reach
_, xy_star, Z_star, _ = vservo.project_points(camera, (np.linalg.inv(goal) @ np.vstack([bP, np.ones(4)]))[:3])

law = vservo.PointIbvsSettings()
law.lambda_ = 2.0
ibvs = vservo.PointIbvsController(law, 4)                    # depths: measured (the simulated camera gives them)
ibvs.set_desired(xy_star, Z_star)
cs = vservo.PointCameraSettings()
cs.camera, cs.fps, cs.rate_hz = camera, 30.0, 1000.0
loop = vservo.ServoLoop(MyArm(), vservo.PointCamera(cs, bP, sim), vservo.PassThroughExtractor(4))
stop = vservo.StopRule()
stop.feature_error, stop.max_time_s = 1e-6, 10.0
result = loop.run(ibvs, stop)                                # releases the GIL; Ctrl-C stops the arm
print(f"{result.status.text} after {result.cycles} cycles ({result.duration_s:.2f} s), |e| = {ibvs.error_norm():.1e}, "
      f"camera {np.linalg.norm(sim.bMc[:3, 3] - goal[:3, 3]) * 1e3:.3f} mm from the goal")
sys.exit(0 if result.status == vservo.RunStatus.Converged else 1)
