"""The Gough-Stewart hexapod from Python (docs/hexapod.md): kinematics against finite differences,
the forward kinematics round trip, the law in a Python ServoLoop, and wrong inputs refused."""
import numpy as np
import pytest
import vservo


def camera():
    c = vservo.CameraIntrinsics()
    c.fx, c.fy, c.u0, c.v0, c.width, c.height = 500.0, 500.0, 512.0, 384.0, 1024, 768
    return c


def camera_pose():
    cMb = np.eye(4)
    cMb[2, 3] = 0.1  # the camera 0.1 m below the base centre, looking up
    return cMb


def moved(bMp, dt, yaw=0.0):
    out = bMp.copy()
    out[:3, 3] += dt
    c, s = np.cos(yaw), np.sin(yaw)
    out[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ out[:3, :3]
    return out


def test_inverse_jacobian_is_the_derivative_of_the_leg_lengths():
    m = vservo.HexapodModel()
    bMp = moved(m.home, [0.02, -0.01, 0.03], 0.1)
    q, u, _ = vservo.hexapod_leg_lengths(m, bMp)
    J = vservo.hexapod_inverse_jacobian(m.base_points, u)
    h = 1e-6
    for j in range(6):
        xi = np.zeros(6)
        xi[j] = h
        qp, _, _ = vservo.hexapod_leg_lengths(m, vservo.exp_se3(xi) @ bMp)
        xi[j] = -h
        qm, _, _ = vservo.hexapod_leg_lengths(m, vservo.exp_se3(xi) @ bMp)
        np.testing.assert_allclose((qp - qm) / (2 * h), J[:, j], atol=1e-7)


def test_forward_kinematics_recovers_the_pose_and_reports_its_mode():
    m = vservo.HexapodModel()
    bMp = moved(m.home, [0.03, 0.02, -0.02], 0.2)
    q, _, _ = vservo.hexapod_leg_lengths(m, bMp)
    fk = vservo.hexapod_forward_kinematics(m, q, m.home)
    assert fk.status == vservo.HexapodFkStatus.Converged
    assert not fk.assembly_mode_changed and fk.platform_above_base
    np.testing.assert_allclose(fk.bMp, bMp, atol=1e-9)


def test_the_leg_law_servoes_the_kinematic_hexapod_in_a_python_servo_loop():
    m = vservo.HexapodModel()
    start, goal = moved(m.home, [0.04, -0.03, 0.03], np.radians(10)), m.home
    robot = vservo.KinematicHexapod(m, start)
    cs = vservo.HexapodCameraSettings()
    cs.camera, cs.cMb = camera(), camera_pose()
    cam = vservo.HexapodEdgeCamera(cs, robot)
    settings = vservo.HexapodLawSettings()
    settings.lambda_ = 2.0
    ctl = vservo.HexapodController(vservo.HexapodLawModel(m, camera(), camera_pose()), settings, m.qdot_max)
    ctl.set_desired(cam.observe(goal))
    loop = vservo.ServoLoop(robot, cam, vservo.PassThroughExtractor(0, 12))
    stop = vservo.StopRule()
    stop.feature_error, stop.max_time_s = 1e-10, 20.0
    r = loop.run(ctl, stop)
    assert r.status == vservo.RunStatus.Converged, (r.status, r.message)
    np.testing.assert_allclose(robot.bMp, goal, atol=1e-7)
    assert ctl.law.sigma_min > 0.05


def test_wrong_shapes_and_leg_choices_are_refused_naming_the_argument():
    m = vservo.HexapodModel()
    with pytest.raises(ValueError, match="base_points"):
        m.base_points = np.zeros((5, 3))
    with pytest.raises(ValueError, match="q"):
        vservo.hexapod_forward_kinematics(m, np.ones(5), m.home)
    with pytest.raises(ValueError, match="q"):
        vservo.hexapod_forward_kinematics(m, np.full(6, np.nan), m.home)
    s = vservo.HexapodLawSettings()
    with pytest.raises(ValueError, match="legs"):
        s.legs = [1, 2]
    with pytest.raises(ValueError, match="listed twice"):
        s.legs = [1, 3, 3]
    s.legs = [1, 3, 5]
    assert s.legs == [1, 3, 5]
    robot = vservo.KinematicHexapod(m, m.home)
    with pytest.raises(Exception, match="start"):
        vservo.KinematicHexapod(m, moved(m.home, [0, 0, 1.0]))
    law = vservo.HexapodLegIbvs(vservo.HexapodLawModel(m, camera(), camera_pose()), vservo.HexapodLawSettings())
    status, tau, qd = law.step(vservo.Measurements(0, 12), robot.q)
    assert status == vservo.StepStatus.InvalidInput and not tau.any() and not qd.any()
