// python/src/bind_planning.cpp - the trajectory planner of Keshmiri & Xie (IPOPT): velocity
// profiles, settings, the arm's constraints, plan() from numpy inputs, the result with its
// per-stage reports, and the plan as data (twist, acceleration and displacement at a time t).
#include "common.hpp"
#include "vservo/planning/arm_constraints.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/planning/velocity_profile.hpp"

namespace vservo::python {

void bindPlanning(py::module_& m) {
  py::class_<VelocityProfile>(m, "VelocityProfile",
                              "Time profile f(t) of a planned stage, V(t) = v_m f(t), 0 <= t <= t_f (s); peak 1.")
      .def(py::init([](ProfileShape shape, double t_f, double ramp) { return VelocityProfile{shape, t_f, ramp}; }),
           py::arg("shape") = ProfileShape::HalfSine, py::arg("t_f") = 10.0, py::arg("ramp_fraction") = 0.25)
      .def_readwrite("shape", &VelocityProfile::shape, "ProfileShape: HalfSine (the paper), Trapezoid, MinimumJerk")
      .def_readwrite("t_f", &VelocityProfile::t_f, "duration, s")
      .def_readwrite("ramp_fraction", &VelocityProfile::ramp_fraction, "Trapezoid: share of t_f per ramp")
      .def("validate", &VelocityProfile::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)")
      .def("value", &VelocityProfile::value, py::arg("t"), "f(t), dimensionless")
      .def("integral", &VelocityProfile::integral, py::arg("t"), "F(t) = int_0^t f, s")
      .def("rate", &VelocityProfile::rate, py::arg("t"), "f'(t), 1/s")
      .def("area", &VelocityProfile::area, "F(t_f), s");

  py::class_<PlannerSettings>(m, "PlannerSettings", "Planner description (planning/planner.hpp); validated by TrajectoryPlanner.")
      .def(py::init<>())
      .def_readwrite("camera", &PlannerSettings::camera, "CameraIntrinsics (pixel errors)")
      .def_readwrite("profile", &PlannerSettings::profile, "VelocityProfile of every stage")
      .def_property("max_twist", [](const PlannerSettings& s) { return s.max_twist; },
                    [](PlannerSettings& s, Arr v) { s.max_twist = readFixed<6, 1>(v, "max_twist"); },
                    "|v_m,j| <= max_twist_j: m/s (0..2), rad/s (3..5)")
      .def_property("feature_weights", [](const PlannerSettings& s) { return s.feature_weights; },
                    [](PlannerSettings& s, Arr v) { s.feature_weights = readFixed<6, 1>(v, "feature_weights"); },
                    "diagonal of Q for (x_c, y_c, p_z, theta_x, theta_y, theta_z)")
      .def_readwrite("samples_per_stage", &PlannerSettings::samples_per_stage, "N: constraint samples t_k = k t_f / N, k = 1..N")
      .def_readwrite("model", &PlannerSettings::model, "PredictionModel")
      .def_readwrite("reach_tolerance_px", &PlannerSettings::reach_tolerance_px, "A plan is Reached when every predicted final point is within this many pixels of its desired position.")
      .def_readwrite("solver_tolerance", &PlannerSettings::solver_tolerance, "IPOPT tol (scaled KKT error)")
      .def_readwrite("constraint_tolerance", &PlannerSettings::constraint_tolerance, "IPOPT constr_viol_tol, and the violation threshold")
      .def_readwrite("max_iterations", &PlannerSettings::max_iterations, "IPOPT max_iter per stage")
      .def_readwrite("fd_step", &PlannerSettings::fd_step, "constraint-Jacobian finite-difference step (m/s, rad/s)")
      .def_readwrite("constraint_aggregation", &PlannerSettings::constraint_aggregation, "ConstraintAggregation: PerSample or SmoothMax (default)")
      .def_readwrite("analytic_constraint_jacobian", &PlannerSettings::analytic_constraint_jacobian, "Use the constraints' analytic derivatives (TrajectoryConstraint::derivative) for the constraint Jacobian when they all provide one; otherwise (or when false) central differences of whole trajectories with step fd_step.")
      .def_readwrite("hessian", &PlannerSettings::hessian, "PlannerHessian: GaussNewton (default) or LimitedMemory")
      .def_readwrite("aggregation_slack", &PlannerSettings::aggregation_slack, "SmoothMax conservatism, fraction of each bound's range")
      .def("validate", &PlannerSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");

  py::class_<TrajectoryConstraint>(m, "TrajectoryConstraint", "A constraint on every sample bMc(t_k) of a planned trajectory.")
      .def_property_readonly("size", &TrajectoryConstraint::size, "number of values per sample")
      .def("name", &TrajectoryConstraint::name, py::arg("i"), "name of value i ('q3', 'workspace_radius', ...)")
      .def("bounds", [](const TrajectoryConstraint& c) {
        Eigen::VectorXd lo(c.size()), up(c.size());
        c.bounds(lo, up);
        return py::make_tuple(lo, up);
      }, "(lower, upper)")
      .def("evaluate", [](TrajectoryConstraint& c, Arr bMc) -> py::object {
        Eigen::VectorXd g(c.size());
        if (!c.evaluate(readPose(bMc, "bMc"), g)) return py::none();
        return py::cast(g);
      }, py::arg("bMc"), "values at the camera pose bMc (None when it cannot be evaluated)")
      .def("reset", &TrajectoryConstraint::reset, "resets the state carried along a trajectory (the IK branch followed)");
  py::class_<WorkspaceConstraint, TrajectoryConstraint>(m, "WorkspaceConstraint", "The camera inside the workspace (eq 18).")
      .def(py::init<const WorkspaceBounds&>(), py::arg("bounds"));
  py::class_<ArmJointLimitConstraint, TrajectoryConstraint>(m, "ArmJointLimitConstraint",
                                                            "Joint limits along the trajectory through the IK (eqs 19-20),\n"
                                                            "following the branch from q_start.")
      .def(py::init([](const SerialArm& arm, Arr eMc, Arr q_start, double margin) {
             return new ArmJointLimitConstraint(arm, readPose(eMc, "eMc"), readJoints(q_start, "q_start", arm.dof()), margin);
           }),
           py::arg("arm"), py::arg("eMc"), py::arg("q_start"), py::arg("margin_rad") = 0.0)
      .def("set_start", [](ArmJointLimitConstraint& c, Arr q) { c.setStart(readJoints(q, "q_start", c.arm().dof())); },
           py::arg("q_start"), "a new start configuration q (rad) for the trajectories evaluated after the next reset()");

  py::class_<PlannedStage>(m, "PlannedStage", "One stage of a plan: cV(t) = v_m f(t) from start_time.")
      .def_readonly("name", &PlannedStage::name, "\"rotation\", \"translation\" or \"coupled\"")
      .def_readonly("v_m", &PlannedStage::v_m, "peak twist (6,), camera frame")
      .def_readonly("profile", &PlannedStage::profile, "the stage's VelocityProfile")
      .def_readonly("start_time", &PlannedStage::start_time, "s, from the start of the plan")
      .def("twist_at", &PlannedStage::twistAt, py::arg("t"), "camera twist (6,) in the camera frame at stage time t (s); 0 outside [0, t_f]")
      .def("acceleration_at", &PlannedStage::accelerationAt, py::arg("t"), "body-frame rate of the twist (6,) at stage time t (m/s^2, rad/s^2)")
      .def("displacement_at", [](const PlannedStage& s, double t) { return poseMatrix(s.displacementAt(t)); }, py::arg("t"),
           "csMc(t) (4x4)");
  py::class_<Plan>(m, "Plan", "The stages in order; t from the start of the plan (s).")
      .def_readonly("stages", &Plan::stages, "the PlannedStage list, in order")
      .def("duration", &Plan::duration, "total duration of the plan, s")
      .def("twist_at", &Plan::twistAt, py::arg("t"), "camera twist (6,) in the camera frame at plan time t")
      .def("acceleration_at", &Plan::accelerationAt, py::arg("t"), "body-frame rate of the camera twist (6,) at plan time t (m/s^2, rad/s^2)")
      .def("displacement_at", [](const Plan& p, double t) { return poseMatrix(p.displacementAt(t)); }, py::arg("t"),
           "c0Mc(t) (4x4)");
  py::class_<StageReport>(m, "StageReport", "What IPOPT did for one stage.")
      .def_readonly("name", &StageReport::name, "'rotation', 'translation' or 'coupled'")
      .def_readonly("solver_status", &StageReport::solver_status, "IPOPT's ApplicationReturnStatus, e.g. \"Solve_Succeeded\"")
      .def_readonly("solver_converged", &StageReport::solver_converged, "Solve_Succeeded, Solved_To_Acceptable_Level or Search_Direction_Becomes_Too_Small")
      .def_readonly("iterations", &StageReport::iterations, "IPOPT iterations")
      .def_readonly("objective", &StageReport::objective, "final objective as the stage's prediction model sees it")
      .def_readonly("wall_time_s", &StageReport::wall_time_s, "IPOPT set-up and solve, steady clock")
      .def_readonly("objective_evaluations", &StageReport::objective_evaluations, "objective and gradient evaluations")
      .def_readonly("trajectory_evaluations", &StageReport::trajectory_evaluations, "constraint trajectories evaluated (incl. differences)")
      .def_readonly("initial_guess", &StageReport::initial_guess, "the linearised initial guess of the peaks (6,)")
      .def_readonly("v_m", &StageReport::v_m, "planned peaks (zero for the other stage's variables)")
      .def_readonly("feature_error", &StageReport::feature_error, "exact predicted s_n - s_n* at the stage end")
      .def_readonly("pixel_error", &StageReport::pixel_error, "per-point distance to the desired point, px")
      .def_readonly("min_constraint_margin", &StageReport::min_constraint_margin, "min over samples of min(g - lo, up - g); +inf if none")
      .def_readonly("tightest_constraint", &StageReport::tightest_constraint, "\"name at t = ... s\" of that margin");
  py::class_<PlanResult>(m, "PlanResult", "A plan, its status and its per-stage reports.")
      .def_readonly("status", &PlanResult::status, "PlanStatus: Reached, NotReached, Infeasible or SolverFailed")
      .def_readonly("message", &PlanResult::message, "one line explaining the status")
      .def_readonly("plan", &PlanResult::plan, "stages solved so far (all of them unless a stage failed)")
      .def_readonly("stages", &PlanResult::stages, "the per-stage StageReport list")
      .def_readonly("final_feature_error", &PlanResult::final_feature_error, "exact prediction at the plan's end")
      .def_readonly("final_pixel_error", &PlanResult::final_pixel_error, "predicted distance of each point to its desired pixel at the end (4,), px")
      .def_readonly("max_pixel_error", &PlanResult::max_pixel_error, "the largest of final_pixel_error, px")
      .def_readonly("min_constraint_margin", &PlanResult::min_constraint_margin, "smallest constraint margin along the plan (units of each constraint)")
      .def_readonly("s_final", &PlanResult::s_final, "predicted final normalised points (2x4)")
      .def_property_readonly("bMc_final", [](const PlanResult& r) { return poseMatrix(r.bMc_final); }, "predicted final camera pose in the base frame (4x4)")
      .def_readonly("wall_time_s", &PlanResult::wall_time_s, "planning wall time, s");

  py::class_<TrajectoryPlanner>(m, "TrajectoryPlanner",
                                "Trajectory-planned IBVS (Keshmiri & Xie): twist peaks solved by IPOPT so that the predicted\n"
                                "features at t_f match the desired ones, under velocity bounds and the constraints.")
      .def(py::init<const PlannerSettings&>(), py::arg("settings"), "ValueError 'PlannerSettings: field: reason'.")
      .def_property_readonly("settings", &TrajectoryPlanner::settings, "the PlannerSettings (a copy)")
      .def("plan",
           [](const TrajectoryPlanner& p, Arr c0P, Arr s_star, Arr bMc0,
              const std::vector<TrajectoryConstraint*>& constraints, PlanMode mode) {
             PlanningProblem prob;
             prob.c0P = readFixed<3, 4>(c0P, "c0P");
             prob.s_star = readFixed<2, 4>(s_star, "s_star");
             prob.bMc0 = readPose(bMc0, "bMc0");
             for (TrajectoryConstraint* c : constraints)
               if (!c) throwValue("constraints: None in the list");
             prob.constraints = constraints;
             py::gil_scoped_release release;  // IPOPT runs without the GIL
             return p.plan(prob, mode);
           },
           py::arg("c0P"), py::arg("s_star"), py::arg("bMc0") = Matrix4d::Identity(),
           py::arg("constraints") = std::vector<TrajectoryConstraint*>{}, py::arg("mode") = PlanMode::Decoupled,
           "Plans from the target points c0P (3x4, m, initial camera frame), the desired normalised points s_star\n"
           "(2x4) and the initial camera pose bMc0 (4x4, base frame), under the constraints (kept alive by the\n"
           "caller). Releases the GIL; a Ctrl-C during IPOPT's solve is raised when the solve returns.\n"
           "ValueError for bad input; every numerical outcome is a PlanStatus.")
      .def("plan_from_image",
           [](const TrajectoryPlanner& p, Arr s0, Arr Z0, Arr s_star, Arr bMc0,
              const std::vector<TrajectoryConstraint*>& constraints, PlanMode mode) {
             PlanningProblem prob = PlanningProblem::fromImage(readFixed<2, 4>(s0, "s0"), readFixed<4, 1>(Z0, "Z0"),
                                                               readFixed<2, 4>(s_star, "s_star"), readPose(bMc0, "bMc0"));
             for (TrajectoryConstraint* c : constraints)
               if (!c) throwValue("constraints: None in the list");
             prob.constraints = constraints;
             py::gil_scoped_release release;
             return p.plan(prob, mode);
           },
           py::arg("s0"), py::arg("Z0"), py::arg("s_star"), py::arg("bMc0") = Matrix4d::Identity(),
           py::arg("constraints") = std::vector<TrajectoryConstraint*>{}, py::arg("mode") = PlanMode::Decoupled,
           "As plan(), from the initial normalised points s0 (2x4) and their (estimated) depths Z0 (4,) m.");
  m.def("predict_points",
        [](Arr csP, Arr xi) { return Points4(predictPoints(readFixed<3, 4>(csP, "csP"), readFixed<6, 1>(xi, "xi"))); },
        py::arg("csP"), py::arg("xi"), "Exact normalised image (2x4) after the camera moved by exp_se3(xi).");
}

}  // namespace vservo::python
