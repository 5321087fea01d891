"""The planner from numpy inputs, on the DENSO with its constraints; the renderer and the corner
tracker on numpy images."""
import numpy as np

import vservo

OP = np.array([[-0.02, 0.02, 0.02, -0.02], [-0.02, -0.02, 0.02, 0.02], [0.0, 0, 0, 0]])


def hom(P):
    return np.vstack([P, np.ones(P.shape[1])])


def test_the_planner_reaches_the_desired_image_and_reports_each_stage():
    c0Mo = vservo.pose([0.01, -0.005, 0.4], [0.05, -0.04, 0.1])
    cdMo = vservo.pose([0.0, 0.0, 0.3], [0.0, 0.0, 0.5236])
    c0P = (c0Mo @ hom(OP))[:3]
    s_star = vservo.normalized_points((cdMo @ hom(OP))[:3])
    settings = vservo.PlannerSettings()
    settings.camera = vservo.CameraIntrinsics(440, 440, 120, 187, 320, 240)
    settings.profile = vservo.VelocityProfile(vservo.ProfileShape.HalfSine, 10.0)
    result = vservo.TrajectoryPlanner(settings).plan(c0P, s_star)
    assert result.status == vservo.PlanStatus.Reached, result.message
    assert [s.name for s in result.stages] == ["rotation", "translation"]
    assert all(s.solver_converged and s.iterations > 0 for s in result.stages)
    assert result.max_pixel_error < settings.reach_tolerance_px
    # Playing the plan: the camera's final pose gives the desired image.
    c0Mc = result.plan.displacement_at(result.plan.duration())
    s_end = vservo.normalized_points((np.linalg.inv(c0Mc) @ hom(c0P))[:3])
    np.testing.assert_allclose(s_end, s_star, atol=2e-3)
    np.testing.assert_allclose(s_end, result.s_final, atol=1e-9)


def test_planning_on_the_denso_respects_its_joint_limits_and_workspace():
    arm = vservo.denso_vs6556g()
    q0 = np.radians([0, 20, 80, 0, 60, 0])
    eMc = np.eye(4)
    bMc0 = arm.fk(q0) @ eMc
    c0Mo = vservo.pose([0.01, -0.01, 0.3], [0.05, 0.03, 0.2])
    cdMo = vservo.pose([0.0, 0.0, 0.25], [0.0, 0.0, 0.0])
    c0P = (c0Mo @ hom(OP))[:3]
    s_star = vservo.normalized_points((cdMo @ hom(OP))[:3])
    joints = vservo.ArmJointLimitConstraint(arm, eMc, q0, np.radians(2))
    work = vservo.WorkspaceConstraint(vservo.default_workspace(arm, eMc))
    settings = vservo.PlannerSettings()
    settings.camera = vservo.CameraIntrinsics(440, 440, 160, 120, 320, 240)
    result = vservo.TrajectoryPlanner(settings).plan(c0P, s_star, bMc0, [joints, work])
    assert result.status in (vservo.PlanStatus.Reached, vservo.PlanStatus.NotReached), result.message
    assert result.min_constraint_margin >= -1e-6
    # Along the plan, the IK of every camera pose stays inside the limits.
    q = q0
    for t in np.linspace(0, result.plan.duration(), 21):
        bMe = bMc0 @ result.plan.displacement_at(t) @ np.linalg.inv(eMc)
        st, q, _ = arm.ik_nearest(bMe, q, vservo.IkLimits.Ignore)
        assert st == vservo.IkStatus.Ok
        assert arm.within_limits(q, 1e-6)


def test_the_corner_tracker_finds_the_rendered_corners_to_sub_pixel_accuracy():
    cam = vservo.CameraIntrinsics(440, 440, 160, 120, 320, 240)
    rs = vservo.RenderSettings()
    rs.width, rs.height, rs.noise_std, rs.seed = 320, 240, 1.0, 3
    renderer = vservo.SceneRenderer(rs)
    poses = [vservo.pose([0.002 * k, -0.001 * k, 0.35], [0.02, -0.03, 0.1 + 0.01 * k]) for k in range(5)]
    images = np.stack([renderer.render_polygons(vservo.corner_target_polygons(cam, cMo, 0.06)) for cMo in poses])
    assert images.dtype == np.uint8 and images.shape == (5, 240, 320)
    truth = [vservo.project_points(cam, (cMo @ hom(OP * 1.5))[:3])[0] for cMo in poses]
    guess = truth[0] + 3.0
    uv, status = vservo.CornerTracker().track_sequence(images, guess)
    assert uv.shape == (5, 2, 4) and status.shape == (5, 4)
    assert (status == int(vservo.CornerStatus.Ok)).all()
    err = max(np.abs(uv[k] - truth[k]).max() for k in range(5))
    assert err < 0.3, err
    # One frame at a time gives the same.
    t = vservo.CornerTracker()
    uv0, st0 = t.initialise(images[0], guess)
    np.testing.assert_array_equal(uv0, uv[0])
    assert st0 == [vservo.CornerStatus.Ok] * 4


