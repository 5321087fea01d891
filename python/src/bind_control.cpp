// python/src/bind_control.cpp - the control laws (classic IBVS, AIBVS, the I4R's leg-edge IBVS),
// their settings, the pseudo-inverse's settings and report, the stop rule, and the laws behind
// the Controller interface for the servo loop.
//
// Steps return (StepStatus, command) and never raise for numerical trouble (a NaN, a point behind
// the camera, a singular matrix): the command is zero unless the status is Ok, as in C++. Setup
// (constructors, set_desired) raises ValueError with the library's message.
#include "common.hpp"
#include "vservo/control/aibvs.hpp"
#include "vservo/control/controller.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/leg_edge_controller.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/control/point_controllers.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/stop_rule.hpp"
#include "enums.hpp"

namespace vservo::python {

namespace {

/// A point count from Python: at most kMaxPoints (the library refuses n < 1 itself); a larger n
/// would be a MemoryError at best.
constexpr Eigen::Index kMaxPoints = 100000;
Eigen::Index pointCountArg(Eigen::Index n) {
  if (n > kMaxPoints)
    throwValue("n_points: at most " + std::to_string(kMaxPoints) + " points, got " + std::to_string(n));
  return n;
}

/// The measured edges from numpy: lines (16, 3) pixel-frame lines, valid (16,) booleans (default:
/// all True).
LegEdgeMeasurement readEdges(py::handle lines, py::handle valid) {
  const Eigen::MatrixXd L = readMatrix(lines, "lines", LegEdgeMeasurement::kEdges, 3);
  LegEdgeMeasurement m;
  for (int k = 0; k < LegEdgeMeasurement::kEdges; ++k) {
    m.pixel_lines[k] = L.row(k).transpose();
    m.valid[k] = true;
  }
  if (!valid.is_none()) {
    py::array a = py::array::ensure(valid);
    if (!a || a.ndim() != 1 || a.shape(0) != LegEdgeMeasurement::kEdges || a.dtype().kind() != 'b')
      throwValue("valid: expected a boolean array of shape (16,)");
    py::array_t<bool> b = a;
    auto r = b.unchecked<1>();
    for (int k = 0; k < LegEdgeMeasurement::kEdges; ++k) m.valid[k] = r(k);
  }
  return m;
}

}  // namespace

void bindControl(py::module_& m) {
  py::class_<InverseSettings>(m, "InverseSettings", "How the pseudo-inverse of every law is computed (control/least_squares.hpp).")
      .def(py::init<>())
      .def_readwrite("method", &InverseSettings::method, "Svd, DampedLeastSquares or NormalEquations (default)")
      .def_readwrite("rank_tolerance", &InverseSettings::rank_tolerance, "singular values below this x sigma_max count as 0")
      .def_readwrite("damping", &InverseSettings::damping, "mu of DampedLeastSquares (units of A's singular values)")
      .def_readwrite("max_condition", &InverseSettings::max_condition, "a condition number above this is Singular")
      .def("validate", &InverseSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<InverseReport>(m, "InverseReport", "What the pseudo-inverse did at the last step.")
      .def_readonly("rank", &InverseReport::rank, "numerical rank of the matrix")
      .def_readonly("sigma_max", &InverseReport::sigma_max, "largest singular value")
      .def_readonly("sigma_min", &InverseReport::sigma_min, "smallest singular value (before truncation)")
      .def_readonly("condition", &InverseReport::condition, "sigma_max / sigma_min (infinite when sigma_min == 0). For NormalEquations without fallback this is the square root of the Cholesky condition estimate of A^T A.")
      .def_readonly("used_svd", &InverseReport::used_svd, "true when the singular values were computed exactly");

  // ---- classic IBVS ----
  py::class_<PointIbvsSettings>(m, "PointIbvsSettings", "Classic IBVS: cV = -lambda L^+ (s - s*).")
      .def(py::init<>())
      .def_readwrite("lambda_", &PointIbvsSettings::lambda, "gain lambda, 1/s ('lambda' is a Python keyword)")
      .def_readwrite("interaction", &PointIbvsSettings::interaction, "InteractionAt.Current, Desired or Mean")
      .def_readwrite("inverse", &PointIbvsSettings::inverse, "InverseSettings")
      .def("validate", &PointIbvsSettings::validate, "'' when valid, else 'field: reason'");

  py::class_<PointIbvs>(m, "PointIbvs",
                        "Classic image-based visual servoing with n point features (control/ibvs.hpp).\n"
                        "e = s - s* (normalised points), cV = -lambda L^+ e, cV the camera twist (v, w) in the\n"
                        "camera frame (m/s, rad/s). Preallocated for n points; step() never raises.")
      .def(py::init([](const PointIbvsSettings& s, Eigen::Index n) { return new PointIbvs(s, pointCountArg(n)); }),
           py::arg("settings"), py::arg("n_points"), "ValueError on bad settings or n_points outside 1..100000.")
      .def("set_desired",
           [](PointIbvs& c, Arr xy_star, Arr Z_star) {
             const Eigen::Matrix2Xd s = readMatrix(xy_star, "xy_star", 2, c.size());
             c.setDesired(s, readVector(Z_star, "Z_star", c.size()));
           },
           py::arg("xy_star"), py::arg("Z_star"),
           "Desired normalised points (2 x n) and their depths Z* (n,) m. ValueError on a NaN, a depth <= 0.")
      .def("step",
           [](PointIbvs& c, Arr xy, Arr Z) {
             const Eigen::Matrix2Xd s = readMatrix(xy, "xy", 2, c.size());
             const Eigen::VectorXd z = readVector(Z, "Z", c.size());
             Twist cV;
             const StepStatus st = c.step(s, z, cV);
             return py::make_tuple(st, cV);
           },
           py::arg("xy"), py::arg("Z"),
           "One step from the current normalised points xy (2 x n, float64) and depths Z (n,) m:\n"
           "(StepStatus, cV (6,)), cV = (v, w) the camera twist in the camera frame (m/s, rad/s).\n"
           "Ok, NotFinite (a NaN), FeatureLost (Z <= 0), Singular (rank or condition); cV is zero unless Ok.")
      .def_property_readonly("size", &PointIbvs::size, "number of points n")
      .def_property_readonly("last_status", &PointIbvs::lastStatus, "StepStatus of the last step()")
      .def_property_readonly("error", [](const PointIbvs& c) { return Eigen::VectorXd(c.error()); }, "e = s - s* (2n,)")
      .def_property_readonly("interaction_matrix", [](const PointIbvs& c) { return Eigen::MatrixXd(c.interactionMatrix()); },
                             "L used at the last step (2n x 6)")
      .def_property_readonly("inverse_report", &PointIbvs::inverseReport, "InverseReport of L^+ at the last step")
      .def_property_readonly("desired", [](const PointIbvs& c) { return Eigen::MatrixXd(c.desired()); }, "the desired normalised points s* (2 x n)");

  // ---- AIBVS ----
  py::class_<AibvsSettings>(m, "AibvsSettings", "Acceleration IBVS: cA = L^+ (-K_p e - K_v L cV - L_dot cV).")
      .def(py::init<>())
      .def_readwrite("kp", &AibvsSettings::kp, "K_p, 1/s^2 (> 0)")
      .def_readwrite("kv", &AibvsSettings::kv, "K_v, 1/s (>= 0); None: 2 sqrt(K_p), critically damped")
      .def_readwrite("inverse", &AibvsSettings::inverse, "InverseSettings of L^+")
      .def("damping_gain", &AibvsSettings::dampingGain, "the K_v in use")
      .def("validate", &AibvsSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<PointAibvs>(m, "PointAibvs",
                         "Acceleration-command IBVS (control/aibvs.hpp): cA (m/s^2, rad/s^2, camera frame) from the\n"
                         "normalised points, their depths and the current camera twist cV.")
      .def(py::init([](const AibvsSettings& s, Eigen::Index n) { return new PointAibvs(s, pointCountArg(n)); }),
           py::arg("settings"), py::arg("n_points"), "ValueError on bad settings or n_points outside 1..100000.")
      .def("set_desired", [](PointAibvs& c, Arr xy_star) { c.setDesired(readMatrix(xy_star, "xy_star", 2, c.size())); },
           py::arg("xy_star"), "Desired normalised points (2 x n).")
      .def("step",
           [](PointAibvs& c, Arr xy, Arr Z, Arr cV) {
             const Eigen::Matrix2Xd s = readMatrix(xy, "xy", 2, c.size());
             const Eigen::VectorXd z = readVector(Z, "Z", c.size());
             const Twist v = readFixed<6, 1>(cV, "cV");
             Twist cA;
             const StepStatus st = c.step(s, z, v, cA);
             return py::make_tuple(st, cA);
           },
           py::arg("xy"), py::arg("Z"), py::arg("cV"), "(StepStatus, cA (6,)); cA is zero unless Ok.")
      .def_property_readonly("size", &PointAibvs::size, "number of points n")
      .def_property_readonly("last_status", &PointAibvs::lastStatus, "StepStatus of the last step()")
      .def_property_readonly("error", [](const PointAibvs& c) { return Eigen::VectorXd(c.error()); }, "e = s - s* (2n,)")
      .def_property_readonly("error_rate", [](const PointAibvs& c) { return Eigen::VectorXd(c.errorRate()); }, "e_dot = L cV (2n,)")
      .def_property_readonly("interaction_matrix", [](const PointAibvs& c) { return Eigen::MatrixXd(c.interactionMatrix()); }, "L at the last step (2n x 6)")
      .def_property_readonly("interaction_rate", [](const PointAibvs& c) { return Eigen::MatrixXd(c.interactionRate()); }, "L_dot at the last step (2n x 6)")
      .def_property_readonly("inverse_report", &PointAibvs::inverseReport, "InverseReport of L^+ at the last step");

  // ---- the I4R's leg-edge IBVS ----
  py::class_<LegEdgeModel>(m, "LegEdgeModel", "The controller's knowledge of the I4R and its camera.")
      .def(py::init<>())
      .def_readwrite("kinematics", &LegEdgeModel::kinematics, "I4rModel")
      .def_readwrite("camera", &LegEdgeModel::camera, "CameraIntrinsics")
      .def_property("cMb", [](const LegEdgeModel& s) { return poseMatrix(s.cMb); },
                    [](LegEdgeModel& s, Arr M) { s.cMb = readPose(M, "cMb"); },
                    "base frame expressed in the camera frame (4x4)")
      .def("validate", &LegEdgeModel::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<LegEdgeSettings>(m, "LegEdgeSettings", "Leg-edge IBVS settings (control/leg_edge_ibvs.hpp).")
      .def(py::init<>())
      .def_readwrite("lambda_", &LegEdgeSettings::lambda, "gain, 1/s")
      .def_readwrite("error_frame", &LegEdgeSettings::error_frame, "EdgeErrorFrame.Camera (default) or Pixel")
      .def_readwrite("rods", &LegEdgeSettings::rods, "RodsUsed.Both (default) or One")
      .def_readwrite("inverse", &LegEdgeSettings::inverse, "InverseSettings of N^+")
      .def_readwrite("max_reconstruction_condition", &LegEdgeSettings::max_reconstruction_condition, "A reconstruction least-squares system whose condition number exceeds this is degenerate.")
      .def_readwrite("min_edge_separation", &LegEdgeSettings::min_edge_separation, "sin of the angle between a rod's two interpretation planes below which u cannot be rebuilt.")
      .def("edges_used", &LegEdgeSettings::edgesUsed, "16 with both rods, 8 with one")
      .def("validate", &LegEdgeSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  m.def("edge_index",
        [](py::object leg, py::object rod, py::object edge) {
          const int l = readIndex(leg, "edge_index", "leg", 4);  // in order: the first bad argument is named
          const int r = readIndex(rod, "edge_index", "rod", 2);
          return LegEdgeMeasurement::index(l, r, readIndex(edge, "edge_index", "edge", 2));
        },
        py::arg("leg"), py::arg("rod"), py::arg("edge"),
        "Row of an edge in the (16, 3) line arrays: (leg * 2 + rod) * 2 + edge (leg 0..3, rod 0..1, edge 0..1).\n"
        "IndexError naming the argument and its range outside them.");
  py::class_<LegReconstruction>(m, "LegReconstruction", "The variables rebuilt from one image (camera frame).")
      .def_property_readonly("u", [](const LegReconstruction& r) { return std::vector<Vector3d>(r.u.begin(), r.u.end()); },
                             "leg directions A -> B (4 unit vectors)")
      .def_property_readonly("B1", [](const LegReconstruction& r) { return std::vector<Vector3d>(r.B1.begin(), r.B1.end()); },
                             "attachment points B_i1 (m)")
      .def_property_readonly("x_p", [](const LegReconstruction& r) { return std::vector<Vector3d>(r.x_p.begin(), r.x_p.end()); }, "arm directions x_pi (4 unit vectors, camera frame)")
      .def_property_readonly("y_p", [](const LegReconstruction& r) { return std::vector<Vector3d>(r.y_p.begin(), r.y_p.end()); }, "y_pi = z_pi x x_pi (4 unit vectors, camera frame)")
      .def_property_readonly("condition", [](const LegReconstruction& r) { return std::vector<double>(r.condition.begin(), r.condition.end()); }, "condition numbers of the two attachment-point systems (legs 1-2, 3-4)");
  py::class_<LegEdgeIbvs>(m, "LegEdgeIbvs",
                          "IBVS of the I4R from its leg edges, without joint sensors (Dallej et al. 2007).\n"
                          "Input: the 16 rod edges as pixel-frame lines, an array (16, 3) (row edge_index(leg, rod, edge))\n"
                          "and a validity mask (16,). Output: V = (v_E, w_z) (camera frame, m/s, rad/s) and\n"
                          "q_dot = D_inv V (rad/s).")
      .def(py::init<const LegEdgeModel&, const LegEdgeSettings&>(), py::arg("model"), py::arg("settings"))
      .def("set_desired", [](LegEdgeIbvs& c, Arr lines, Arr valid) { c.setDesired(readEdges(lines, valid)); },
           py::arg("lines"), py::arg("valid") = py::none(), "Desired edges (pixel lines (16, 3)). ValueError if a used edge is missing.")
      .def("reconstruct", [](LegEdgeIbvs& c, Arr lines, Arr valid) { return c.reconstruct(readEdges(lines, valid)); },
           py::arg("lines"), py::arg("valid") = py::none(), "Rebuilds u_i, B_i1, x_pi, y_pi from the edges alone: a StepStatus.")
      .def("step",
           [](LegEdgeIbvs& c, Arr lines, Arr valid) {
             Vector4d V;
             JointVector4 q_dot;
             const StepStatus st = c.step(readEdges(lines, valid), V, q_dot);
             return py::make_tuple(st, V, q_dot);
           },
           py::arg("lines"), py::arg("valid") = py::none(),
           "One control step: (StepStatus, V (4,), q_dot (4,)); both zero unless Ok.")
      .def_property_readonly("reconstruction", &LegEdgeIbvs::reconstruction, "the LegReconstruction of the last step (camera frame)")
      .def_property_readonly("error", [](const LegEdgeIbvs& c) { return Eigen::VectorXd(c.error()); }, "stacked e_ijk (3 per used edge)")
      .def_property_readonly("interaction_matrix", [](const LegEdgeIbvs& c) { return Eigen::MatrixXd(c.interactionMatrix()); }, "stacked N_ijk (3 per used edge x 4)")
      .def_property_readonly("last_status", &LegEdgeIbvs::lastStatus, "StepStatus of the last step()")
      .def_property_readonly("inverse_differential", [](const LegEdgeIbvs& c) { return Matrix4d(c.inverseDifferential()); },
                             "D_inv (4x4) at the last step")
      .def_property_readonly("inverse_report", &LegEdgeIbvs::inverseReport, "InverseReport of N^+ at the last step")
      .def("edge_error",
           [](const LegEdgeIbvs& c, py::object k) {
             return c.edgeError(readIndex(k, "LegEdgeIbvs.edge_error", "k", c.settings().edgesUsed()));
           },
           py::arg("k"), "e^T e of used edge k (0 .. settings.edges_used() - 1; IndexError outside)")
      .def("used_edge",
           [](const LegEdgeIbvs& c, py::object k) {
             return c.usedEdge(readIndex(k, "LegEdgeIbvs.used_edge", "k", c.settings().edgesUsed()));
           },
           py::arg("k"), "edge_index of used edge k (0 .. settings.edges_used() - 1; IndexError outside)");

  // ---- the stop rule ----
  py::class_<StopRule>(m, "StopRule", "When a servo-loop run ends (control/stop_rule.hpp). Times in s, tolerances SI / px.")
      .def(py::init<>())
      .def_readwrite("feature_error", &StopRule::feature_error, "|e| tolerance (> 0 to use it)")
      .def_readwrite("pixel_error_px", &StopRule::pixel_error_px, "per-point pixel tolerance (> 0 to use it)")
      .def_readwrite("hold_s", &StopRule::hold_s, "a tolerance must hold this long, s")
      .def_readwrite("run_full_time", &StopRule::run_full_time, "keep going to max_time_s after convergence")
      .def_readwrite("max_time_s", &StopRule::max_time_s, "loop-time budget, s")
      .def_readwrite("max_iterations", &StopRule::max_iterations, "frames used by the law")
      .def_readwrite("divergence_error", &StopRule::divergence_error, "|e| bound")
      .def_readwrite("max_depth_m", &StopRule::max_depth_m, "measured-depth bound (m)")
      .def("validate", &StopRule::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");

  py::class_<VelocityLimits>(m, "VelocityLimits", "Twist saturation: |v| <= linear (m/s), |w| <= angular (rad/s); 0 disables.")
      .def(py::init<>())
      .def_readwrite("linear", &VelocityLimits::linear, "max |v| (m/s); 0 disables")
      .def_readwrite("angular", &VelocityLimits::angular, "max |w| (rad/s); 0 disables");
  bindEnum<DepthSource>(m, "DepthSource", "Where a point law's depths come from.",
                        {{"Measured", DepthSource::Measured}, {"Desired", DepthSource::Desired},
                         {"Constant", DepthSource::Constant}, {"BasePoints", DepthSource::BasePoints}});
  py::class_<PointDepthSettings>(m, "PointDepthSettings", "The depths a point law uses (control/point_depth.hpp).")
      .def(py::init<>())
      .def_readwrite("source", &PointDepthSettings::source, "DepthSource: Measured, Desired, Constant or BasePoints")
      .def_readwrite("constant_m", &PointDepthSettings::constant_m, "Constant (> 0)")
      .def_property("bP", [](const PointDepthSettings& s) { return Eigen::MatrixXd(s.bP); },
                    [](PointDepthSettings& s, Arr v) { s.bP = readMatrix(v, "bP", 3, -1); },
                    "BasePoints: the target points in the robot base frame (3 x n, m)");

  // ---- the laws as Controllers (for the servo loop) ----
  py::class_<Controller>(m, "Controller", "A control law for the ServoLoop: measurements in, a command out.")
      .def_property_readonly("name", [](const Controller& c) { return std::string(c.name()); }, "the law's name ('point_ibvs', 'aibvs', 'leg_edge_ibvs', 'hold_still')")
      .def("error_norm", &Controller::errorNorm, "|e| at the last update with measurements (NaN before)");
  py::class_<HoldStill, Controller>(m, "HoldStill", "Holds the robot still: a zero command of one kind.")
      .def(py::init([](CommandKind kind, long long size) {
             const bool camera = kind == CommandKind::CameraTwist || kind == CommandKind::CameraAcceleration;
             if (camera ? size != 6 : (size < 1 || size > kMaxCommandSize))
               throwValue("size: a " + std::string(toString(kind)) + " command has " +
                          (camera ? std::string("6 values") : "1 to " + std::to_string(kMaxCommandSize) + " values (one per joint)") +
                          ", got " + std::to_string(size));
             return new HoldStill(kind, static_cast<int>(size));
           }),
           py::arg("kind") = CommandKind::CameraTwist, py::arg("size") = 6,
           "size: 6 for the camera kinds, the number of joints (1 to 8) for the joint kinds (ValueError otherwise).");
  py::class_<PointIbvsController, Controller>(m, "PointIbvsController",
                                              "Classic IBVS behind the Controller interface: reads Measurements.xy, commands cV.")
      .def(py::init([](const PointIbvsSettings& s, Eigen::Index n, const PointDepthSettings& d, const VelocityLimits& v) {
             return new PointIbvsController(s, pointCountArg(n), d, v);
           }),
           py::arg("law"), py::arg("n_points"), py::arg("depth") = PointDepthSettings{}, py::arg("saturation") = VelocityLimits{})
      .def("set_desired",
           [](PointIbvsController& c, Arr xy_star, Arr Z_star) {
             const Eigen::Matrix2Xd s = readMatrix(xy_star, "xy_star", 2, c.law().size());
             c.setDesired(s, readVector(Z_star, "Z_star", c.law().size()));
           },
           py::arg("xy_star"), py::arg("Z_star"), "desired normalised points (2 x n) and depths Z* (n,) m. ValueError on a NaN or a depth <= 0")
      .def_property_readonly("law", &PointIbvsController::law, py::return_value_policy::reference_internal, "the PointIbvs law (its error, interaction matrix, report)")
      .def_property_readonly("twist", [](const PointIbvsController& c) { return Twist(c.twist()); }, "the twist cV (6,) computed at the last frame, camera frame (m/s, rad/s)");
  py::class_<AibvsController, Controller>(m, "AibvsController", "AIBVS behind the Controller interface: commands cA.")
      .def(py::init([](const AibvsSettings& s, Eigen::Index n, const PointDepthSettings& d) {
             return new AibvsController(s, pointCountArg(n), d);
           }),
           py::arg("law"), py::arg("n_points"), py::arg("depth") = PointDepthSettings{})
      .def("set_desired", [](AibvsController& c, Arr xy_star) {
             c.setDesired(readMatrix(xy_star, "xy_star", 2, c.law().size()));
           }, py::arg("xy_star"), "Desired normalised points (2 x n). ValueError on a size mismatch or a NaN.");
  py::class_<LegEdgeController, Controller>(m, "LegEdgeController",
                                            "The I4R's leg-edge IBVS behind the Controller interface: reads the 16 Measurements.lines,\n"
                                            "commands q_dot (rad/s).")
      .def(py::init<const LegEdgeModel&, const LegEdgeSettings&, double, SpeedLimitAction>(), py::arg("model"),
           py::arg("settings"), py::arg("max_joint_speed") = 0.0, py::arg("speed_limit") = SpeedLimitAction::Scale)
      .def("set_desired", [](LegEdgeController& c, Arr lines, Arr valid) { c.setDesired(readEdges(lines, valid)); },
           py::arg("lines"), py::arg("valid") = py::none(), "desired edges: pixel lines (16, 3) and a validity mask (16,). ValueError if a used edge is missing")
      .def_property_readonly("reduced_twist", [](const LegEdgeController& c) { return Vector4d(c.reducedTwist()); }, "V = (v_E, w_z) of the last frame, camera frame (m/s, rad/s); zero when the step failed")
      .def_property_readonly("joint_velocity", [](const LegEdgeController& c) { return Vector4d(c.jointVelocity()); }, "q_dot (4,) rad/s of the last frame");
}

}  // namespace vservo::python
