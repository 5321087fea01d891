"""The bound API against closed forms, finite differences and the library's own invariants."""
import numpy as np
import pytest

import vservo


def fd_jacobian(f, x, h=1e-6):
    x = np.asarray(x, float)
    cols = []
    for i in range(x.size):
        d = np.zeros_like(x)
        d[i] = h
        cols.append((np.asarray(f(x + d)) - np.asarray(f(x - d))) / (2 * h))
    return np.stack(cols, axis=-1)


def test_se3_exp_log_round_trip_and_twist_transform_maps_a_body_twist():
    xi = np.array([0.1, -0.2, 0.3, 0.4, -0.1, 0.2])
    M = vservo.exp_se3(xi)
    assert M.shape == (4, 4)
    np.testing.assert_allclose(vservo.log_se3(M), xi, atol=1e-12)
    np.testing.assert_allclose(M[:3, :3].T @ M[:3, :3], np.eye(3), atol=1e-12)
    # aVb = [aRb [atb]x aRb; 0 aRb]
    aMb = vservo.pose([0.2, 0.1, -0.3], [0.3, 0.2, -0.1])
    R, t = aMb[:3, :3], aMb[:3, 3]
    V = vservo.twist_transform(aMb)
    np.testing.assert_allclose(V[:3, :3], R, atol=1e-15)
    np.testing.assert_allclose(V[:3, 3:], vservo.skew(t) @ R, atol=1e-15)
    np.testing.assert_allclose(V[3:, :3], np.zeros((3, 3)), atol=1e-15)
    np.testing.assert_allclose(vservo.skew(t) @ np.array([1.0, 2, 3]), np.cross(t, [1.0, 2, 3]), atol=1e-15)


def test_point_interaction_matrix_matches_finite_differences_of_the_projection():
    cam_T_pt = np.array([0.12, -0.07, 0.9])  # a point in the camera frame
    def s_after(cV):
        # camera moved by exp(cV * 1): the point in the new camera frame
        cMc1 = vservo.exp_se3(cV)
        p = np.linalg.inv(cMc1) @ np.append(cam_T_pt, 1.0)
        return p[:2] / p[2]
    J = fd_jacobian(s_after, np.zeros(6), 1e-7)
    x, y, Z = cam_T_pt[0] / cam_T_pt[2], cam_T_pt[1] / cam_T_pt[2], cam_T_pt[2]
    L = vservo.point_interaction_matrix(x, y, Z)
    np.testing.assert_allclose(L, J, atol=1e-6)


def test_denso_jacobian_matches_finite_differences_of_fk():
    arm = vservo.denso_vs6556g()
    q = np.radians([10, -20, 90, 30, 40, -15])
    bJ = arm.jacobian(q)
    assert bJ.shape == (6, 6)
    M0 = arm.fk(q)
    def pos(qq):
        return arm.fk(qq)[:3, 3]
    def rot(qq):  # rotation increment expressed in the base frame
        return vservo.log_so3(arm.fk(qq)[:3, :3] @ M0[:3, :3].T)
    np.testing.assert_allclose(bJ[:3], fd_jacobian(pos, q), atol=1e-7)
    np.testing.assert_allclose(bJ[3:], fd_jacobian(rot, q), atol=1e-7)
    eJe = arm.jacobian_flange(q)
    R = M0[:3, :3]
    np.testing.assert_allclose(eJe[:3], R.T @ bJ[:3], atol=1e-12)


def test_denso_ik_on_every_branch_gives_back_the_pose():
    arm = vservo.denso_vs6556g()
    q = np.radians([10, -20, 90, 30, 40, -15])
    bMe = arm.fk(q)
    status, sols = arm.ik_all(bMe, q)
    assert status == vservo.IkStatus.Ok and len(sols) >= 2
    branches = set()
    for s in sols:
        np.testing.assert_allclose(arm.fk(s.q), bMe, atol=1e-9)
        branches.add((s.branch.shoulder, s.branch.elbow, s.branch.wrist))
    assert len(branches) == len(sols)
    st, q_back, branch = arm.ik_nearest(bMe, q)
    assert st == vservo.IkStatus.Ok
    np.testing.assert_allclose(q_back, q, atol=1e-9)
    far = np.eye(4)
    far[:3, 3] = [5.0, 0, 0]
    st, q_nan, _ = arm.ik_nearest(far, q)
    assert st == vservo.IkStatus.OutOfReach and np.isnan(q_nan).all()


