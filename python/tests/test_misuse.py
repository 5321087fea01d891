"""Issue 25's Python reports (P1-P13), one test or more each, as reproduced: every misuse is a
Python exception naming the argument, or a documented value (NaN, a status with its reason), never
a crash, a hang or a silent number. The hang-prone cases run in a subprocess with a timeout."""
import os
import pathlib
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import vservo


def run_isolated(code, timeout=60):
    """Runs `code` in a fresh interpreter (same PYTHONPATH): a hang or a crash fails the test
    instead of killing pytest. Returns the CompletedProcess."""
    try:
        return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                              timeout=timeout, env=dict(os.environ))
    except subprocess.TimeoutExpired:
        pytest.fail(f"hung (no answer within {timeout} s):\n{code}")


# ---------------------------------------------------------------- the I4R's leg-edge law (P1, P11)

I4R = vservo.I4rModel()
I4R_CAM = vservo.CameraIntrinsics(600, 600, 512, 384, 1024, 768)
I4R_cMb = vservo.pose([0, 0, 0], [np.pi, 0, 0])  # scenarios/i4r_paper.yaml: at the base, looking down
I4R_GOAL = vservo.I4rPose([0.15, 0.05, -1.0], np.radians(20))
I4R_START = vservo.I4rPose([0.05, 0.0, -0.97], np.radians(5))


def leg_edge_model():
    lm = vservo.LegEdgeModel()
    lm.kinematics, lm.camera, lm.cMb = I4R, I4R_CAM, I4R_cMb
    return lm


def goal_edges():
    st, q_goal = vservo.i4r_inverse_kinematics(I4R, I4R_GOAL)
    assert st == vservo.IkStatus.Ok
    lines, valid = vservo.i4r_edges(I4R, I4R_CAM, I4R_cMb, q_goal, I4R_GOAL)
    return lines, np.array(valid)


def test_p1_leg_edge_indices_out_of_range_raise_index_error_naming_the_range():
    law = vservo.LegEdgeIbvs(leg_edge_model(), vservo.LegEdgeSettings())
    law.set_desired(*goal_edges())
    for k in (10**6, -10**6, -1, 16, 99, 10**30, -10**30):
        with pytest.raises(IndexError, match=r"edge_error: k = -?\d+ is not in 0\.\.15"):
            law.edge_error(k)
        with pytest.raises(IndexError, match=r"used_edge: k = -?\d+ is not in 0\.\.15"):
            law.used_edge(k)
    assert law.used_edge(np.int64(15)) == 15 and np.isfinite(law.edge_error(0))
    with pytest.raises(TypeError, match="k: expected an int, got float"):
        law.edge_error(1.0)
    with pytest.raises(IndexError, match=r"leg = 7 is not in 0\.\.3"):
        vservo.edge_index(7, 5, 3)
    with pytest.raises(IndexError, match=r"rod = 5 is not in 0\.\.1"):
        vservo.edge_index(3, 5, 0)
    with pytest.raises(IndexError, match=r"edge = -1 is not in 0\.\.1"):
        vservo.edge_index(0, 0, -1)
    assert vservo.edge_index(3, 1, 1) == 15


def test_p1_every_leg_rod_and_link_index_is_checked():
    q = 0.3
    with pytest.raises(IndexError, match=r"i4r_arm_tip: leg = 4 is not in 0\.\.3"):
        vservo.i4r_arm_tip(I4R, 4, q)
    with pytest.raises(IndexError, match=r"i4r_plate_attachment: leg = -1"):
        vservo.i4r_plate_attachment(I4R, -1, I4R_GOAL)
    with pytest.raises(IndexError, match=r"i4r_rod: rod = 2 is not in 0\.\.1"):
        vservo.i4r_rod(I4R, 0, 2, q, I4R_GOAL)
    with pytest.raises(IndexError, match=r"i4r_image_rod: leg = 10000000000"):
        vservo.i4r_image_rod(I4R, I4R_CAM, I4R_cMb, 10**10, 0, q, I4R_GOAL)
    arm = vservo.denso_vs6556g()
    with pytest.raises(IndexError, match=r"link_pose: k = 7 is not in 0\.\.6"):
        arm.link_pose(np.zeros(6), 7)
    np.testing.assert_allclose(arm.link_pose(np.zeros(6), 6), arm.fk(np.zeros(6)))


