"""Real cameras and real images from Python: the lens model against its closed form and finite
differences, the image sources on files (a corrupt one among them), the line, dot and corner
trackers against rendered images with a known answer, AprilTags and calibration on ViSP's real
images (visp-images-data) against their ground truth and ViSP's published intrinsics, hand-eye
calibration on stations built here with a known eMc."""
import pathlib
import time

import numpy as np
import pytest

import vservo

VISP = pathlib.Path("/usr/share/visp-images-data/ViSP-images")


def require_visp():
    if not VISP.is_dir():
        pytest.fail(f"{VISP} is missing: scripts/install-deps.sh installs visp-images-data")


def opencv_distort(d, xy):
    """OpenCV's radial-tangential model written out (independent of the library)."""
    x, y = xy
    r2 = x * x + y * y
    radial = 1 + d.k1 * r2 + d.k2 * r2**2 + d.k3 * r2**3
    return np.vstack([x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
                      y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y])


LENS = vservo.LensDistortion(k1=-0.21, k2=0.08, p1=0.0012, p2=-0.0007, k3=-0.01)


def test_lens_distortion_matches_opencvs_formula_and_undistort_inverts_it():
    rng = np.random.default_rng(3)
    xy = rng.uniform(-0.5, 0.5, (2, 200))
    xd = LENS.distort(xy)
    np.testing.assert_allclose(xd, opencv_distort(LENS, xy), rtol=0, atol=1e-15)
    np.testing.assert_allclose(LENS.undistort(xd), xy, rtol=0, atol=1e-12)


def test_lens_jacobian_matches_central_finite_differences():
    h = 1e-6
    for xy in ([0.1, -0.2], [0.4, 0.3], [-0.35, 0.05]):
        J = LENS.jacobian(xy)
        fd = np.zeros((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            fd[:, j] = ((LENS.distort(np.c_[np.add(xy, e)]) - LENS.distort(np.c_[np.subtract(xy, e)])) / (2 * h))[:, 0]
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)


def test_a_camera_with_distortion_maps_points_through_the_lens_and_back():
    cam = vservo.CameraIntrinsics(600, 590, 320, 240, 640, 480, distortion=LENS)
    assert cam.has_distortion() and cam.validate() == ""
    xy = np.array([[0.2, -0.3, 0.0], [0.1, 0.25, 0.0]])
    uv = cam.image_pixel(xy)
    np.testing.assert_allclose(uv, cam.to_pixel(opencv_distort(LENS, xy)), atol=1e-12)
    np.testing.assert_allclose(cam.normalized_from_image(uv), xy, atol=1e-12)
    np.testing.assert_allclose(cam.image_from_ideal(cam.ideal_from_image(uv)), uv, atol=1e-9)
    assert "k1=-0.21" in repr(cam)
    pinhole = vservo.CameraIntrinsics(600, 590, 320, 240, 640, 480)
    assert not pinhole.has_distortion()
    np.testing.assert_array_equal(pinhole.image_pixel(xy), pinhole.to_pixel(xy))


def test_a_non_finite_coefficient_is_named():
    bad = vservo.LensDistortion(k2=float("nan"))
    assert bad.validate().startswith("k2")
    cam = vservo.CameraIntrinsics(600, 600, 320, 240, 640, 480, distortion=bad)
    assert "k2" in cam.validate()
    with pytest.raises(ValueError, match="camera.distortion.k2|camera.*k2"):
        vservo.LineTracker(vservo.LineTrackerSettings(), cam)


def write_pgm(path, img):
    h, w = img.shape
    path.write_bytes(b"P5\n%d %d\n255\n" % (w, h) + img.tobytes())


def test_image_files_in_natural_order_with_rate_stamps_and_a_corrupt_file_reported(tmp_path):
    for k in (1, 2, 10):
        write_pgm(tmp_path / f"img{k}.pgm", np.full((20, 30), 10 * k, np.uint8))
    (tmp_path / "img3.pgm").write_bytes(b"P5\n30 20\n255\n" + b"\x00" * 7)  # truncated
    settings = vservo.ImageSourceSettings()
    settings.fps = 25.0
    src = vservo.ImageFileSource(str(tmp_path), settings)
    assert isinstance(src, vservo.CameraSource)
    assert [pathlib.Path(f).name for f in src.files] == ["img1.pgm", "img2.pgm", "img3.pgm", "img10.pgm"]
    got = list(vservo.frames(src))
    assert [f.index for f in got] == [0, 1, 3]
    np.testing.assert_allclose([f.capture_time_s for f in got], [0, 0.04, 0.12])
    assert [int(f.image[0, 0]) for f in got] == [10, 20, 100]
    assert got[0].image.shape == (20, 30) and got[0].image.dtype == np.uint8
    strict = vservo.ImageFileSource(str(tmp_path), settings)
    with pytest.raises(RuntimeError, match="img3.pgm"):
        list(vservo.frames(strict, skip_failed=False))


def test_a_pattern_that_matches_nothing_and_a_missing_camera_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match=str(tmp_path)):
        vservo.open_image_source(str(tmp_path / "image.%04d.pgm"))
    with pytest.raises(ValueError, match="/dev/video97"):
        vservo.LiveCameraSource("/dev/video97")
    assert vservo.natural_sort(["a10", "a2", "a1"]) == ["a1", "a2", "a10"]


