"""SerialArm.from_urdf (docs/arms.md): an arm from its URDF in Python, checked against the DENSO's
DH model, finite differences and its own inverse kinematics; a bad file is a ValueError naming
the file and the element."""
import numpy as np
import pytest

import vservo


def test_denso_urdf_equals_its_dh_model(scenarios):
    urdf = vservo.SerialArm.from_urdf(str(scenarios / "arms" / "denso_vs6556g.urdf"), "base_link", "flange")
    dh = vservo.denso_vs6556g()
    assert urdf.dof == dh.dof == 6
    assert urdf.source.endswith("denso_vs6556g.urdf (base_link -> flange)")
    assert dh.source == ""
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(dh.lower_limits, dh.upper_limits)
        assert np.max(np.abs(urdf.fk(q) - dh.fk(q))) < 1e-12
        assert np.max(np.abs(urdf.jacobian(q) - dh.jacobian(q))) < 1e-12
    np.testing.assert_array_equal(urdf.lower_limits, dh.lower_limits)
    np.testing.assert_array_equal(urdf.speed_limits, dh.speed_limits)


def test_panda_jacobian_against_finite_differences(scenarios):
    arm = vservo.SerialArm.from_urdf(str(scenarios / "arms" / "panda.urdf"), "base_link", "flange")
    assert arm.dof == 7
    q = np.array([0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7])
    J = arm.jacobian(q)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        Mp, Mm = arm.fk(q + dq), arm.fk(q - dq)
        v = (Mp[:3, 3] - Mm[:3, 3]) / (2 * h)
        dR = (Mp[:3, :3] - Mm[:3, :3]) / (2 * h) @ arm.fk(q)[:3, :3].T
        w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        assert np.max(np.abs(J[:3, i] - v)) < 1e-8, i
        assert np.max(np.abs(J[3:, i] - w)) < 1e-8, i


def test_ur5e_numerical_ik_round_trip(scenarios):
    arm = vservo.SerialArm.from_urdf(str(scenarios / "arms" / "ur5e.urdf"), "base_link", "flange")
    assert not arm.ik_supported  # no closed form: the numerical IK answers
    q_true = np.array([0.4, -1.2, 1.5, -1.1, -1.4, 0.3])
    status, q, _ = arm.ik_nearest(arm.fk(q_true), q_true + 0.05)
    assert status == vservo.IkStatus.Ok
    assert np.max(np.abs(arm.fk(q) - arm.fk(q_true))) < 1e-9
    assert arm.within_limits(q)


@pytest.mark.parametrize("name,element", [("missing_link.urdf", "link"), ("mimic.urdf", "mimic"),
                                          ("not_xml.urdf", "not_xml.urdf")])
def test_bad_urdf_is_a_value_error_naming_the_file(source_dir, name, element):
    path = source_dir / "tests" / "data" / "bad_urdf" / name
    with pytest.raises(ValueError) as e:
        vservo.SerialArm.from_urdf(str(path), "base_link", "flange")
    assert str(path) in str(e.value)
    assert element in str(e.value)


def test_missing_file_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="no_such.urdf"):
        vservo.SerialArm.from_urdf(str(tmp_path / "no_such.urdf"), "base_link", "flange")


def test_ur5e_from_its_urdf_moves_its_camera_as_commanded(scenarios):
    """A URDF arm drives the simulated arm plant of a Python ServoLoop: a camera twist held for
    0.2 s moves the camera by that twist (the plant maps it to joint velocities through eJe)."""
    arm = vservo.SerialArm.from_urdf(str(scenarios / "arms" / "ur5e.urdf"), "base_link", "flange")
    robot = vservo.EyeInHandArm(arm, np.eye(4), np.array([0.4, -1.2, 1.5, -1.1, -1.4, 0.3]))
    state = vservo.RobotState()
    assert robot.state(state) == vservo.StepStatus.Ok
    bMc0 = np.array(state.bMc)
    v = np.array([0.02, -0.01, 0.015, 0.0, 0.0, 0.05])
    n = round(0.2 / robot.period_s())
    for _ in range(n):
        assert robot.send(vservo.Command(vservo.CommandKind.CameraTwist, v)) == vservo.StepStatus.Ok
    assert robot.state(state) == vservo.StepStatus.Ok
    c0Mc = np.linalg.inv(bMc0) @ np.array(state.bMc)
    # Constant body twist over 0.2 s: exactly exp(0.2 v); the plant's joint-space integration
    # (200 periods of 1 ms) is within 1.2e-7 m and 5.4e-8 of it (measured).
    expected = vservo.exp_se3(v * n * robot.period_s())
    assert np.max(np.abs(c0Mc[:3, 3] - expected[:3, 3])) < 1e-6
    assert np.max(np.abs(c0Mc[:3, :3] - expected[:3, :3])) < 1e-6