# ---------------------------------------------------------------- P2: a stop rule that never ends


def test_p2_a_stop_rule_with_no_tolerance_and_no_budget_is_refused_not_a_hang():
    assert "would never end" in vservo.StopRule().validate()
    p = run_isolated("""
        import numpy as np, vservo
        robot = vservo.FreeCameraRobot(vservo.pose([0, 0, -1.0]), 0.01)
        s = vservo.PointCameraSettings(); s.camera = vservo.CameraIntrinsics(600, 600, 320, 240, 640, 480)
        bP = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1], [0.0, 0, 0, 0]])
        loop = vservo.ServoLoop(robot, vservo.PointCamera(s, bP, robot), vservo.PassThroughExtractor(4))
        ctl = vservo.PointIbvsController(vservo.PointIbvsSettings(), 4)
        ctl.set_desired(np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]]), np.ones(4))
        try:
            loop.run(ctl, vservo.StopRule())
        except ValueError as e:
            print("ValueError:", e)
        """, timeout=30)
    assert p.returncode == 0, p.stderr
    assert "ValueError: stop rule:" in p.stdout and "would never end" in p.stdout


# ---------------------------------------------------------------- P3: forward kinematics of NaN


def test_p3_i4r_forward_kinematics_of_nan_joints_or_guess_does_not_converge():
    nan_q = vservo.i4r_forward_kinematics(I4R, [np.nan, 0.3, 0.3, 0.3])
    assert not nan_q.converged and not nan_q.working() and not np.isfinite(nan_q.residual)
    _, q = vservo.i4r_inverse_kinematics(I4R, I4R_GOAL)
    nan_guess = vservo.i4r_forward_kinematics(I4R, q, vservo.I4rPose([np.nan, 0, -1.0], 0.0))
    assert not nan_guess.converged
    ok = vservo.i4r_forward_kinematics(I4R, q)
    assert ok.converged and ok.residual < 1e-9


# ---------------------------------------------------------------- P4: images of another size


def test_p4_trackers_and_the_apriltag_detector_refuse_an_image_of_another_size_than_the_camera():
    small = vservo.CameraIntrinsics(400, 400, 160, 120, 320, 240)
    image = np.zeros((480, 640), np.uint8)
    with pytest.raises(ValueError, match=r"AprilTagDetector.*640 ?x ?480.*320 ?x ?240|AprilTagDetector.*320 ?x ?240.*640 ?x ?480"):
        vservo.AprilTagDetector(vservo.AprilTagSettings(), small).detect(image, tag_size_m=0.053)
    for tracker, args in ((vservo.DotTracker(vservo.DotTrackerSettings(), small), ([100.0, 100.0],)),
                          (vservo.CornerPointTracker(vservo.CornerPointTrackerSettings(), small), ([100.0, 100.0],)),
                          (vservo.LineTracker(vservo.LineTrackerSettings(), small), ([10.0, 10.0], [100.0, 100.0]))):
        with pytest.raises(ValueError, match=r"Tracker.*(640 ?x ?480|320 ?x ?240)"):
            tracker.initialise(image, *args)
        with pytest.raises(ValueError, match=r"Tracker.*(640 ?x ?480|320 ?x ?240)"):
            tracker.track(image)


# ---------------------------------------------------------------- P5: projections of NaN


def test_p5_project_points_of_nan_is_nan_and_not_finite_never_a_pixel():
    cam = vservo.CameraIntrinsics(600, 600, 320, 240, 640, 480)
    cP = np.array([[np.nan, 0.0, 0.0, 0.1], [0.0, np.inf, 0.0, 0.0], [1.0, 1.0, -1.0, 1.0]])
    uv, xy, Z, vis = vservo.project_points(cam, cP)
    assert vis == [vservo.Visibility.NotFinite, vservo.Visibility.NotFinite, vservo.Visibility.BehindCamera,
                   vservo.Visibility.InView]
    assert np.isnan(uv[:, :3]).all() and np.isnan(xy[:, :3]).all(), (uv, xy)
    assert np.isnan(Z[:2]).all() and Z[2] == -1.0
    np.testing.assert_allclose(uv[:, 3], [380.0, 240.0])
    p = vservo.project(cam, [0.0, 0.0, np.nan])
    assert p.visibility == vservo.Visibility.NotFinite and np.isnan(p.uv).all() and np.isnan(p.Z)
    assert vservo.Visibility.NotFinite.text == "not_finite"


