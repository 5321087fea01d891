// python/src/bind_robots.cpp - the I4R parallel robot (IK, FK, D_inv, rods and their image), serial
// arms from DH parameters (FK, Jacobians, IK on every branch), the DENSO VS-6556G, the workspace.
#include "common.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/robots/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/io/urdf_arm.hpp"
#include "vservo/robots/workspace.hpp"
#include "vservo/core/units.hpp"
#include "vservo/core/format.hpp"

namespace vservo::python {

namespace {
JointVector4 q4(py::handle o) { return readFixed<4, 1>(o, "q"); }
}  // namespace

void bindRobots(py::module_& m) {
  // ---- I4R ----
  py::class_<I4rLeg>(m, "I4rLeg", "One I4R chain (base frame b, metres).")
      .def(py::init<>())
      .def_property("P", [](const I4rLeg& l) { return l.P; }, [](I4rLeg& l, Arr v) { l.P = v3(v, "P"); }, "motor point P_i (m)")
      .def_property("z_p", [](const I4rLeg& l) { return l.z_p; }, [](I4rLeg& l, Arr v) { l.z_p = v3(v, "z_p"); }, "motor axis (unit)")
      .def_property("e1", [](const I4rLeg& l) { return l.e1; }, [](I4rLeg& l, Arr v) { l.e1 = v3(v, "e1"); }, "arm direction at q = 0 (unit)")
      .def_property("EB", [](const I4rLeg& l) { return l.EB; }, [](I4rLeg& l, Arr v) { l.EB = v3(v, "EB"); }, "E -> B_i at theta = 0 (m)")
      .def_readwrite("eps", &I4rLeg::eps, "1 if B_i moves with the rack (legs 1, 2), else 0");
  py::class_<I4rModel>(m, "I4rModel",
                       "Geometric description of an I4R (robots/i4r.hpp); base frame b (z up), metres, radians.\n"
                       "I4rModel() is the simulated geometry of docs/i4r.md. validate() says what is wrong.")
      .def(py::init<>())
      .def_property("legs", [](const I4rModel& s) { return std::vector<I4rLeg>(s.legs.begin(), s.legs.end()); },
                    [](I4rModel& s, const std::vector<I4rLeg>& legs) {
                      if (legs.size() != 4) throwValue("legs: expected 4 legs, got " + std::to_string(legs.size()));
                      for (int i = 0; i < 4; ++i) s.legs[i] = legs[i];
                    },
                    "the four legs (a copy: assign the whole list to change it)")
      .def_readwrite("l", &I4rModel::l, "arm length, m")
      .def_readwrite("L", &I4rModel::L, "forearm rod length, m")
      .def_readwrite("H", &I4rModel::H, "distance between the two rods of a forearm, m")
      .def_readwrite("R", &I4rModel::R, "rod radius, m")
      .def_readwrite("K", &I4rModel::K, "rack-and-pinion ratio T = K theta, m/rad")
      .def_readwrite("gamma", &I4rModel::gamma, "B_1 - B_2 = gamma x_b, m")
      .def_readwrite("q_min", &I4rModel::q_min, "joint range, rad")
      .def_readwrite("q_max", &I4rModel::q_max, "joint range upper bound, rad")
      .def("validate", &I4rModel::validate, "'' when valid, else 'field: reason'");
  py::class_<I4rPose>(m, "I4rPose", "End-effector pose: E (m, base frame) and theta (rad) about z_e.")
      .def(py::init([](Arr E, double theta) {
             I4rPose p;
             p.E = v3(E, "E");
             p.theta = theta;
             return p;
           }),
           py::arg("E") = Vector3d::Zero(), py::arg("theta") = 0.0)
      .def_property("E", [](const I4rPose& p) { return p.E; }, [](I4rPose& p, Arr v) { p.E = v3(v, "E"); }, "position of the end effector E in the base frame (3,), m")
      .def_readwrite("theta", &I4rPose::theta, "rotation of the end effector about z_e, rad")
      .def("__repr__", [](const I4rPose& p) {
        return "I4rPose(E=[" + formatNumber(p.E.x()) + ", " + formatNumber(p.E.y()) + ", " + formatNumber(p.E.z()) +
               "], theta=" + formatNumber(p.theta) + ")";
      });
  py::class_<FkResult>(m, "FkResult", "I4R forward kinematics (Newton on the closure equations).")
      .def_readonly("converged", &FkResult::converged, "Newton converged (residual below the tolerance)")
      .def_readonly("iterations", &FkResult::iterations, "Newton iterations")
      .def_readonly("residual", &FkResult::residual, "max_i | |B_i - A_i| - L |, m")
      .def_readonly("pose", &FkResult::pose, "the I4rPose found (E m, theta rad, base frame)")
      .def_readonly("assembly", &FkResult::assembly, "the mode the solution is in (when converged)")
      .def("working", &FkResult::working, "converged in the working mode (Below)");
  m.def("i4r_inverse_kinematics",
        [](const I4rModel& model, const I4rPose& pose) {
          JointVector4 q = JointVector4::Constant(kNaN);
          const IkStatus st = inverseKinematics(model, pose, q);
          return py::make_tuple(st, q);
        },
        py::arg("model"), py::arg("pose"),
        "(E, theta) -> (IkStatus, q (4,) rad), the 'elbow out' branch. OutOfReach, OutsideJointLimits (q still\n"
        "written), InvalidInput (q NaN) for an invalid model or a non-finite pose.");
  m.def("i4r_forward_kinematics",
        [](const I4rModel& model, Arr q, std::optional<I4rPose> guess, double tolerance, int max_iter) {
          const JointVector4 qq = q4(q);
          checkValid(model.validate(), "I4rModel");
          py::gil_scoped_release release;
          return forwardKinematics(model, qq, guess ? *guess : workingModeGuess(model, qq), tolerance, max_iter);
        },
        py::arg("model"), py::arg("q"), py::arg("guess") = py::none(), py::arg("tolerance") = 1e-12, py::arg("max_iter") = 50,
        "q (4,) rad -> FkResult, by Newton from `guess` (default: a guess in the working mode).");
  m.def("i4r_inverse_differential",
        [](const I4rModel& model, Arr q, const I4rPose& pose) {
          checkValid(model.validate(), "I4rModel");
          return Matrix4d(inverseDifferentialModel(model, q4(q), pose));
        },
        py::arg("model"), py::arg("q"), py::arg("pose"),
        "D_inv (4x4) of the robot at (q, pose), base frame: q_dot = D_inv V, V = (v_E, w_z) (m/s, rad/s).");
  m.def("i4r_arm_tip", [](const I4rModel& model, py::object i, double q) { return armTip(model, readIndex(i, "i4r_arm_tip", "leg", 4), q); }, py::arg("model"), py::arg("leg"),
        py::arg("q"), "A_i (m, base frame); IndexError for a leg index outside 0..3.");
  m.def("i4r_plate_attachment", [](const I4rModel& model, py::object i, const I4rPose& p) { return plateAttachment(model, readIndex(i, "i4r_plate_attachment", "leg", 4), p); },
        py::arg("model"), py::arg("leg"), py::arg("pose"), "B_i (m, base frame).");
  m.def("i4r_rod",
        [](const I4rModel& model, py::object i, py::object j, double q, const I4rPose& p) {
          const int leg = readIndex(i, "i4r_rod", "leg", 4);
          const Rod r = rod(model, leg, readIndex(j, "i4r_rod", "rod", 2), q, p);
          return py::make_tuple(r.A, r.B);
        },
        py::arg("model"), py::arg("leg"), py::arg("rod"), py::arg("q"), py::arg("pose"),
        "(A, B) end points of rod j (0, 1) of forearm i (m, base frame).");
  py::class_<RodImage>(m, "RodImage", "The image of one rod: its two edges and its visible part.")
      .def_readonly("exists", &RodImage::exists, "false when the optical centre is within R of the axis")
      .def_property_readonly("n", [](const RodImage& r) { return py::make_tuple(r.n[0], r.n[1]); }, "camera-frame edge normals")
      .def_property_readonly("p", [](const RodImage& r) { return py::make_tuple(r.p[0], r.p[1]); }, "pixel-frame lines")
      .def_readonly("a_px", &RodImage::a_px, "visible part of the projected axis, A end (px)")
      .def_readonly("b_px", &RodImage::b_px, "visible part of the projected axis, B end (px)")
      .def_readonly("visible_px", &RodImage::visible_px, "length of the visible part (px)")
      .def_readonly("visible_fraction", &RodImage::visible_fraction, "visible length / projected length");
  m.def("i4r_image_rod",
        [](const I4rModel& model, const CameraIntrinsics& cam, Arr cMb, py::object leg, py::object rodj, double q, const I4rPose& p) {
          const Pose c = readPose(cMb, "cMb");
          const int l = readIndex(leg, "i4r_image_rod", "leg", 4);
          return imageRod(model, cam, c, l, readIndex(rodj, "i4r_image_rod", "rod", 2), q, p);
        },
        py::arg("model"), py::arg("camera"), py::arg("cMb"), py::arg("leg"), py::arg("rod"), py::arg("q"), py::arg("pose"),
        "Closed-form image of rod `rod` of leg `leg` at (q_leg, pose) seen by (camera, cMb).");
  m.def("i4r_edges",
        [](const I4rModel& model, const CameraIntrinsics& cam, Arr cMb, Arr q, const I4rPose& p) {
          const Pose c = readPose(cMb, "cMb");
          const JointVector4 qq = q4(q);
          Eigen::Matrix<double, 16, 3, Eigen::RowMajor> lines;
          Eigen::Array<bool, 16, 1> valid;
          for (int leg = 0; leg < 4; ++leg)
            for (int r = 0; r < 2; ++r) {
              const RodImage im = imageRod(model, cam, c, leg, r, qq(leg), p);
              for (int e = 0; e < 2; ++e) {
                const int k = (leg * 2 + r) * 2 + e;
                lines.row(k) = im.p[e].transpose();
                valid(k) = im.exists && im.visible_px > 0.0;
              }
            }
          return py::make_tuple(Eigen::MatrixXd(lines), std::vector<bool>(valid.begin(), valid.end()));
        },
        py::arg("model"), py::arg("camera"), py::arg("cMb"), py::arg("q"), py::arg("pose"),
        "The 16 rod edges of the robot at (q, pose) as pixel-frame lines: (lines (16, 3), valid list of 16),\n"
        "row edge_index(leg, rod, edge) - the exact image, the input of LegEdgeIbvs.");

  // ---- serial arms ----
  py::class_<DhJoint>(m, "DhJoint", "One revolute joint, standard DH: (i-1)M(i) = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha).")
      .def(py::init([](double theta_offset, double d, double a, double alpha, double q_min, double q_max, double qdot_max) {
             return DhJoint{theta_offset, d, a, alpha, q_min, q_max, qdot_max};
           }),
           py::arg("theta_offset") = 0.0, py::arg("d") = 0.0, py::arg("a") = 0.0, py::arg("alpha") = 0.0,
           py::arg("q_min") = -kPi, py::arg("q_max") = kPi, py::arg("qdot_max") = 1.0,
           "theta_offset, alpha, q_min, q_max in rad; d, a in m; qdot_max in rad/s.")
      .def_readwrite("theta_offset", &DhJoint::theta_offset, "rad, theta_i = q_i + theta_offset")
      .def_readwrite("d", &DhJoint::d, "m, along z_(i-1)")
      .def_readwrite("a", &DhJoint::a, "m, along x_i")
      .def_readwrite("alpha", &DhJoint::alpha, "rad, about x_i")
      .def_readwrite("q_min", &DhJoint::q_min, "rad")
      .def_readwrite("q_max", &DhJoint::q_max, "rad")
      .def_readwrite("qdot_max", &DhJoint::qdot_max, "rad/s, > 0");
  py::class_<IkBranch>(m, "IkBranch", "Which closed-form IK solution: shoulder, elbow, wrist signs (+1 / -1).")
      .def(py::init([](int s, int e, int w) { return IkBranch{static_cast<std::int8_t>(s), static_cast<std::int8_t>(e), static_cast<std::int8_t>(w)}; }),
           py::arg("shoulder") = 1, py::arg("elbow") = 1, py::arg("wrist") = 1)
      .def_property_readonly("shoulder", [](const IkBranch& b) { return int(b.shoulder); }, "+1: joint 1 faces the wrist centre; -1: over the back")
      .def_property_readonly("elbow", [](const IkBranch& b) { return int(b.elbow); }, "+1: sin(beta) > 0 (the DENSO's q = 0 is +1); -1 otherwise")
      .def_property_readonly("wrist", [](const IkBranch& b) { return int(b.wrist); }, "+1: sin(theta_5) >= 0; -1: the flipped wrist")
      .def("index", &IkBranch::index, "0..7: (shoulder < 0) * 4 + (elbow < 0) * 2 + (wrist < 0)")
      .def("__eq__", [](const IkBranch& a, const IkBranch& b) { return a == b; })
      .def("__repr__", [](const IkBranch& b) {
        return "IkBranch(shoulder=" + std::to_string(b.shoulder) + ", elbow=" + std::to_string(b.elbow) +
               ", wrist=" + std::to_string(b.wrist) + ")";
      });
  py::class_<IkSolution>(m, "IkSolution", "One IK solution.")
      .def_property_readonly("q", [](const IkSolution& s) { return Eigen::VectorXd(s.q); }, "joint angles, rad")
      .def_readonly("branch", &IkSolution::branch, "the IkBranch of this solution")
      .def_readonly("within_limits", &IkSolution::within_limits, "q_min <= q <= q_max for every joint")
      .def_readonly("coincident", &IkSolution::coincident, "another listed solution has the same angles (a singularity)");

  py::class_<SerialArm>(m, "SerialArm",
                        "A serial arm (robots/serial_arm.hpp): revolute joints from standard DH parameters, or any chain\n"
                        "from a URDF (SerialArm.from_urdf).\n"
                        "Frames: base b, link frames 0..N (0 = b), flange e = N. Twists (v, w), linear first.\n"
                        "bJ (6 x N): (v, w) of the flange in b; eJe: the same in the flange frame. Units m, rad, s.\n"
                        "A joint vector of another size than dof is a ValueError naming the argument.")
      .def(py::init([](const std::vector<DhJoint>& joints, const std::string& name) {
             return SerialArm(SerialArmParameters{name, joints});
           }),
           py::arg("joints"), py::arg("name") = "arm", "ValueError naming the joint and field on bad parameters.")
      .def_static("from_urdf",
                  [](const std::string& path, const std::string& base_link, const std::string& tip_link) {
                    return SerialArm(loadUrdfArm(path, base_link, tip_link));
                  },
                  py::arg("path"), py::arg("base_link"), py::arg("tip_link"),
                  "The chain base_link -> tip_link of a URDF file (io/urdf_arm.hpp, docs/arms.md): revolute,\n"
                  "continuous and prismatic joints move, fixed ones are folded in; limits from the file. IK is\n"
                  "numerical (Levenberg-Marquardt, several starts). ValueError '<path>: <element>: <reason>' on\n"
                  "a file that cannot be used (a missing link, a chain that does not connect, a mimic joint...).")
      .def_property_readonly("source", [](const SerialArm& a) { return a.parameters().source; },
                             "where the description came from: '' for a DH table, 'path (base -> tip)' for a URDF")
      .def_property_readonly("name", &SerialArm::name, "the arm's name")
      .def_property_readonly("dof", &SerialArm::dof, "number of joints N")
      .def_property_readonly("joints", [](const SerialArm& a) { return a.parameters().joints; }, "the DhJoint list (a copy)")
      .def_property_readonly("lower_limits", [](const SerialArm& a) { return Eigen::VectorXd(a.lowerLimits()); }, "q_min per joint, rad")
      .def_property_readonly("upper_limits", [](const SerialArm& a) { return Eigen::VectorXd(a.upperLimits()); }, "q_max per joint, rad")
      .def_property_readonly("speed_limits", [](const SerialArm& a) { return Eigen::VectorXd(a.speedLimits()); }, "qdot_max per joint, rad/s")
      .def("within_limits", [](const SerialArm& a, Arr q, double tol) { return a.withinLimits(readJoints(q, "q", a.dof()), tol); },
           py::arg("q"), py::arg("tol") = 0.0, "q_min - tol <= q <= q_max + tol for every joint (rad)")
      .def("limit_margins", [](const SerialArm& a, Arr q) { return Eigen::VectorXd(a.limitMargins(readJoints(q, "q", a.dof()))); },
           py::arg("q"), "per joint min(q - q_min, q_max - q), rad (negative when violated)")
      .def("fk", [](const SerialArm& a, Arr q) { return poseMatrix(a.fk(readJoints(q, "q", a.dof()))); }, py::arg("q"),
           "flange pose bMe(q) (4x4)")
      .def("link_pose", [](const SerialArm& a, Arr q, py::object k) {
             const JointVector qq = readJoints(q, "q", a.dof());
             return poseMatrix(a.linkPose(qq, readIndex(k, "SerialArm.link_pose", "k", a.dof() + 1)));
           },
           py::arg("q"), py::arg("k"), "pose of link frame k (0 = base, N = flange) in b (4x4)")
      .def("jacobian", [](const SerialArm& a, Arr q) {
             ArmJacobian J;
             a.jacobian(readJoints(q, "q", a.dof()), J);
             return Eigen::MatrixXd(J);
           }, py::arg("q"), "geometric Jacobian bJ (6 x N) in the base frame")
      .def("jacobian_flange", [](const SerialArm& a, Arr q) {
             ArmJacobian J;
             a.jacobianFlange(readJoints(q, "q", a.dof()), J);
             return Eigen::MatrixXd(J);
           }, py::arg("q"), "eJe (6 x N) in the flange frame")
      .def("jacobian_derivative", [](const SerialArm& a, Arr q, Arr qd) {
             ArmJacobian J;
             a.jacobianDerivative(readJoints(q, "q", a.dof()), readJoints(qd, "q_dot", a.dof()), J);
             return Eigen::MatrixXd(J);
           }, py::arg("q"), py::arg("q_dot"), "d/dt bJ(q(t)) along q_dot (6 x N)")
      .def("jacobian_flange_derivative", [](const SerialArm& a, Arr q, Arr qd) {
             ArmJacobian J;
             a.jacobianFlangeDerivative(readJoints(q, "q", a.dof()), readJoints(qd, "q_dot", a.dof()), J);
             return Eigen::MatrixXd(J);
           }, py::arg("q"), py::arg("q_dot"), "d/dt eJe(q(t)) along q_dot (6 x N)")
      .def_property_readonly("ik_supported", &SerialArm::ikSupported, "True when the closed-form IK applies (6 joints, spherical wrist, ...)")
      .def_property_readonly("ik_support_reason", &SerialArm::ikSupportReason, "'' when ik_supported, otherwise why not")
      .def("ik_all",
           [](const SerialArm& a, Arr bMe, py::object q_ref, IkLimits limits) {
             const Pose M = readPose(bMe, "bMe");
             const JointVector ref = q_ref.is_none() ? JointVector(JointVector::Zero(a.dof())) : readJoints(q_ref, "q_ref", a.dof());
             const IkSolutions s = a.ikAll(M, ref, limits);
             std::vector<IkSolution> out(s.solution.begin(), s.solution.begin() + s.count);
             return py::make_tuple(s.status, out);
           },
           py::arg("bMe"), py::arg("q_ref") = py::none(), py::arg("limits") = IkLimits::Enforce,
           "Every closed-form solution of the flange pose bMe (4x4): (IkStatus, [IkSolution, ...]), up to\n"
           "2 shoulder x 2 elbow x 2 wrist branches; angles chosen nearest to q_ref (default zeros).")
      .def("ik_nearest",
           [](const SerialArm& a, Arr bMe, Arr q_ref, IkLimits limits) {
             const Pose M = readPose(bMe, "bMe");
             const JointVector ref = readJoints(q_ref, "q_ref", a.dof());
             JointVector q = JointVector::Constant(a.dof(), kNaN);
             IkBranch b;
             const IkStatus st = a.ikNearest(M, ref, q, limits, &b);
             return py::make_tuple(st, Eigen::VectorXd(q), b);
           },
           py::arg("bMe"), py::arg("q_ref"), py::arg("limits") = IkLimits::Enforce,
           "The solution nearest to q_ref: (IkStatus, q (NaN unless Ok), IkBranch).")
      .def("wrist_centre_reach", &SerialArm::wristCentreReach, "largest base-to-wrist-centre distance, m (about 20 ms)")
      .def("__repr__", [](const SerialArm& a) { return "SerialArm('" + a.name() + "', dof=" + std::to_string(a.dof()) + ")"; });
  m.def("denso_vs6556g", &densoVs6556g,
        "The DENSO VS-6556G (Keshmiri & Xie's arm) as a SerialArm: DH table, joint and speed limits from the\n"
        "data sheet (robots/denso_vs6556g.hpp). FK at q = 0: flange at (0.450, 0, 0.695) m, a wrist singularity.");
  m.def("denso_vs6556g_joints", []() { return densoVs6556gParameters().joints; }, "The DENSO's DhJoint list.");

  py::class_<WorkspaceBounds>(m, "WorkspaceBounds", "Part of a sphere in polar coordinates around a centre (eq 18), base frame, m, rad.")
      .def(py::init<>())
      .def_property("centre", [](const WorkspaceBounds& w) { return w.centre; },
                    [](WorkspaceBounds& w, Arr v) { w.centre = v3(v, "centre"); }, "p0 in the base frame (3,), m")
      .def_readwrite("radius_max", &WorkspaceBounds::radius_max, "R_max, m (> 0)")
      .def_readwrite("elevation_min", &WorkspaceBounds::elevation_min, "theta_min, rad, >= -pi/2")
      .def_readwrite("elevation_max", &WorkspaceBounds::elevation_max, "theta_max, rad, <= pi/2")
      .def_readwrite("azimuth_min", &WorkspaceBounds::azimuth_min, "alpha_min, rad, >= -pi")
      .def_readwrite("azimuth_max", &WorkspaceBounds::azimuth_max, "alpha_max, rad, <= pi")
      .def("validate", &WorkspaceBounds::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  m.def("default_workspace", [](const SerialArm& a, Arr eMc) { return defaultWorkspace(a, readPose(eMc, "eMc")); },
        py::arg("arm"), py::arg("eMc"), "Workspace bounds from the arm's reach (camera origin, base frame).");
  m.def("polar_coordinates", [](Arr p, Arr c) { return polarCoordinates(v3(p, "p"), v3(c, "centre")); },
        py::arg("p"), py::arg("centre"), "(R, theta, alpha) of p about centre (eq 18).");
  m.def("workspace_margin", [](const WorkspaceBounds& w, Arr p) { return workspaceMargin(w, v3(p, "p")); },
        py::arg("bounds"), py::arg("p"), "Signed distance to the nearest bound (negative outside).");
}

}  // namespace vservo::python
