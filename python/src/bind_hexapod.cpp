// Python bindings of the Gough-Stewart hexapod (docs/hexapod.md): the model and its kinematics
// (robots/hexapod.hpp), the leg-observation law and its Controller (control/hexapod_leg_ibvs.hpp),
// the kinematic robot and its edge camera (simulation/hexapod_robot.hpp), so that a Python
// ServoLoop can run it. Frames: base b, platform p, camera c; metres, radians.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "vservo/control/hexapod_leg_ibvs.hpp"
#include "vservo/robots/hexapod.hpp"
#include "vservo/simulation/hexapod_robot.hpp"

namespace vservo::python {

namespace {

using Points6 = Eigen::Matrix<double, 6, 3>;

Points6 toRows(const std::array<Vector3d, 6>& p) {
  Points6 out;
  for (int i = 0; i < 6; ++i) out.row(i) = p[static_cast<std::size_t>(i)].transpose();
  return out;
}

std::array<Vector3d, 6> fromRows(py::handle obj, const char* name) {
  const Eigen::MatrixXd m = readMatrix(obj, name, 6, 3);
  requireFinite(m, name);
  std::array<Vector3d, 6> out;
  for (int i = 0; i < 6; ++i) out[static_cast<std::size_t>(i)] = m.row(i).transpose();
  return out;
}

std::array<bool, 6> legMask(const std::vector<long long>& legs) {
  if (legs.size() < 3 || legs.size() > 6)
    throwValue("legs: 3 to 6 leg numbers (1..6) expected, got " + std::to_string(legs.size()));
  std::array<bool, 6> mask{};
  for (long long k : legs) {
    if (k < 1 || k > 6) throwValue("legs: leg numbers are 1..6, got " + std::to_string(k));
    if (mask[static_cast<std::size_t>(k - 1)]) throwValue("legs: leg " + std::to_string(k) + " is listed twice");
    mask[static_cast<std::size_t>(k - 1)] = true;
  }
  return mask;
}

std::vector<long long> legList(const std::array<bool, 6>& mask) {
  std::vector<long long> out;
  for (int i = 0; i < 6; ++i)
    if (mask[static_cast<std::size_t>(i)]) out.push_back(i + 1);
  return out;
}

LegVector legLengths(py::handle obj, const char* name) {
  const Eigen::VectorXd q = readVector(obj, name, 6);
  requireFinite(q, name);
  return q;
}

}  // namespace

void bindHexapod(py::module_& m) {
  py::enum_<HexapodFkStatus>(m, "HexapodFkStatus", "Outcome of the hexapod's forward kinematics.")
      .value("Converged", HexapodFkStatus::Converged)
      .value("NotConverged", HexapodFkStatus::NotConverged)
      .value("Singular", HexapodFkStatus::Singular)
      .value("NotFinite", HexapodFkStatus::NotFinite);
  py::enum_<HexapodFeature>(m, "HexapodFeature", "What the hexapod's law servoes: the legs' directions or their edges.")
      .value("LegDirection", HexapodFeature::LegDirection)
      .value("EdgeNormal", HexapodFeature::EdgeNormal);

  py::class_<HexapodModel>(m, "HexapodModel",
                           "A Gough-Stewart hexapod (robots/hexapod.hpp). HexapodModel() is the shipped geometry of\n"
                           "docs/hexapod.md. Points as (6, 3) arrays, one leg per row: base_points in the base frame,\n"
                           "platform_points in the platform frame (m). validate() says what is wrong.")
      .def(py::init<>())
      .def_property("base_points", [](const HexapodModel& h) { return toRows(h.base_points); },
                    [](HexapodModel& h, Arr v) { h.base_points = fromRows(v, "base_points"); }, "b_i (6, 3), base frame, m")
      .def_property("platform_points", [](const HexapodModel& h) { return toRows(h.platform_points); },
                    [](HexapodModel& h, Arr v) { h.platform_points = fromRows(v, "platform_points"); },
                    "p_i (6, 3), platform frame, m")
      .def_readwrite("leg_radius", &HexapodModel::leg_radius, "m")
      .def_readwrite("q_min", &HexapodModel::q_min, "shortest leg, m")
      .def_readwrite("q_max", &HexapodModel::q_max, "longest leg, m")
      .def_readwrite("base_joint_max", &HexapodModel::base_joint_max, "rad")
      .def_readwrite("platform_joint_max", &HexapodModel::platform_joint_max, "rad")
      .def_readwrite("qdot_max", &HexapodModel::qdot_max, "actuator speed limit, m/s")
      .def_property("home", [](const HexapodModel& h) { return poseMatrix(h.home); },
                    [](HexapodModel& h, Arr v) { h.home = readPose(v, "home"); }, "home pose bMp (4x4)")
      .def("validate", &HexapodModel::validate, "'' when valid, else 'field: reason'");

  m.def("hexapod_leg_lengths",
        [](const HexapodModel& h, Arr bMp) {
          checkValid(h.validate(), "model");
          const HexapodLegs legs = hexapodLegs(h, readPose(bMp, "bMp"));
          return py::make_tuple(Eigen::VectorXd(legs.q), toRows(legs.u), toRows(legs.p));
        },
        py::arg("model"), py::arg("bMp"),
        "Inverse kinematics at bMp (4x4): (q (6,) m, u (6, 3) unit directions, p (6, 3) platform joints), base frame.");
  m.def("hexapod_inverse_jacobian",
        [](Arr b, Arr u) { return Matrix6d(hexapodInverseJacobian(fromRows(b, "b"), fromRows(u, "u"))); },
        py::arg("b"), py::arg("u"),
        "J (6, 6): q_dot = J tau, row i = [u_i, b_i x u_i], with b, u (6, 3) and tau in one frame.");
  py::class_<HexapodFkResult>(m, "HexapodFkResult", "The hexapod's forward kinematics and the assembly mode it landed in.")
      .def_readonly("status", &HexapodFkResult::status, "HexapodFkStatus")
      .def_property_readonly("bMp", [](const HexapodFkResult& r) { return poseMatrix(r.bMp); }, "platform pose (4x4)")
      .def_readonly("iterations", &HexapodFkResult::iterations, "Newton iterations")
      .def_readonly("residual_m", &HexapodFkResult::residual_m, "max |q_i(bMp) - q_i|, m")
      .def_readonly("platform_above_base", &HexapodFkResult::platform_above_base, "the platform on the +z_b side of the base plane")
      .def_readonly("assembly_mode_changed", &HexapodFkResult::assembly_mode_changed,
                    "True when the result is not in the guess's assembly mode (never a silent mirror)");
  m.def("hexapod_forward_kinematics",
        [](const HexapodModel& h, Arr q, Arr guess) {
          checkValid(h.validate(), "model");
          return hexapodForwardKinematics(h, legLengths(q, "q"), readPose(guess, "guess"));
        },
        py::arg("model"), py::arg("q"), py::arg("guess"), "Newton on the leg lengths q (6,) m from guess (4x4).");
  m.def("leg_line_from_edges",
        [](Arr n1, Arr n2, double R) {
          LegLine line;
          const StepStatus st = legLineFromEdges(readFixed<3, 1>(n1, "n1"), readFixed<3, 1>(n2, "n2"), R, 1e-6, line);
          return py::make_tuple(st, line.u, line.B0);
        },
        py::arg("n1"), py::arg("n2"), py::arg("R"),
        "A leg's line from its two camera-frame edge normals: (status, u (3,), B0 (3,) the axis point nearest the camera).");

  py::class_<HexapodLawModel>(m, "HexapodLawModel",
                              "What the hexapod's law knows: the base joints (base frame), the leg radius, the camera and\n"
                              "cMb. No platform geometry.")
      .def(py::init([](const HexapodModel& h, const CameraIntrinsics& camera, Arr cMb) {
             checkValid(h.validate(), "model");
             return HexapodLawModel::from(h, camera, readPose(cMb, "cMb"));
           }),
           py::arg("model"), py::arg("camera"), py::arg("cMb"))
      .def("validate", &HexapodLawModel::validate, "'' when valid, else 'field: reason'");
  py::class_<HexapodLawSettings>(m, "HexapodLawSettings", "Settings of the hexapod's leg-observation law.")
      .def(py::init<>())
      .def_readwrite("lambda_", &HexapodLawSettings::lambda, "gain, 1/s")
      .def_readwrite("feature", &HexapodLawSettings::feature, "HexapodFeature.LegDirection or EdgeNormal")
      .def_property("legs", [](const HexapodLawSettings& s) { return legList(s.legs); },
                    [](HexapodLawSettings& s, const std::vector<long long>& legs) { s.legs = legMask(legs); },
                    "the observed legs, 3 to 6 numbers 1..6")
      .def_readwrite("edges_per_leg", &HexapodLawSettings::edges_per_leg, "edge_normal: 1 or 2")
      .def_readwrite("min_sigma", &HexapodLawSettings::min_sigma, "refuse a step below this sigma_min (0: off)")
      .def("validate", &HexapodLawSettings::validate, "'' when valid, else 'field: reason'");
  py::class_<HexapodLegIbvs>(m, "HexapodLegIbvs", "The hexapod servoed from its legs' edges (the law itself).")
      .def(py::init<const HexapodLawModel&, const HexapodLawSettings&>(), py::arg("model"), py::arg("settings"))
      .def("set_desired", &HexapodLegIbvs::setDesired, py::arg("desired"),
           "desired edges: Measurements with the 12 lines (e.g. of the goal). ValueError when one is missing")
      .def("step",
           [](HexapodLegIbvs& law, const Measurements& meas, Arr q) {
             Twist tau;
             LegVector qd;
             const StepStatus st = law.step(meas, legLengths(q, "q"), tau, qd);
             return py::make_tuple(st, tau, Eigen::VectorXd(qd));
           },
           py::arg("measurements"), py::arg("q"),
           "one step from 12 measured lines and the reported leg lengths q (6,) m: (status, tau (6,) camera frame,\n"
           "q_dot (6,) m/s)")
      .def_property_readonly("error", [](const HexapodLegIbvs& l) { return Eigen::VectorXd(l.error()); }, "the stacked error e (3 per leg or edge)")
      .def_property_readonly("interaction_matrix", [](const HexapodLegIbvs& l) { return Eigen::MatrixXd(l.interactionMatrix()); }, "the stacked N (camera-frame twist at the camera origin)")
      .def_property_readonly("sigma_min", &HexapodLegIbvs::sigmaMin, "smallest singular value of the stacked matrix")
      .def_property_readonly("condition", &HexapodLegIbvs::condition, "condition number of the stacked matrix");
  py::class_<HexapodController, Controller>(m, "HexapodController",
                                            "The hexapod's law behind the Controller interface: 12 lines and the reported\n"
                                            "leg lengths in, leg velocities (m/s) out.")
      .def(py::init<const HexapodLawModel&, const HexapodLawSettings&, double, SpeedLimitAction>(), py::arg("model"),
           py::arg("settings"), py::arg("max_leg_speed") = 0.0, py::arg("speed_limit") = SpeedLimitAction::Scale)
      .def("set_desired", &HexapodController::setDesired, py::arg("desired"), "desired edges: Measurements with the 12 lines (ValueError when one is missing)")
      .def_property_readonly("law", &HexapodController::law, py::return_value_policy::reference_internal, "the HexapodLegIbvs law (sigma_min, condition, error)")
      .def_property_readonly("leg_velocity", [](const HexapodController& c) { return Eigen::VectorXd(c.legVelocity()); }, "q_dot (6,) m/s of the last frame");

  py::class_<KinematicHexapod, Robot>(m, "KinematicHexapod",
                                      "The kinematic hexapod: leg velocities in (m/s), the platform pose from the forward\n"
                                      "kinematics; reports its leg lengths.")
      .def(py::init([](const HexapodModel& h, Arr start, double rate) {
             return new KinematicHexapod(h, readPose(start, "start_bMp"), rate);
           }),
           py::arg("model"), py::arg("start_bMp"), py::arg("joint_rate_hz") = 1000.0)
      .def_property_readonly("q", [](const KinematicHexapod& r) { return Eigen::VectorXd(r.q()); }, "leg lengths, m")
      .def_property_readonly("bMp", [](const KinematicHexapod& r) { return poseMatrix(r.bMp()); }, "platform pose (4x4)")
      .def_property_readonly("last_refusal", &KinematicHexapod::lastRefusal, "why the last refused send() was refused");
  py::class_<HexapodCameraSettings>(m, "HexapodCameraSettings", "The simulated camera fixed to the hexapod's base.")
      .def(py::init<>())
      .def_readwrite("camera", &HexapodCameraSettings::camera, "the true camera (CameraIntrinsics)")
      .def_property("cMb", [](const HexapodCameraSettings& s) { return poseMatrix(s.cMb); },
                    [](HexapodCameraSettings& s, Arr v) { s.cMb = readPose(v, "cMb"); }, "the true camera pose (4x4)")
      .def_readwrite("cycles_per_frame", &HexapodCameraSettings::cycles_per_frame, "a frame every this many loop cycles")
      .def_readwrite("min_visible_px", &HexapodCameraSettings::min_visible_px, "a leg with a shorter visible axis is out of view, px")
      .def_readwrite("noise_max_rad", &HexapodCameraSettings::noise_max_rad, "edge noise: each normal turned by up to this angle, rad")
      .def_readwrite("seed", &HexapodCameraSettings::seed, "seed of the noise generator");
  py::class_<HexapodEdgeCamera, CameraSource>(m, "HexapodEdgeCamera",
                                              "The hexapod's 12 leg edges from the true geometry (lines (12, 3) in the frames'\n"
                                              "features: edge k of leg i in row 2 i + k).")
      .def(py::init<const HexapodCameraSettings&, const KinematicHexapod&>(), py::arg("settings"), py::arg("robot"),
           py::keep_alive<1, 3>())
      .def("observe",
           [](HexapodEdgeCamera& c, Arr bMp, double noise) {
             Measurements out(0, kHexapodEdges);
             c.observe(readPose(bMp, "bMp"), noise, out);
             return out;
           },
           py::arg("bMp"), py::arg("noise_max_rad") = 0.0, "the 12 edges at bMp (4x4) as Measurements (e.g. the goal's)");
}

}  // namespace vservo::python