# ---------------------------------------------------------------- P6: a lost feature is NaN


def render(polygons, w=200, h=160):
    s = vservo.RenderSettings()
    s.width, s.height, s.noise_std, s.blur_sigma_px, s.background_texture, s.seed = w, h, 0.0, 0.7, 0.0, 1
    return vservo.SceneRenderer(s).render_polygons(polygons)


def disc(centre, r, n=96):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.vstack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


CAM200 = vservo.CameraIntrinsics(300, 300, 100, 80, 200, 160)


def test_p6_a_lost_dot_has_nan_centroid_and_normalised_coordinates_not_its_last_centroid():
    dot = vservo.DotTracker(vservo.DotTrackerSettings(), CAM200)
    assert np.isnan(dot.centroid).all()  # nothing tracked yet
    assert dot.initialise(render([vservo.FlatPolygon(disc([80.3, 70.6], 9.0), level=30.0)]), [81, 71])
    assert np.isfinite(dot.centroid).all()
    blank = np.full((160, 200), 128, np.uint8)
    assert not dot.track(blank)
    assert dot.status == vservo.FeatureStatus.NotFound
    assert np.isnan(dot.centroid).all() and np.isnan(dot.normalized).all(), dot.centroid
    # and it is found again where it was
    assert dot.track(render([vservo.FlatPolygon(disc([81.0, 70.0], 9.0), level=30.0)]))
    assert np.linalg.norm(dot.centroid - [81.0, 70.0]) < 0.5


def test_p6_a_lost_corner_and_a_lost_line_have_nan_coordinates():
    corner = np.array([70.4, 60.7])
    square = render([vservo.FlatPolygon(np.c_[corner, corner + [80, 0], corner + [80, 70], corner + [0, 70]], level=220.0)])
    blank = np.full((160, 200), 128, np.uint8)
    ct = vservo.CornerPointTracker(vservo.CornerPointTrackerSettings(), CAM200)
    assert ct.initialise(square, corner + [2, -2])
    assert not ct.track(blank) and ct.status == vservo.FeatureStatus.NotFound
    assert np.isnan(ct.position).all(), ct.position
    a, b = np.array([90.0, -50.0]), np.array([110.0, 210.0])
    edge = render([vservo.FlatPolygon(np.c_[[-50, -50], a, b, [-50, 210]], level=40.0)])
    lt = vservo.LineTracker(vservo.LineTrackerSettings(), CAM200)
    assert lt.initialise(edge, a + 0.12 * (b - a) + [3, 0], a + 0.88 * (b - a) - [3, 0])
    assert np.isfinite(lt.edge.line).all()
    assert not lt.track(blank) and lt.status == vservo.FeatureStatus.NotFound
    assert np.isnan(lt.edge.line).all() and np.isnan(lt.end_image(0)).all()


# ---------------------------------------------------------------- loops with Python parts (P7, P10, P12, P13)

LOOP_CAM = vservo.CameraIntrinsics(800, 800, 320, 240, 640, 480)
WP = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1], [0.0, 0, 0, 0]])
START = vservo.pose([0.05, -0.03, -0.8], [0.1, -0.1, 0.3])  # bMc
GOAL = vservo.pose([0.0, 0.0, -0.6])


class StillRobot(vservo.Robot):
    def __init__(self, dt=0.01):
        super().__init__()
        self.dt, self.stops = dt, 0
    def name(self): return "still_robot"
    def accepts(self): return [vservo.CommandKind.CameraTwist]
    def period_s(self): return self.dt
    def send(self, command): return None
    def state(self, s):
        s.bMc = START
        return None
    def stop(self): self.stops += 1


