"""Planning on the DENSO VS-6556G (Keshmiri & Xie): the rotation then the translation of the camera
on half-sine profiles, solved by IPOPT under the arm's joint limits (through its IK, all along the
trajectory) and its workspace; then the plan checked on the arm (docs/python.md, docs/planning.md).

Frames: b the arm's base, e the flange, c the camera (eMc: the hand-eye transform, here the flange
itself), c0 the camera at the start; o the target (a 4 cm square). Twists in the moving camera
frame (m/s, rad/s); joint angles in rad; image points normalised.
Run: PYTHONPATH=build/python python3 examples/python/denso_planning.py
"""
import sys

import numpy as np

import vservo

arm = vservo.denso_vs6556g()
q0 = np.radians([0, 20, 80, 0, 60, 0])
eMc = np.eye(4)
bMc0 = arm.fk(q0) @ eMc
oP = np.array([[-0.02, 0.02, 0.02, -0.02], [-0.02, -0.02, 0.02, 0.02], [0.0, 0, 0, 0], [1, 1, 1, 1]])
c0Mo = vservo.pose([0.01, -0.01, 0.3], [0.05, 0.03, 0.2])   # the target seen from the start
cdMo = vservo.pose([0.0, 0.0, 0.25])                        # ... and from the goal
c0P = (c0Mo @ oP)[:3]
s_star = vservo.normalized_points((cdMo @ oP)[:3])

settings = vservo.PlannerSettings()
settings.camera = vservo.CameraIntrinsics(440, 440, 160, 120, 320, 240)
settings.profile = vservo.VelocityProfile(vservo.ProfileShape.HalfSine, 10.0)  # s per stage
constraints = [vservo.ArmJointLimitConstraint(arm, eMc, q0, np.radians(2)),    # 2 deg margin
               vservo.WorkspaceConstraint(vservo.default_workspace(arm, eMc))]
result = vservo.TrajectoryPlanner(settings).plan(c0P, s_star, bMc0, constraints)
print(f"plan {result.status.text} in {result.wall_time_s * 1e3:.0f} ms: {result.message}")
for st in result.stages:
    print(f"  {st.name:<11} {st.solver_status:<22} {st.iterations:2d} iterations, v_m = {np.round(st.v_m, 4)}, "
          f"tightest: {st.tightest_constraint}")
print(f"predicted final error {result.max_pixel_error:.3f} px, smallest constraint margin "
      f"{result.min_constraint_margin:.4f}")

# The plan on the arm: the IK of every camera pose, branch followed from q0, inside the limits.
q, worst = q0, np.inf
for t in np.linspace(0.0, result.plan.duration(), 201):
    bMe = bMc0 @ result.plan.displacement_at(t) @ np.linalg.inv(eMc)
    status, q, _ = arm.ik_nearest(bMe, q, vservo.IkLimits.Ignore)
    if status != vservo.IkStatus.Ok:
        sys.exit(f"t = {t:.2f} s: {status.text}")
    worst = min(worst, arm.limit_margins(q).min())
print(f"smallest joint-limit margin along the plan: {np.degrees(worst):.2f} deg")
sys.exit(0 if result.status == vservo.PlanStatus.Reached and worst > 0 else 1)
