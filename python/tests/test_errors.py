"""Every error path of the bindings: the library's invalid-argument errors as ValueError with the
same message, scenario errors with their parts, and wrong dtypes, shapes and layouts refused with a
message (never a crash)."""
import numpy as np
import pytest

import vservo

XY = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]])


def test_invalid_settings_raise_value_error_with_the_library_message():
    s = vservo.PointIbvsSettings()
    s.lambda_ = -1.0
    with pytest.raises(ValueError) as e:
        vservo.PointIbvs(s, 4)
    assert str(e.value) == "PointIbvs settings: " + s.validate()
    assert "lambda: must be a finite number > 0" in str(e.value)
    with pytest.raises(ValueError, match="n_points must be >= 1"):
        vservo.PointIbvs(vservo.PointIbvsSettings(), 0)
    ibvs = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)
    with pytest.raises(ValueError, match="desired depths must be > 0"):
        ibvs.set_desired(XY, np.array([1.0, 1.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="joint 2"):
        vservo.SerialArm([vservo.DhJoint(), vservo.DhJoint(q_min=1.0, q_max=-1.0)])
    p = vservo.PlannerSettings()
    with pytest.raises(ValueError, match="PlannerSettings: camera"):
        vservo.TrajectoryPlanner(p)  # no camera given


def test_wrong_dtype_is_refused_with_a_message():
    ibvs = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)
    ibvs.set_desired(XY, np.ones(4))
    with pytest.raises(TypeError, match=r"xy: expected a float64 array, got dtype float32"):
        ibvs.step(XY.astype(np.float32), np.ones(4))
    with pytest.raises(TypeError, match=r"Z: expected a float64 array, got dtype int64"):
        ibvs.step(XY, np.ones(4, dtype=np.int64))
    with pytest.raises(TypeError, match="xy: expected a float64 numpy array or a list of numbers, got str"):
        ibvs.step("points", np.ones(4))
    with pytest.raises(ValueError, match="cannot be read as numbers"):
        ibvs.step([[1.0, 2.0], [3.0]], np.ones(4))
    # lists of numbers are fine
    st, _ = ibvs.step(XY.tolist(), [1.0, 1.0, 1.0, 1.0])
    assert st == vservo.StepStatus.Ok


def test_wrong_shape_is_refused_with_the_expected_shape():
    ibvs = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)
    ibvs.set_desired(XY, np.ones(4))
    with pytest.raises(ValueError, match=r"xy: expected shape \(2, 4\), got \(4, 2\)"):
        ibvs.step(XY.T.copy(), np.ones(4))
    with pytest.raises(ValueError, match=r"Z: expected shape \(4,\), got \(3,\)"):
        ibvs.step(XY, np.ones(3))
    with pytest.raises(ValueError, match=r"cV: expected shape \(6,\)"):
        vservo.integrate_body_twist(np.eye(4), np.zeros(5), 0.1)
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\), got \(9,\)"):
        vservo.denso_vs6556g().fk(np.zeros(9))
    with pytest.raises(ValueError, match=r"q: expected 1 to 8 joint values, got 9"):
        vservo.RobotState().q = np.zeros(9)


def test_any_strides_are_read_correctly_for_small_arrays():
    ibvs = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)
    ibvs.set_desired(XY, np.ones(4))
    big = np.zeros((4, 8))
    big[::2, ::2] = XY * 1.1  # a strided view (2, 4)
    view = big[::2, ::2]
    assert not view.flags.c_contiguous
    st1, v1 = ibvs.step(view, np.ones(4))
    st2, v2 = ibvs.step(np.ascontiguousarray(view), np.ones(4))
    assert st1 == st2 == vservo.StepStatus.Ok
    np.testing.assert_array_equal(v1, v2)
    fortran = np.asfortranarray(XY * 1.1)
    np.testing.assert_array_equal(ibvs.step(fortran, np.ones(4))[1], v2)