class PointsCamera(vservo.CameraSource):
    """Sees the first `n` of the 4 target points from START."""
    def __init__(self, n=4):
        super().__init__()
        cP = (np.linalg.inv(START) @ np.vstack([WP, np.ones(4)]))[:3, :n]
        self.uv, self.xy, self.Z, _ = vservo.project_points(LOOP_CAM, cP)
    def name(self): return "points_camera"
    def grab(self, request, frame):
        frame.has_features = True
        frame.capture_time_s = request.time_s
        frame.features.set_points(self.uv, self.xy, depth=self.Z)
        return vservo.FrameStatus.New


class SilentCamera(vservo.CameraSource):
    def name(self): return "silent_camera"
    def grab(self, request, frame): return vservo.FrameStatus.NoFrame


def ibvs_controller():
    c = vservo.PointIbvsController(vservo.PointIbvsSettings(), 4)
    cP = (np.linalg.inv(GOAL) @ np.vstack([WP, np.ones(4)]))[:3]
    _, xy, Z, _ = vservo.project_points(LOOP_CAM, cP)
    c.set_desired(xy, Z)
    return c


def budget(t=0.5):
    s = vservo.StopRule()
    s.feature_error = 1e-9
    s.max_time_s = t
    return s


def test_p7_a_camera_delivering_3_points_to_a_4_point_loop_ends_failed_with_the_counts_and_names():
    robot = StillRobot()
    loop = vservo.ServoLoop(robot, PointsCamera(3), vservo.PassThroughExtractor(4))
    r = loop.run(ibvs_controller(), budget())
    assert r.status == vservo.RunStatus.Failed and r.last_step == vservo.StepStatus.InvalidInput
    assert "'pass_through' measured 3 points" in r.message and "declares 4 points" in r.message, r.message
    assert "points_camera" in r.message and robot.stops >= 1


def test_p7_a_camera_that_never_delivers_says_so_when_the_budget_runs_out():
    loop = vservo.ServoLoop(StillRobot(), SilentCamera(), vservo.PassThroughExtractor(4))
    r = loop.run(ibvs_controller(), budget(0.3))
    assert r.status == vservo.RunStatus.MaxIterations and r.frames == 0
    assert "camera 'silent_camera' delivered no frame in 30 cycles" in r.message, r.message


def test_p10_a_send_returning_a_string_names_the_class_the_method_the_value_and_what_was_expected():
    class ChattyRobot(StillRobot):
        def send(self, command): return "ok"
    robot = ChattyRobot()
    loop = vservo.ServoLoop(robot, PointsCamera(), vservo.PassThroughExtractor(4))
    with pytest.raises(TypeError, match=r"ChattyRobot\.send\(\) returned 'ok' \(str\); expected a StepStatus or None"):
        loop.run(ibvs_controller(), budget())
    assert robot.stops >= 1

    class OddCamera(PointsCamera):
        def grab(self, request, frame): return 3.5
    with pytest.raises(TypeError, match=r"OddCamera\.grab\(\) returned 3\.5 \(float\); expected a FrameStatus or None"):
        vservo.ServoLoop(StillRobot(), OddCamera(), vservo.PassThroughExtractor(4)).run(ibvs_controller(), budget())

    class NoPeriod(StillRobot):
        def period_s(self): return "fast"
    with pytest.raises(TypeError, match=r"NoPeriod\.period_s\(\) returned 'fast' \(str\); expected a number"):
        vservo.ServoLoop(NoPeriod(), PointsCamera(), vservo.PassThroughExtractor(4))


def test_p13_loop_result_has_the_runs_duration_and_the_end_time_under_names_that_say_so():
    robot = StillRobot(0.01)
    loop = vservo.ServoLoop(robot, PointsCamera(), vservo.PassThroughExtractor(4))
    first = loop.run(ibvs_controller(), budget(0.5))
    second = loop.run(ibvs_controller(), budget(0.2))
    assert first.duration_s == pytest.approx(first.cycles * 0.01) and first.duration_s == pytest.approx(0.5)
    assert second.duration_s == pytest.approx(0.2)  # this run only, though the loop's clock goes on
    assert second.end_time_s == pytest.approx(0.7) and second.time_s == second.end_time_s
    # simulated timing: no wall-clock timing
    assert first.timing.compute.count == 0 and np.isnan(first.timing.compute.p50_s)
    assert "duration_s=0.5" in repr(first)


