"""The worker process of test_properties.py: builds hostile arguments from their descriptions
(numpy arrays of any dtype, shape, layout and values are built here, since pickling a strided view
would give a contiguous copy) and calls one public function of vservo with them, answering how it
ended: ("returned", summary), ("raised", exception type name, message). A crash or a hang is seen
by the parent as a dead or silent worker.

Protocol: the parent writes pickled (target, [argument descriptions]) messages, each preceded by
its length as 8 decimal digits, on stdin; the worker answers likewise on stdout.
"""
import pickle
import sys

import numpy as np

import vservo

CAM = vservo.CameraIntrinsics(300, 300, 100, 80, 200, 160)
DCAM = vservo.CameraIntrinsics(300, 300, 100, 80, 200, 160, distortion=vservo.LensDistortion(k1=-0.2, k2=0.05))
ARM = vservo.denso_vs6556g()
I4R = vservo.I4rModel()
I4R_POSE = vservo.I4rPose([0.0, 0.0, -0.95], 0.0)
I4R_cMb = vservo.pose([0, 0, 0], [np.pi, 0, 0])


def build(d):
    """An argument from its description."""
    kind = d[0]
    if kind == "value":
        return d[1]
    if kind == "array":
        _, dtype, shape, fill, layout = d
        n = int(np.prod(shape)) if shape else 1
        if layout == "strided":  # every second element of a twice-as-long first axis
            big = (shape[0] * 2,) + tuple(shape[1:]) if shape else (2,)
            base = filled(dtype, big, fill)
            return base[::2] if shape else base[0]
        if layout == "transposed":
            return filled(dtype, tuple(reversed(shape)), fill).T
        a = filled(dtype, shape, fill)
        if layout == "fortran":
            a = np.asfortranarray(a)
        elif layout == "readonly":
            a.setflags(write=False)
        elif layout == "list":
            a = a.tolist()
        elif layout == "0d" and n >= 1:
            a = a.reshape(-1)[0]
        return a
    raise ValueError(f"unknown argument kind {kind!r}")


def filled(dtype, shape, fill):
    n = int(np.prod(shape)) if shape else 1
    vals = [fill[i % len(fill)] for i in range(n)] if fill else [0] * n
    if dtype in ("float64", "float32", "complex128"):
        a = np.array(vals, dtype=np.float64).astype(dtype)
    elif dtype == "bool":
        a = np.array([bool(v) for v in vals])
    elif dtype == "object":
        a = np.array(vals, dtype=object)
    else:
        info = np.iinfo(dtype)
        a = np.array([int(min(max(v, info.min), info.max)) if np.isfinite(v) else 0 for v in vals]).astype(dtype)
    return a.reshape(shape)


def ibvs():
    law = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)
    law.set_desired(np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]]), np.ones(4))
    return law


def leg_edge():
    lm = vservo.LegEdgeModel()
    lm.kinematics, lm.camera, lm.cMb = I4R, vservo.CameraIntrinsics(600, 600, 512, 384, 1024, 768), I4R_cMb
    return vservo.LegEdgeIbvs(lm, vservo.LegEdgeSettings())


def initialised_dot():
    return vservo.DotTracker(vservo.DotTrackerSettings(), CAM)