def test_visps_line_sequence_through_open_image_source():
    require_visp()
    settings = vservo.ImageSourceSettings()
    settings.first = 1
    settings.step = 4
    src = vservo.open_image_source(str(VISP / "line/image.%04d.pgm"), settings)
    assert isinstance(src, vservo.ImageFileSource)
    frames = list(vservo.frames(src))
    assert len(frames) == (len(src.files) + 3) // 4
    assert all(f.image.ndim == 2 for f in frames)


def render(polygons, w=200, h=160, seed=1):
    s = vservo.RenderSettings()
    s.width, s.height, s.noise_std, s.blur_sigma_px, s.background_texture, s.seed = w, h, 0.0, 0.7, 0.0, seed
    return vservo.SceneRenderer(s).render_polygons(polygons)


CAM = vservo.CameraIntrinsics(300, 300, 100, 80, 200, 160)


def test_the_line_tracker_finds_a_rendered_edge_and_follows_it_as_it_moves():
    tracker = vservo.LineTracker(vservo.LineTrackerSettings(), CAM)
    for k in range(8):
        # a dark quadrilateral whose right edge runs from (90 + 2k, -50) to (110 + 2k, 210)
        a, b = np.array([90.0 + 2 * k, -50.0]), np.array([110.0 + 2 * k, 210.0])
        img = render([vservo.FlatPolygon(np.c_[[-50, -50], a, b, [-50, 210]], level=40.0)])
        ok = tracker.initialise(img, a + 0.12 * (b - a) + [3, 0], a + 0.88 * (b - a) - [3, 0]) if k == 0 else tracker.track(img)
        assert ok and tracker.status == vservo.FeatureStatus.Ok, k
        line = tracker.edge.line
        for p in (a + 0.3 * (b - a), a + 0.7 * (b - a)):  # the true edge's points lie on the line
            assert abs(line[:2] @ p + line[2]) < 0.05, (k, line)
    assert tracker.lost_frames == 0