def test_a_python_camera_source_of_rendered_images_drives_the_loop_through_the_corner_tracker():
    cam = vservo.CameraIntrinsics(440, 440, 160, 120, 320, 240)
    rs = vservo.RenderSettings()
    rs.width, rs.height, rs.noise_std, rs.seed = 320, 240, 0.5, 5
    renderer = vservo.SceneRenderer(rs)
    side = 0.06
    oP = OP * 1.5  # the target's corners (+-side/2)
    start = np.linalg.inv(vservo.pose([0.01, -0.008, 0.36], [0.03, -0.02, 0.15]))  # bMc, b = o
    goal = np.linalg.inv(vservo.pose([0.0, 0.0, 0.3]))
    robot = vservo.FreeCameraRobot(start, 1.0 / 30)

    class RenderedCamera(vservo.CameraSource):
        frames = 0
        def name(self): return "rendered"
        def grab(self, request, frame):
            frame.image = renderer.render_polygons(vservo.corner_target_polygons(cam, np.linalg.inv(robot.bMc), side))
            frame.capture_time_s = request.time_s
            frame.index = RenderedCamera.frames
            RenderedCamera.frames += 1
            return vservo.FrameStatus.New

    uv0 = vservo.project_points(cam, (np.linalg.inv(start) @ hom(oP))[:3])[0]
    uv_star, xy_star, Z_star, _ = vservo.project_points(cam, (np.linalg.inv(goal) @ hom(oP))[:3])
    extractor = vservo.CornerExtractor(vservo.CornerTrackerSettings(), cam)
    extractor.reinitialise(uv0 + 2.0)
    depth = vservo.PointDepthSettings()
    depth.source = vservo.DepthSource.Desired
    law = vservo.PointIbvsSettings()
    law.lambda_ = 1.0
    ctl = vservo.PointIbvsController(law, 4, depth)
    ctl.set_desired(xy_star, Z_star)
    stop = vservo.StopRule()
    stop.pixel_error_px, stop.max_time_s = 0.5, 15.0
    loop = vservo.ServoLoop(robot, RenderedCamera(), extractor)
    r = loop.run(ctl, stop, desired_uv=uv_star)
    assert r.status == vservo.RunStatus.Converged, r
    assert RenderedCamera.frames == r.frames
    np.testing.assert_allclose(robot.bMc[:3, 3], goal[:3, 3], atol=2e-3)


def test_the_edge_tracker_finds_a_rendered_rod_edge():
    model = vservo.I4rModel()
    cam = vservo.CameraIntrinsics(600, 600, 512, 384, 1024, 768)
    cMb = vservo.pose([0, 0, 0], [np.pi, 0, 0])
    pose = vservo.I4rPose([0.0, 0.0, -0.95], 0.0)
    _, q = vservo.i4r_inverse_kinematics(model, pose)
    rods = []
    for leg in range(4):
        for rod in range(2):
            im = vservo.i4r_image_rod(model, cam, cMb, leg, rod, q[leg], pose)
            assert im.exists and im.visible_px > 50
            rods.append((im, vservo.RodSilhouette(im.p[0], im.p[1], im.a_px, im.b_px, depth=1.0)))
    rs = vservo.RenderSettings()
    rs.noise_std, rs.seed = 1.0, 2
    image = vservo.SceneRenderer(rs).render_rods([r for _, r in rods])
    assert image.shape == (768, 1024) and image.dtype == np.uint8
    im = rods[0][0]
    truth = np.asarray(im.p[0]) / np.linalg.norm(im.p[0][:2])
    # A coarse prediction 2 px and 0.5 deg off (turned about the rod's middle); the initialisation
    # (LSD + moving edges) finds the edge.
    mid = (np.asarray(im.a_px) + np.asarray(im.b_px)) / 2
    a = np.radians(0.5)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    n = R @ truth[:2]
    coarse = np.append(n, -n @ mid + truth[:2] @ mid + truth[2] + 2.0)
    found = vservo.initialise_edge(image, vservo.TrackedEdge(coarse, im.a_px, im.b_px))
    assert found.status == vservo.EdgeStatus.Ok and found.inliers > 20
    line = found.line / np.linalg.norm(found.line[:2])
    if line @ truth < 0:
        line = -line
    assert np.degrees(np.arccos(min(1.0, abs(line[:2] @ truth[:2])))) < 0.2
    assert abs(line @ np.append(mid, 1.0) - truth @ np.append(mid, 1.0)) < 0.5  # px, at the rod's middle
    tracked = vservo.track_edge(image, found)  # the next frame (the same image): the same edge
    assert tracked.status == vservo.EdgeStatus.Ok
    assert abs(tracked.line @ np.append(mid, 1.0) - found.line @ np.append(mid, 1.0)) < 0.05  # px
