"""The I4R closed in Python: the leg-edge IBVS law (Dallej, Andreff, Martinet 2007) computes the
joint velocities from the rods' image edges alone, and the robot is the I4R model itself (its
forward kinematics) integrated in Python (docs/python.md, docs/i4r.md).

Frames: base b (z up), camera c looking down from the base origin (cMb, scenarios/i4r_paper.yaml);
E in metres in b, theta in rad; edges are pixel-frame lines; q in rad, q_dot in rad/s.
Run: PYTHONPATH=build/python python3 examples/python/i4r_loop.py
"""
import sys

import numpy as np

import vservo

model = vservo.I4rModel()                                   # the simulated geometry of docs/i4r.md
camera = vservo.CameraIntrinsics(600, 600, 512, 384, 1024, 768)
cMb = vservo.pose([0, 0, 0], [np.pi, 0, 0])                 # c_R_b = diag(1, -1, -1)
start = vservo.I4rPose([0.0, 0.0, -0.95], 0.0)
goal = vservo.I4rPose([0.15, 0.05, -1.0], np.radians(20))

# The controller's model and the desired edges (the image of the robot at the goal: teach by showing).
law_model = vservo.LegEdgeModel()
law_model.kinematics, law_model.camera, law_model.cMb = model, camera, cMb
settings = vservo.LegEdgeSettings()
settings.lambda_ = 1.0                                      # 1/s
law = vservo.LegEdgeIbvs(law_model, settings)
_, q_goal = vservo.i4r_inverse_kinematics(model, goal)
lines, valid = vservo.i4r_edges(model, camera, cMb, q_goal, goal)
law.set_desired(lines, np.array(valid))

status, q = vservo.i4r_inverse_kinematics(model, start)
pose, dt = start, 0.01                                      # s (a 100 Hz camera)
for k in range(3000):
    lines, valid = vservo.i4r_edges(model, camera, cMb, q, pose)  # what the camera sees
    status, V, q_dot = law.step(lines, np.array(valid))           # no joint value enters the law
    if status != vservo.StepStatus.Ok:
        sys.exit(f"step {k}: {status.text}")
    if np.linalg.norm(law.error) < 1e-9:
        break
    q = q + q_dot * dt                                            # the motors
    fk = vservo.i4r_forward_kinematics(model, q, pose)            # the plate follows
    if not fk.working():
        sys.exit(f"step {k}: forward kinematics failed")
    pose = fk.pose
err_mm = np.linalg.norm(pose.E - goal.E) * 1e3
err_deg = np.degrees(abs(pose.theta - goal.theta))
print(f"after {k} steps ({k * dt:.2f} s): |e| = {np.linalg.norm(law.error):.1e}, "
      f"E off by {err_mm:.2e} mm, theta by {err_deg:.2e} deg")
sys.exit(0 if err_mm < 1e-3 and err_deg < 1e-3 else 1)
