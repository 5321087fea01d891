"""The README's example in Python: classic point IBVS of a free-flying camera, the loop written out
(examples/point_ibvs_free_camera.cpp, docs/python.md).

Frames: o the object (the world here), c the camera; cMo is the object in the camera frame and the
camera's pose in the world is oMc = inv(cMo). Twists cV = (v, w) in the camera frame, m/s and rad/s;
points in metres; image points normalised, x = X/Z, y = Y/Z.
Run: PYTHONPATH=build/python python3 examples/python/point_ibvs_free_camera.py
"""
import sys

import numpy as np

import vservo

camera = vservo.CameraIntrinsics(800, 800, 320, 240, 640, 480)  # fx, fy, u0, v0 (px), width, height
oP = np.array([[-0.1, 0.1, 0.1, -0.1],                             # a 20 cm square, object frame
               [-0.1, -0.1, 0.1, 0.1],
               [0.0, 0.0, 0.0, 0.0]])
cdMo = vservo.pose([0, 0, 0.6])                                            # desired
oMc = np.linalg.inv(vservo.pose([0.05, -0.03, 0.85], [0.1, -0.15, 0.4]))   # start


def observe(cMo):
    """Normalised points (2x4), depths (4,) and visibilities of the square seen from cMo."""
    cP = (cMo @ np.vstack([oP, np.ones(4)]))[:3]
    _, xy, Z, vis = vservo.project_points(camera, cP)
    return xy, Z, vis


s_star, Z_star, _ = observe(cdMo)
settings = vservo.PointIbvsSettings()
settings.lambda_ = 1.0                   # 1/s: |e| decays as exp(-t)  ('lambda' is a Python keyword)
ibvs = vservo.PointIbvs(settings, 4)     # preallocates for 4 points
ibvs.set_desired(s_star, Z_star)

dt = 0.01                                # s
for k in range(2000):
    # 1 measure (a real camera gives pixels: camera.to_normalized(uv) turns them into s)
    s, Z, vis = observe(np.linalg.inv(oMc))
    if any(v != vservo.Visibility.InView for v in vis):
        sys.exit(f"a point left the image at step {k}")
    # 2 the control law: cV = -lambda L^+ (s - s*); a status, never an exception
    status, cV = ibvs.step(s, Z)
    if status != vservo.StepStatus.Ok:
        sys.exit(f"step {k}: {status.text}")  # cV is zero then
    if np.linalg.norm(ibvs.error) < 1e-6:
        print(f"converged after {k} steps ({k * dt:.2f} s): |e| = {np.linalg.norm(ibvs.error):.2e}")
        sys.exit(0)
    # 3 move the camera: exact integration of the twist held over dt
    oMc = vservo.integrate_body_twist(oMc, cV, dt)
sys.exit("did not converge")