def test_p13_a_wall_clock_run_reports_its_timing_p50_p99_jitter_age_latency_misses():
    settings = vservo.LoopSettings()
    settings.timing = vservo.LoopTiming.WallClock
    loop = vservo.ServoLoop(StillRobot(0.005), PointsCamera(), vservo.PassThroughExtractor(4), settings)
    t0 = time.monotonic()
    r = loop.run(ibvs_controller(), budget(0.2))
    wall = time.monotonic() - t0
    assert r.status == vservo.RunStatus.MaxIterations
    assert 0.19 < r.duration_s <= wall + 1e-3  # the run's length, not the monotonic clock's reading
    assert r.end_time_s == pytest.approx(time.monotonic(), abs=5.0)
    t = r.timing
    for d in (t.compute, t.jitter, t.image_age, t.latency):
        assert d.count > 0 and 0.0 <= d.p50_s <= d.p99_s <= d.max_s < 1.0, d
    assert t.compute.count == r.cycles and t.latency.count == r.frames - 1  # the stop cycle's frame is not sent
    assert isinstance(t.deadline_misses, int) and t.deadline_misses >= 0 and t.failed_frames == 0


def test_p12_the_waiting_main_thread_does_not_burn_cpu_during_a_wall_clock_run():
    # A 1 s wall-clock run at 100 Hz with empty Python callbacks: the calling thread only waits.
    settings = vservo.LoopSettings()
    settings.timing = vservo.LoopTiming.WallClock
    loop = vservo.ServoLoop(StillRobot(0.01), PointsCamera(), vservo.PassThroughExtractor(4), settings)
    c0 = time.thread_time()
    r = loop.run(ibvs_controller(), budget(1.0))
    main_cpu = time.thread_time() - c0
    assert r.duration_s > 0.99
    assert main_cpu < 0.1, f"the waiting main thread used {main_cpu:.3f} s of CPU in a 1 s run"


# ---------------------------------------------------------------- P8: the real-images example


def write_pgm(path, image):
    h, w = image.shape
    path.write_bytes(b"P5\n%d %d\n255\n" % (w, h) + image.tobytes())


def dot_sequence(folder, first=1, n=5):
    """A dot moving right, as a ViSP-like sequence numbered from `first`."""
    folder.mkdir()
    for k in range(n):
        write_pgm(folder / f"image.{first + k:04d}.pgm",
                  render([vservo.FlatPolygon(disc([193.0 + 2 * k, 87.0], 8.0), level=30.0)], 320, 240))


def test_p8_the_docs_real_images_example_tracks_a_sequence_numbered_from_1(tmp_path, monkeypatch, capsys):
    dot_sequence(tmp_path / "seq", first=1)
    monkeypatch.chdir(tmp_path)
    # as examples/python/track_dot_sequence.py (docs/python.md, "Real images"), on a sequence numbered from 1
    cam = vservo.CameraIntrinsics(600, 600, 160, 120, 320, 240,
                                  distortion=vservo.LensDistortion(k1=-0.2, k2=0.05))
    dot = vservo.DotTracker(vservo.DotTrackerSettings(), cam)
    for k, f in enumerate(vservo.frames(vservo.ImageFileSource("seq/image.%04d.pgm"))):  # uint8 (H, W) images
        ok = dot.initialise(f.image, [193, 87]) if k == 0 else dot.track(f.image)   # k counts delivered frames
        print(f.index, f.capture_time_s, dot.status, dot.centroid, dot.normalized)  # px; undistorted
    assert ok and dot.status == vservo.FeatureStatus.Ok and dot.lost_frames == 0
    assert np.linalg.norm(dot.centroid - [201.0, 87.0]) < 0.3
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 5 and lines[0].startswith("1 ")  # file 0 is missing: the first frame's index is 1
    # the old example (`if f.index == 0`) never initialised the tracker on such a sequence
    old = vservo.DotTracker(vservo.DotTrackerSettings(), cam)
    for f in vservo.frames(vservo.ImageFileSource("seq/image.%04d.pgm")):
        old.initialise(f.image, [193, 87]) if f.index == 0 else old.track(f.image)
    assert old.status == vservo.FeatureStatus.NotFound