def test_i4r_ik_fk_round_trip_and_d_inv_against_finite_differences():
    model = vservo.I4rModel()
    assert model.validate() == ""
    pose = vservo.I4rPose([0.02, -0.03, -0.75], 0.1)
    st, q = vservo.i4r_inverse_kinematics(model, pose)
    assert st == vservo.IkStatus.Ok
    fk = vservo.i4r_forward_kinematics(model, q)
    assert fk.working()
    np.testing.assert_allclose(fk.pose.E, pose.E, atol=1e-10)
    assert abs(fk.pose.theta - pose.theta) < 1e-10
    D = vservo.i4r_inverse_differential(model, q, pose)
    def ik(V):
        st, qq = vservo.i4r_inverse_kinematics(model, vservo.I4rPose(pose.E + V[:3], pose.theta + V[3]))
        assert st == vservo.IkStatus.Ok
        return qq
    np.testing.assert_allclose(D, fd_jacobian(ik, np.zeros(4), 1e-6), atol=1e-6)


def test_six_feature_interaction_is_the_jacobian_times_the_stacked_point_matrix():
    s = np.array([[-0.1, 0.12, 0.09, -0.11], [-0.1, -0.08, 0.1, 0.11]])
    Z = np.array([0.5, 0.52, 0.55, 0.51])
    A = vservo.six_feature_interaction(s, Z)
    J = vservo.six_feature_jacobian(s)
    L = vservo.stacked_point_interaction(s, Z)
    np.testing.assert_allclose(A, J @ L, atol=1e-12)
    Jfd = fd_jacobian(lambda v: vservo.six_features(v.reshape(4, 2).T), s.T.reshape(-1), 1e-7)
    np.testing.assert_allclose(J, Jfd, atol=1e-6)


def test_camera_projection_follows_the_pinhole_formula_and_reports_visibility():
    cam = vservo.CameraIntrinsics(800, 810, 320, 240, 640, 480)
    p = vservo.project(cam, [0.1, -0.05, 2.0])
    assert p.visibility == vservo.Visibility.InView and p.visibility.text == "in_view"
    np.testing.assert_allclose(p.uv, [320 + 800 * 0.05, 240 - 810 * 0.025])
    assert vservo.project(cam, [0.1, 0, -1.0]).visibility == vservo.Visibility.BehindCamera
    assert vservo.project(vservo.CameraIntrinsics(), [0, 0, 1.0]).visibility == vservo.Visibility.InvalidCamera
    np.testing.assert_allclose(cam.to_pixel(cam.to_normalized(np.array([[10.0, 600], [20, 400]]))), [[10, 600], [20, 400]])


def numpy_ibvs(xy, Z, xy_star, lam):
    L = np.vstack([vservo.point_interaction_matrix(x, y, z) for (x, y), z in zip(xy.T, Z)])
    e = (xy - xy_star).T.reshape(-1)
    return -lam * np.linalg.pinv(L) @ e


def test_point_ibvs_step_equals_the_numpy_law_and_returns_statuses_not_exceptions():
    settings = vservo.PointIbvsSettings()
    settings.lambda_ = 0.7
    ibvs = vservo.PointIbvs(settings, 4)
    xy_star = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]])
    ibvs.set_desired(xy_star, np.full(4, 0.6))
    xy = xy_star * 1.2 + 0.01
    Z = np.array([0.7, 0.72, 0.69, 0.71])
    st, cV = ibvs.step(xy, Z)
    assert st == vservo.StepStatus.Ok
    np.testing.assert_allclose(cV, numpy_ibvs(xy, Z, xy_star, 0.7), atol=1e-12)
    np.testing.assert_allclose(ibvs.error, (xy - xy_star).T.reshape(-1))
    bad = xy.copy()
    bad[0, 1] = np.nan
    st, cV = ibvs.step(bad, Z)
    assert st == vservo.StepStatus.NotFinite and not cV.any()
    st, cV = ibvs.step(xy, np.array([0.7, -0.1, 0.7, 0.7]))
    assert st == vservo.StepStatus.FeatureLost and not cV.any()
    st, cV = ibvs.step(np.zeros((2, 4)), Z)  # four coincident points: L of rank 3
    assert st == vservo.StepStatus.Singular and not cV.any()
    assert ibvs.last_status == vservo.StepStatus.Singular
    assert vservo.StepStatus.from_text("feature_lost") == vservo.StepStatus.FeatureLost