def test_images_must_be_c_contiguous_uint8():
    tracker = vservo.CornerTracker()
    guess = np.array([[10.0, 20, 20, 10], [10, 10, 20, 20]])
    img = np.zeros((40, 60), np.uint8)
    with pytest.raises(TypeError, match="image: expected dtype uint8, got float64"):
        tracker.initialise(img.astype(float), guess)
    with pytest.raises(ValueError, match="image: expected a C-contiguous array"):
        tracker.initialise(np.zeros((40, 120), np.uint8)[:, ::2], guess)
    with pytest.raises(ValueError, match=r"image: expected a grey image of shape \(H, W\), got \(40, 60, 3\)"):
        tracker.initialise(np.zeros((40, 60, 3), np.uint8), guess)
    frame = vservo.Frame()
    with pytest.raises(TypeError, match="image: expected dtype uint8"):
        frame.image = np.zeros((4, 4), np.int16)


def test_poses_must_be_rigid_transforms():
    with pytest.raises(ValueError, match="aMb: the upper-left 3x3 block is not a rotation"):
        vservo.twist_transform(np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ValueError, match=r"aMb: the last row of a homogeneous transform must be \(0, 0, 0, 1\)"):
        M = np.eye(4)
        M[3, 0] = 1
        vservo.twist_transform(M)
    with pytest.raises(ValueError, match="not finite"):
        vservo.log_se3(np.full((4, 4), np.nan))


def test_scenario_errors_name_file_line_field_and_reason(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: ibvs\nname: x\ncamera:\n  fx_px: -5\n")
    with pytest.raises(vservo.ScenarioError) as e:
        vservo.load_scenario(str(bad))
    assert isinstance(e.value, ValueError)
    assert str(e.value).startswith(f"{bad}:")
    assert e.value.file == str(bad) and e.value.line >= 1 and e.value.field and e.value.reason
    with pytest.raises(vservo.ScenarioError, match="kind"):
        vservo.scenario({"kind": "teleport"})
    with pytest.raises(TypeError, match="expected a path, a dict or a Scenario"):
        vservo.scenario(42)
    with pytest.raises(vservo.ScenarioError, match="no such file"):
        vservo.load_scenario(str(tmp_path / "missing.yaml"))


def test_a_python_exception_in_a_robot_stops_the_loop_and_is_raised():
    class Broken(vservo.Robot):
        stopped = 0
        def name(self): return "broken"
        def accepts(self): return [vservo.CommandKind.CameraTwist]
        def period_s(self): return 0.01
        def send(self, c): raise RuntimeError("driver disconnected")
        def state(self, s): s.bMc = np.eye(4); return vservo.StepStatus.Ok
        def stop(self): Broken.stopped += 1

    class Cam(vservo.CameraSource):
        def grab(self, req, frame):
            frame.has_features = True
            frame.capture_time_s = req.time_s
            frame.features.set_points(np.zeros((2, 4)) + 300, XY * 1.2, depth=np.ones(4))
            return vservo.FrameStatus.New

    ibvs = vservo.PointIbvsController(vservo.PointIbvsSettings(), 4)
    ibvs.set_desired(XY, np.ones(4))
    loop = vservo.ServoLoop(Broken(), Cam(), vservo.PassThroughExtractor(4))
    stop = vservo.StopRule()
    stop.max_time_s = 1.0
    with pytest.raises(RuntimeError, match="driver disconnected"):
        loop.run(ibvs, stop)
    assert Broken.stopped >= 1


def test_a_controller_the_robot_cannot_take_is_refused_before_anything_moves():
    robot = vservo.FreeCameraRobot(vservo.pose([0, 0, -1.0]), 0.01)
    settings = vservo.PointCameraSettings()
    settings.camera = vservo.CameraIntrinsics(600, 600, 512, 384, 1024, 768)
    cam = vservo.PointCamera(settings, np.zeros((3, 4)), robot)
    model = vservo.LegEdgeModel()
    model.camera = settings.camera
    law = vservo.LegEdgeController(model, vservo.LegEdgeSettings())  # commands joint velocities
    loop = vservo.ServoLoop(robot, cam, vservo.PassThroughExtractor(4))
    with pytest.raises(ValueError, match="joint_velocity|accept"):
        loop.run(law, vservo.StopRule())