def test_p8_frame_index_counts_failed_frames_and_steps_as_its_docstring_says(tmp_path):
    dot_sequence(tmp_path / "seq", first=1, n=6)
    s = vservo.ImageSourceSettings()
    s.step = 2
    indices = [f.index for f in vservo.frames(vservo.ImageFileSource(str(tmp_path / "seq/image.%04d.pgm"), s))]
    assert indices == [2, 4, 6]  # file 0 missing (a failed frame, skipped), then every second file
    assert "(0, 1, ...)" not in vservo.Frame.index.__doc__ and "not with index == 0" in vservo.Frame.index.__doc__


def test_p12_frames_of_a_threaded_camera_wait_for_the_next_frame_without_burning_the_cpu(tmp_path):
    dot_sequence(tmp_path / "seq", first=0, n=8)
    cam = vservo.ThreadedCamera(vservo.ImageFileSource(str(tmp_path / "seq/image.%04d.pgm")), 20.0)
    cam.start()
    w0, c0 = time.monotonic(), time.thread_time()
    got = []
    for f in vservo.frames(cam):  # NoFrame between two captures: polled again after a sleep
        got.append(f.index)
        if len(got) == 5:
            break
    wall, cpu = time.monotonic() - w0, time.thread_time() - c0
    cam.stop()
    assert got == sorted(got) and wall > 0.15
    assert cpu < 0.3 * wall, f"the waiting thread used {cpu:.3f} s of CPU in {wall:.3f} s"


# ---------------------------------------------------------------- P9: wrong lengths, non-finite poses


def test_p9_joint_vectors_of_the_wrong_length_raise_value_error_naming_the_argument():
    arm = vservo.denso_vs6556g()
    for call in (lambda q: arm.fk(q), lambda q: arm.jacobian(q), lambda q: arm.jacobian_flange(q),
                 lambda q: arm.link_pose(q, 2), lambda q: arm.limit_margins(q), lambda q: arm.within_limits(q)):
        with pytest.raises(ValueError, match=r"q: expected shape \(6,\), got \(5,\)"):
            call(np.zeros(5))
    with pytest.raises(ValueError, match=r"q_dot: expected shape \(6,\), got \(7,\)"):
        arm.jacobian_derivative(np.zeros(6), np.zeros(7))


def test_p9_non_finite_poses_and_rotations_raise_value_error_naming_the_argument():
    with pytest.raises(ValueError, match=r"t: not finite"):
        vservo.pose([np.nan, 0, 0])
    with pytest.raises(ValueError, match=r"thetau: not finite"):
        vservo.pose([0, 0, 0], [0, np.inf, 0])
    with pytest.raises(ValueError, match=r"yaw: not finite"):
        vservo.rotation_from_rpy(0.0, 0.0, np.nan)
    with pytest.raises(ValueError, match=r"xi: not finite"):
        vservo.exp_se3([0, 0, 0, np.nan, 0, 0])
    with pytest.raises(ValueError, match=r"cV: not finite"):
        vservo.integrate_body_twist(np.eye(4), [np.nan, 0, 0, 0, 0, 0], 0.1)
    with pytest.raises(ValueError, match=r"dt: not finite"):
        vservo.integrate_body_twist(np.eye(4), np.zeros(6), np.inf)
    with pytest.raises(ValueError, match=r"wMc: not finite"):
        vservo.integrate_body_twist(np.full((4, 4), np.nan), np.zeros(6), 0.1)