def disc(centre, r, n=96):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.vstack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def test_the_dot_tracker_measures_a_rendered_disc_centroid_and_area():
    tracker = vservo.DotTracker(vservo.DotTrackerSettings(), CAM)
    centre = np.array([80.3, 70.6])
    r = 9.0
    area = 0.5 * 96 * r * r * np.sin(2 * np.pi / 96)
    for k in range(6):
        c = centre + k * np.array([3.1, -1.7])
        img = render([vservo.FlatPolygon(disc(c, r), level=30.0)])
        ok = tracker.initialise(img, c + [1, 1]) if k == 0 else tracker.track(img)
        assert ok, k
        # the centroid of the thresholded blob: within 4 sigma of the tracker's own uncertainty
        # (sqrt(P / 24) r / A, about 0.05 px here; P(> 4 sigma) = exp(-8) for a 2D error)
        assert 0.03 < tracker.sigma_px < 0.08
        assert np.linalg.norm(tracker.centroid - c) < 4 * tracker.sigma_px, (k, tracker.centroid, c, tracker.sigma_px)
        assert tracker.area == pytest.approx(area, rel=0.03)
        assert not tracker.bright
        np.testing.assert_allclose(tracker.normalized, CAM.to_normalized(np.c_[tracker.centroid])[:, 0])
    # a disc's central moments: mu20 = mu02 = r^2 / 4, mu11 = 0 (the thresholded pixels: within 6 %)
    assert tracker.mu20 == pytest.approx(r * r / 4, rel=0.06) and tracker.mu02 == pytest.approx(r * r / 4, rel=0.06)
    assert abs(tracker.mu11) < 0.03 * r * r / 4


def test_the_corner_tracker_finds_a_rendered_square_corner():
    tracker = vservo.CornerPointTracker(vservo.CornerPointTrackerSettings(), CAM)
    for k in range(5):
        corner = np.array([70.4 + 2.5 * k, 60.7 + 1.5 * k])
        img = render([vservo.FlatPolygon(np.c_[corner, corner + [80, 0], corner + [80, 70], corner + [0, 70]], level=220.0)])
        ok = tracker.initialise(img, corner + [2, -2]) if k == 0 else tracker.track(img)
        assert ok, k
        assert np.linalg.norm(tracker.position - corner) < 0.3, (k, tracker.position, corner)


def test_tracker_inputs_are_checked_and_named():
    tracker = vservo.DotTracker(vservo.DotTrackerSettings(), CAM)
    with pytest.raises(TypeError, match="image: expected dtype uint8"):
        tracker.initialise(np.zeros((10, 10)), [5, 5])
    with pytest.raises(ValueError, match="image: expected a grey image"):
        tracker.initialise(np.zeros((10, 10, 3), np.uint8), [5, 5])
    with pytest.raises(ValueError, match="seed"):
        tracker.initialise(np.zeros((10, 10), np.uint8), [5, 5, 5])
    s = vservo.DotTrackerSettings()
    s.min_area_px = -1
    with pytest.raises(ValueError, match="dot tracker: min_area_px"):
        vservo.DotTracker(s, CAM)
    with pytest.raises(ValueError, match="camera.fx: must be"):
        vservo.LineTracker(vservo.LineTrackerSettings(), vservo.CameraIntrinsics())
    bad = vservo.AprilTagSettings()
    bad.family = "37h12"
    with pytest.raises(ValueError, match="37h12"):
        vservo.AprilTagDetector(bad, CAM)


def read_pgm(path):
    """A binary 8-bit PGM (P5) read here, comments allowed."""
    data = path.read_bytes()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    assert fields[0] == b"P5" and int(fields[3]) == 255, path
    w, h = int(fields[1]), int(fields[2])
    return np.frombuffer(data[pos + 1:pos + 1 + w * h], np.uint8).reshape(h, w).copy()


def ground_truth(path, per_tag):
    words = path.read_text().split()
    out = {}
    i = 0
    while i < len(words):
        tag = int(words[i].rsplit("_", 1)[1])
        out[tag] = np.array(words[i + 1:i + 1 + per_tag], float)
        i += 1 + per_tag
    return out