# name -> (number of hostile arguments, function of them). Every public function that takes an
# array (or an index), with the other arguments valid.
TARGETS = {
    # geometry
    "skew": (1, lambda a: vservo.skew(a)),
    "exp_so3": (1, lambda a: vservo.exp_so3(a)),
    "log_so3": (1, lambda a: vservo.log_so3(a)),
    "exp_se3": (1, lambda a: vservo.exp_se3(a)),
    "log_se3": (1, lambda a: vservo.log_se3(a)),
    "twist_transform": (1, lambda a: vservo.twist_transform(a)),
    "integrate_body_twist": (3, lambda a, b, c: vservo.integrate_body_twist(a, b, c)),
    "rotation_angle": (1, lambda a: vservo.rotation_angle(a)),
    "rotation_from_rpy": (3, lambda a, b, c: vservo.rotation_from_rpy(a, b, c)),
    "pose": (2, lambda a, b: vservo.pose(a, b)),
    "left_jacobian_so3": (1, lambda a: vservo.left_jacobian_so3(a)),
    "right_jacobian_se3": (1, lambda a: vservo.right_jacobian_se3(a)),
    # camera
    "CameraIntrinsics": (6, lambda a, b, c, d, e, f: vservo.CameraIntrinsics(a, b, c, d, e, f)),
    "to_normalized": (1, lambda a: DCAM.to_normalized(a)),
    "to_pixel": (1, lambda a: CAM.to_pixel(a)),
    "image_pixel": (1, lambda a: DCAM.image_pixel(a)),
    "normalized_from_image": (1, lambda a: DCAM.normalized_from_image(a)),
    "ideal_from_image": (1, lambda a: DCAM.ideal_from_image(a)),
    "image_from_ideal": (1, lambda a: DCAM.image_from_ideal(a)),
    "contains": (1, lambda a: CAM.contains(a)),
    "distort": (1, lambda a: DCAM.distortion.distort(a)),
    "undistort": (1, lambda a: DCAM.distortion.undistort(a)),
    "distortion_jacobian": (1, lambda a: DCAM.distortion.jacobian(a)),
    "project": (1, lambda a: vservo.project(DCAM, a)),
    "project_points": (1, lambda a: vservo.project_points(CAM, a)),
    # features
    "point_interaction_matrix": (3, lambda a, b, c: vservo.point_interaction_matrix(a, b, c)),
    "stacked_point_interaction": (2, lambda a, b: vservo.stacked_point_interaction(a, b)),
    "cylinder_edges": (3, lambda a, b, c: vservo.cylinder_edges(a, b, c)),
    "pixel_line": (2, lambda a, b: vservo.pixel_line(a, b)),
    "six_features": (1, lambda a: vservo.six_features(a)),
    "six_feature_error": (2, lambda a, b: vservo.six_feature_error(a, b)),
    "six_feature_jacobian": (1, lambda a: vservo.six_feature_jacobian(a)),
    "six_feature_interaction": (2, lambda a, b: vservo.six_feature_interaction(a, b)),
    "normalized_points": (1, lambda a: vservo.normalized_points(a)),
    "wrap_to_pi": (1, lambda a: vservo.wrap_to_pi(a)),
    # control laws
    "PointIbvs.set_desired": (2, lambda a, b: ibvs().set_desired(a, b)),
    "PointIbvs.step": (2, lambda a, b: ibvs().step(a, b)),
    "PointIbvs(n)": (1, lambda a: vservo.PointIbvs(vservo.PointIbvsSettings(), a)),
    "PointAibvs(n)": (1, lambda a: vservo.PointAibvs(vservo.AibvsSettings(), a)),
    "PointIbvsController(n)": (1, lambda a: vservo.PointIbvsController(vservo.PointIbvsSettings(), a)),
    "HoldStill": (1, lambda a: vservo.HoldStill(vservo.CommandKind.JointVelocity, a)),
    "LegEdgeIbvs.step": (2, lambda a, b: leg_edge().step(a, b)),
    "LegEdgeIbvs.set_desired": (2, lambda a, b: leg_edge().set_desired(a, b)),
    "LegEdgeIbvs.edge_error": (1, lambda a: leg_edge().edge_error(a)),
    "LegEdgeIbvs.used_edge": (1, lambda a: leg_edge().used_edge(a)),
    "edge_index": (3, lambda a, b, c: vservo.edge_index(a, b, c)),
    # robots
    "i4r_inverse_kinematics": (1, lambda a: vservo.i4r_inverse_kinematics(I4R, vservo.I4rPose(a, 0.0))),
    "i4r_forward_kinematics": (1, lambda a: vservo.i4r_forward_kinematics(I4R, a)),
    "i4r_inverse_differential": (1, lambda a: vservo.i4r_inverse_differential(I4R, a, I4R_POSE)),
    "i4r_arm_tip": (2, lambda a, b: vservo.i4r_arm_tip(I4R, a, b)),
    "i4r_rod": (2, lambda a, b: vservo.i4r_rod(I4R, a, b, 0.3, I4R_POSE)),
    "i4r_edges": (2, lambda a, b: vservo.i4r_edges(I4R, CAM, a, b, I4R_POSE)),
    "SerialArm.fk": (1, lambda a: ARM.fk(a)),
    "SerialArm.link_pose": (2, lambda a, b: ARM.link_pose(a, b)),
    "SerialArm.jacobian": (1, lambda a: ARM.jacobian(a)),
    "SerialArm.jacobian_derivative": (2, lambda a, b: ARM.jacobian_derivative(a, b)),
    "SerialArm.ik_all": (2, lambda a, b: ARM.ik_all(a, b)),
    "SerialArm.ik_nearest": (2, lambda a, b: ARM.ik_nearest(a, b)),
    "SerialArm.limit_margins": (1, lambda a: ARM.limit_margins(a)),
    "polar_coordinates": (2, lambda a, b: vservo.polar_coordinates(a, b)),
    "workspace_margin": (1, lambda a: vservo.workspace_margin(vservo.WorkspaceBounds(), a)),
    # the loop's data
    "Command": (1, lambda a: vservo.Command(vservo.CommandKind.CameraTwist, a)),
    "RobotState.q": (1, lambda a: setattr(vservo.RobotState(), "q", a)),
    "RobotState.bMc": (1, lambda a: setattr(vservo.RobotState(), "bMc", a)),
    "Measurements": (2, lambda a, b: vservo.Measurements(a, b)),
    "Measurements.resize": (2, lambda a, b: vservo.Measurements().resize(a, b)),
    "PassThroughExtractor": (2, lambda a, b: loop_with_extractor(vservo.PassThroughExtractor(a, b))),
    "Measurements.set_points": (3, lambda a, b, c: vservo.Measurements().set_points(a, b, c)),
    "Measurements.set_lines": (1, lambda a: vservo.Measurements().set_lines(a)),
    "Measurements.lines": (1, lambda a: setattr(vservo.Measurements(0, 16), "lines", a)),
    "Frame.image": (1, lambda a: setattr(vservo.Frame(), "image", a)),
    "FreeCameraRobot": (2, lambda a, b: vservo.FreeCameraRobot(a, b)),
    "predict_points": (2, lambda a, b: vservo.predict_points(a, b)),
    # images
    "DotTracker.initialise": (2, lambda a, b: initialised_dot().initialise(a, b)),
    "DotTracker.track": (1, lambda a: initialised_dot().track(a)),
    "CornerPointTracker.initialise": (2, lambda a, b: vservo.CornerPointTracker(vservo.CornerPointTrackerSettings(), CAM).initialise(a, b)),
    "LineTracker.initialise": (3, lambda a, b, c: vservo.LineTracker(vservo.LineTrackerSettings(), CAM).initialise(a, b, c)),
    "AprilTagDetector.detect": (2, lambda a, b: vservo.AprilTagDetector(vservo.AprilTagSettings(), CAM).detect(a, b)),
    "CornerTracker.track_sequence": (2, lambda a, b: vservo.CornerTracker(vservo.CornerTrackerSettings()).track_sequence(a, b)),
    "FlatPolygon": (1, lambda a: vservo.FlatPolygon(a, 30.0)),
    "TrackedEdge": (3, lambda a, b, c: vservo.TrackedEdge(a, b, c)),
    "render_polygons": (1, lambda a: render(a)),
    "track_edge": (1, lambda a: vservo.track_edge(a, predicted_edge())),
    "CornerTracker.initialise": (2, lambda a, b: vservo.CornerTracker(vservo.CornerTrackerSettings()).initialise(a, b)),
    "detect_pattern": (1, lambda a: vservo.detect_pattern(a, vservo.CalibrationSettings())),
    "hand_eye_residuals": (3, lambda a, b, c: vservo.hand_eye_residuals([a], [b], c)),
}