def test_aibvs_step_imposes_the_second_order_error_dynamics():
    s = vservo.AibvsSettings()
    s.kp = 4.0
    law = vservo.PointAibvs(s, 4)
    xy_star = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]])
    law.set_desired(xy_star)
    xy = xy_star * 1.1
    Z = np.full(4, 0.8)
    cV = np.array([0.01, 0, 0.02, 0, 0.01, 0])
    st, cA = law.step(xy, Z, cV)
    assert st == vservo.StepStatus.Ok
    L, Ld, e = law.interaction_matrix, law.interaction_rate, law.error
    # e_ddot = L cA + L_dot cV = -K_p e - K_v e_dot (8 equations, 6 unknowns: in the range of L)
    rhs = -4.0 * e - s.damping_gain() * (L @ cV)
    P = L @ np.linalg.pinv(L)
    np.testing.assert_allclose(L @ cA + Ld @ cV, P @ rhs + (np.eye(8) - P) @ (Ld @ cV), atol=1e-10)


def test_leg_edge_ibvs_moves_the_i4r_towards_the_goal_from_the_edges_alone():
    model = vservo.I4rModel()
    cam = vservo.CameraIntrinsics(600, 600, 512, 384, 1024, 768)
    cMb = vservo.pose([0, 0, 0], [np.pi, 0, 0])  # scenarios/i4r_paper.yaml: at the base, looking down
    goal = vservo.I4rPose([0.15, 0.05, -1.0], np.radians(20))
    start = vservo.I4rPose([0.0, 0.0, -0.95], 0.0)
    _, q_goal = vservo.i4r_inverse_kinematics(model, goal)
    st, q = vservo.i4r_inverse_kinematics(model, start)
    assert st == vservo.IkStatus.Ok
    lines, valid = vservo.i4r_edges(model, cam, cMb, q_goal, goal)
    assert lines.shape == (16, 3) and all(valid)
    lm = vservo.LegEdgeModel()
    lm.kinematics, lm.camera, lm.cMb = model, cam, cMb
    law = vservo.LegEdgeIbvs(lm, vservo.LegEdgeSettings())
    law.set_desired(lines, np.array(valid))
    pose = start
    err0 = None
    for _ in range(20):
        lines, valid = vservo.i4r_edges(model, cam, cMb, q, pose)
        st, V, q_dot = law.step(lines, np.array(valid))
        assert st == vservo.StepStatus.Ok
        err = np.linalg.norm(law.error)
        err0 = err if err0 is None else err0
        q = q + 0.05 * q_dot
        fk = vservo.i4r_forward_kinematics(model, q, pose)
        assert fk.working()
        pose = fk.pose
    assert err < 0.5 * err0
    missing = np.array(valid)
    missing[3] = False
    st, V, q_dot = law.step(lines, missing)
    assert st == vservo.StepStatus.FeatureLost and not q_dot.any()


def test_every_public_binding_has_a_docstring():
    missing = []
    for name in dir(vservo._vservo):
        if name.startswith("_"):
            continue
        obj = getattr(vservo._vservo, name)
        if callable(obj) and not (getattr(obj, "__doc__", None) or "").strip():
            missing.append(name)
    assert not missing, f"no docstring: {missing}"
    assert "camera frame" in vservo.PointIbvs.step.__doc__
    # Every method and property of every bound class says what it is, beyond the signature.
    import inspect
    undocumented = []
    for cname in dir(vservo._vservo):
        cls = getattr(vservo._vservo, cname)
        if not inspect.isclass(cls) or issubclass(cls, BaseException) or hasattr(cls, "__members__"):
            continue
        for name, member in vars(cls).items():
            if name.startswith("_"):
                continue
            text = [line for line in (getattr(member, "__doc__", None) or "").splitlines() if line.strip()]
            if isinstance(member, property) and not text or callable(member) and len(text) < 2:
                undocumented.append(f"{cname}.{name}")
    assert not undocumented, f"no description: {undocumented}"