def test_apriltags_of_visps_image_match_the_ground_truth_corners_and_poses():
    require_visp()
    img = read_pgm(VISP / "AprilTag/AprilTag.pgm")
    cam = vservo.CameraIntrinsics(615.1674805, 615.1675415, 312.1889954, 243.4373779, img.shape[1], img.shape[0])
    tags = vservo.AprilTagDetector(vservo.AprilTagSettings(), cam).detect(img, tag_size_m=0.053)
    corners = ground_truth(VISP / "AprilTag/ground_truth_detection.txt", 8)
    poses = ground_truth(VISP / "AprilTag/ground_truth_pose.txt", 6)
    assert sorted(t.id for t in tags) == sorted(corners)
    err, t_err = [], []
    for t in tags:
        vu = corners[t.id].reshape(4, 2)
        err += list(np.linalg.norm(t.corners - vu[:, ::-1].T, axis=0))
        assert t.has_pose
        t_err.append(np.linalg.norm(t.cMo[:3, 3] - poses[t.id][:3]))
    assert np.median(err) < 0.05 and max(err) < 0.2
    assert max(t_err) < 2e-3


def grid36():
    s = vservo.CalibrationSettings()
    s.pattern = vservo.CalibrationPattern.SymmetricCircles
    s.columns = s.rows = 6
    s.spacing_m = 0.03
    s.radial_terms = 2  # four views: k3 and the tangential terms are not determined
    s.tangential = False
    return s


def test_calibration_of_visps_circle_grid_gives_visps_published_intrinsics():
    require_visp()
    files = [str(VISP / f"calibration/grid36-{k:02d}.pgm") for k in range(1, 5)]
    r = vservo.calibrate_from_images(files, grid36())
    assert r.used_views == 4 and r.rms_px < 0.35
    # ViSP's calibration of these four images: fx 548.84, fy 541.05, u0 309.68, v0 246.39 px.
    assert r.camera.fx == pytest.approx(548.84, rel=0.01)
    assert r.camera.fy == pytest.approx(541.05, rel=0.01)
    assert abs(r.camera.u0 - 309.68) < 4 and abs(r.camera.v0 - 246.39) < 4
    assert r.camera.has_distortion() and r.std_dev["k3"] == 0.0 and r.std_dev["fx_px"] > 0
    assert all(v.used and v.rms_px < 0.5 and v.uv.shape == (2, 36) for v in r.views)
    # the same from the detected points, and the views' poses reproject onto them
    again = vservo.calibrate_from_points([vservo.CalibrationView(v.file, v.uv) for v in r.views],
                                         r.camera.width, r.camera.height, grid36())
    assert again.camera.fx == pytest.approx(r.camera.fx, rel=1e-6)
    oP = vservo.pattern_points(grid36())
    v = r.views[0]
    cP = (v.cMo @ np.vstack([oP, np.ones(oP.shape[1])]))[:3]
    uv = r.camera.image_pixel(cP[:2] / cP[2])
    assert np.sqrt(np.mean(np.sum((uv - v.uv) ** 2, axis=0))) == pytest.approx(v.rms_px, rel=1e-3)
    found, uv0 = vservo.detect_pattern(read_pgm(VISP / "calibration/grid36-01.pgm"), grid36())
    assert found and np.abs(uv0 - v.uv).max() < 1e-9


def test_calibration_refuses_an_image_without_the_pattern_naming_it():
    require_visp()
    files = [str(VISP / f"calibration/grid36-{k:02d}.pgm") for k in range(1, 4)] + [str(VISP / "line/image.0001.pgm")]
    with pytest.raises(ValueError, match="line/image.0001.pgm"):
        vservo.calibrate_from_images(files, grid36())


def stations(eMc, n=8, seed=5):
    rng = np.random.default_rng(seed)
    bMo = vservo.pose([0.6, 0.1, 0.0], [0.1, -0.2, 0.3])
    bMe, cMo = [], []
    for _ in range(n):
        b = vservo.pose(rng.uniform(-0.2, 0.2, 3) + [0.4, 0, 0.5], rng.uniform(-0.6, 0.6, 3))
        bMe.append(b)
        cMo.append(np.linalg.inv(b @ eMc) @ bMo)
    return bMe, cMo