def test_p9_counts_beyond_what_the_library_can_hold_raise_value_error_not_memory_error_or_overflow():
    # found by the hypothesis suite (test_properties.py)
    with pytest.raises(ValueError, match=r"n_points: at most 100000 points, got 2147483648"):
        vservo.PointIbvs(vservo.PointIbvsSettings(), 2**31)
    with pytest.raises(ValueError, match=r"points: expected 0 to 1000000, got -1"):
        vservo.Measurements(-1, 0)
    with pytest.raises(ValueError, match=r"lines: expected 0 to 1000000, got -1"):
        vservo.PassThroughExtractor(4, -1)
    with pytest.raises(ValueError, match=r"size: a joint_velocity command has 1 to 8 values"):
        vservo.HoldStill(vservo.CommandKind.JointVelocity, 100)
    with pytest.raises(ValueError, match=r"size: a camera_twist command has 6 values, got 3"):
        vservo.HoldStill(vservo.CommandKind.CameraTwist, 3)


# ---------------------------------------------------------------- P11: one line layout


def test_p11_measurements_lines_have_the_layout_of_i4r_edges_one_line_per_row():
    lines, valid = goal_edges()
    assert lines.shape == (16, 3)
    m = vservo.Measurements(4, 16)
    m.lines = lines
    np.testing.assert_array_equal(m.lines, lines)
    with pytest.raises(ValueError, match=r"lines: expected shape \(16, 3\), got \(3, 16\)"):
        m.lines = lines.T.copy()
    uv = np.arange(8.0).reshape(2, 4)
    m.set_points(uv, uv / 100)
    m2 = vservo.Measurements()
    m2.set_points(uv, uv / 100)
    m2.set_lines(lines[:5], [vservo.FeatureStatus.Ok] * 4 + [vservo.FeatureStatus.NotFound])
    assert m2.line_count == 5 and m2.point_count == 4  # the points are kept
    np.testing.assert_array_equal(m2.uv, uv)
    np.testing.assert_array_equal(m2.lines, lines[:5])
    assert m2.line_status[4] == vservo.FeatureStatus.NotFound


class I4rJointRobot(vservo.Robot):
    """The I4R commanded in joint velocities, its pose from the forward kinematics (the plant)."""
    def __init__(self, q, pose, dt=0.01):
        super().__init__()
        self.q, self.pose, self.dt = np.array(q, float), pose, dt
    def name(self): return "py_i4r"
    def accepts(self): return [vservo.CommandKind.JointVelocity]
    def period_s(self): return self.dt
    def send(self, command):
        self.q = self.q + self.dt * command.value
        fk = vservo.i4r_forward_kinematics(I4R, self.q, self.pose)
        if not fk.working():
            return vservo.StepStatus.KinematicsFailed
        self.pose = fk.pose
    def state(self, s):
        s.q = self.q
    def stop(self): pass


class I4rEdgeCamera(vservo.CameraSource):
    """The 16 rod edges of the robot's pose, delivered as lines (m, 3) by a Python camera."""
    def __init__(self, robot):
        super().__init__()
        self.robot = robot
    def name(self): return "py_i4r_edges"
    def grab(self, request, frame):
        lines, valid = vservo.i4r_edges(I4R, I4R_CAM, I4R_cMb, self.robot.q, self.robot.pose)
        frame.has_features, frame.capture_time_s = True, request.time_s
        frame.features.set_lines(lines, [vservo.FeatureStatus.Ok if v else vservo.FeatureStatus.NotFound for v in valid])
        return vservo.FrameStatus.New


def test_p11_the_i4r_servoes_from_lines_of_a_python_camera_in_the_servo_loop():
    _, q0 = vservo.i4r_inverse_kinematics(I4R, I4R_START)
    robot = I4rJointRobot(q0, I4R_START)
    ctl = vservo.LegEdgeController(leg_edge_model(), vservo.LegEdgeSettings())
    ctl.set_desired(*goal_edges())
    loop = vservo.ServoLoop(robot, I4rEdgeCamera(robot), vservo.PassThroughExtractor(0, 16))
    stop = vservo.StopRule()
    stop.feature_error, stop.max_time_s = 1e-4, 20.0
    r = loop.run(ctl, stop)
    assert r.status == vservo.RunStatus.Converged, (r.status, r.message)
    assert np.linalg.norm(robot.pose.E - I4R_GOAL.E) < 1e-3 and abs(robot.pose.theta - I4R_GOAL.theta) < 1e-3