def loop_with_extractor(extractor):
    robot = vservo.FreeCameraRobot(np.eye(4), 0.01)
    settings = vservo.PointCameraSettings()
    settings.camera = CAM
    return vservo.ServoLoop(robot, vservo.PointCamera(settings, np.zeros((3, 4)), robot), extractor)


def predicted_edge():
    return vservo.TrackedEdge([1.0, 0.0, -30.0], [30.0, 5.0], [30.0, 40.0])


def render(points):
    s = vservo.RenderSettings()
    s.width, s.height = 64, 48
    return vservo.SceneRenderer(s).render_polygons([vservo.FlatPolygon(points, 30.0)])


def summary(r):
    """A short, picklable description of a return value."""
    if isinstance(r, np.ndarray):
        return ("ndarray", r.dtype.str, r.shape)
    if isinstance(r, (tuple, list)):
        return (type(r).__name__, [summary(x) for x in r[:4]])
    return type(r).__name__


def call(target, descriptions):
    n, f = TARGETS[target]
    args = [build(d) for d in descriptions]
    try:
        return ("returned", summary(f(*args)))
    except Exception as e:  # every exception is reported; the parent decides which are allowed
        return ("raised", type(e).__name__, str(e)[:300])


def read_message(stream):
    head = stream.read(8)
    if len(head) < 8:
        return None
    return pickle.loads(stream.read(int(head)))


def write_message(stream, obj):
    data = pickle.dumps(obj)
    stream.write(b"%08d" % len(data) + data)
    stream.flush()


def main():
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # nothing but answers on the pipe
    write_message(out, ("ready", sorted(TARGETS)))
    while True:
        msg = read_message(inp)
        if msg is None:
            return
        write_message(out, call(*msg))


if __name__ == "__main__":
    main()