def test_hand_eye_recovers_the_camera_in_the_flange_with_every_method():
    eMc = vservo.pose([0.03, -0.02, 0.08], [0.2, 0.1, -1.4])
    bMe, cMo = stations(eMc)
    for method in vservo.HandEyeMethod.__members__.values():
        r = vservo.calibrate_hand_eye(bMe, cMo, method)
        np.testing.assert_allclose(r.eMc, eMc, atol=1e-6, err_msg=method.text)
        assert r.translation_max_m < 1e-6 and r.rotation_max_deg < 1e-4
        assert len(r.rotation_deg) == len(bMe)
    wrong = eMc @ vservo.pose([0.005, 0, 0], [0, 0, 0])
    assert vservo.hand_eye_residuals(bMe, cMo, wrong).translation_max_m > 1e-3
    assert vservo.calibrate_hand_eye(np.array(bMe), np.array(cMo)).eMc.shape == (4, 4)


def test_hand_eye_errors_name_the_cause():
    eMc = vservo.pose([0.03, -0.02, 0.08], [0.2, 0.1, -1.4])
    bMe, cMo = stations(eMc)
    with pytest.raises(ValueError, match="3"):
        vservo.calibrate_hand_eye(bMe[:2], cMo[:2])
    bad = [m.copy() for m in cMo]
    bad[4][0, 0] = 2.0
    with pytest.raises(ValueError, match=r"cMo\[4\]"):
        vservo.calibrate_hand_eye(bMe, bad)
    with pytest.raises(ValueError, match="bMe"):
        vservo.calibrate_hand_eye(np.zeros((3, 3, 3)), cMo)


def test_a_threaded_camera_delivers_a_file_sources_frames_without_waiting(tmp_path):
    for k in range(4):
        write_pgm(tmp_path / f"f{k}.pgm", np.full((8, 8), 50 + k, np.uint8))
    cam = vservo.ThreadedCamera(vservo.ImageFileSource(str(tmp_path)), fps=200.0)
    cam.start()
    seen = []
    deadline = time.monotonic() + 20.0  # 4 frames at 200 frames/s take 20 ms; the bound is for a loaded machine
    while time.monotonic() < deadline:
        captured_before = cam.captured  # read before the grab: a frame published since is taken by it
        status, frame = cam.grab_next()
        assert status != vservo.FrameStatus.Ended
        if status == vservo.FrameStatus.New:
            seen.append(int(frame.image[0, 0]))
        elif status == vservo.FrameStatus.NoFrame and captured_before >= 4:
            break  # all four were published before this grab, which found none pending
        # (Failed: the capture after the last file; a frame may still be pending behind it)
    cam.stop()
    # every frame taken is one of the files, in order; any the loop missed are counted as dropped
    assert seen and seen == sorted(seen) and set(seen) <= {50, 51, 52, 53}
    assert len(seen) + cam.dropped >= 4


def test_a_threaded_camera_refuses_a_python_source():
    class Mine(vservo.CameraSource):
        def name(self):
            return "mine"

        def grab(self, request, frame):
            return vservo.FrameStatus.NoFrame

    with pytest.raises(TypeError, match="Mine"):
        vservo.ThreadedCamera(Mine(), fps=30.0)
    with pytest.raises(ValueError, match="fps"):
        vservo.ThreadedCamera(vservo.ImageFileSource(str(VISP / "line/image.%04d.pgm")), fps=0.0)


def test_a_polygon_of_too_many_vertices_is_refused_when_rendered():
    many = vservo.FlatPolygon(disc([100, 80], 20, 257), level=10.0)
    with pytest.raises(ValueError, match="polygon 0 has 257 vertices"):
        render([many])
    whole = render([vservo.FlatPolygon(disc([100, 80], 20, 256), level=10.0)])
    assert abs(int((whole < 35).sum()) - np.pi * 400) < 0.01 * np.pi * 400  # background 60, disc 10: half way
