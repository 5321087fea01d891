// vservo/planning/planner.hpp - trajectory-planned IBVS (Keshmiri & Xie, Sections III-V): the
// camera twist is a fixed direction scaled by a velocity profile, its peak is found by a
// constrained optimisation (IPOPT, interior point) so that the predicted image features at t_f
// match the desired ones, respecting velocity bounds and robot constraints along the trajectory.
//
// Frames
//   b    robot base frame; bMc0 is the camera pose at the start of the plan.
//   c0   camera frame at the start of the plan; the target points c0P are given in it (metres).
//   cs   camera frame at the start of a stage (c0 for the first stage).
//   c    the moving camera frame. A stage plays the body twist cV(t) = v_m f(t) (m/s, rad/s, in
//        the moving camera frame, i.e. constant components in c), so the stage's displacement is
//        exactly  csMc(t) = expSE3(v_m F(t)),  F(t) = int_0^t f  (velocity_profile.hpp).
// Units: SI (m, rad, s); image quantities in normalised coordinates unless named _px.
//
// Prediction (PredictionModel)
//   Exact             move the camera by expSE3(v_m F(t)), re-project the 3D points, measure the
//                     six features (features/six_features.hpp). Exact for a rigid, static target
//                     and correct depths.
//   FixedInteraction  the paper's eq 15: s_n(t) = s_n(start) + A(start) v_m F(t), with A the 6x6
//                     feature interaction matrix at the stage start (its image and depths).
//   Constraints are always evaluated on the exact camera poses (the motion itself is exact).
//
// Modes (PlanMode)
//   Decoupled  the paper: stage "rotation" (variables w_x, w_y, w_z; objective on theta_x,
//              theta_y, theta_z), then stage "translation" from the pose where the first ends
//              (variables v_x, v_y, v_z; objective on x_c, y_c, p_z).
//   Coupled    one stage "coupled": all six twist peaks, all six features.
//
// The optimisation of one stage
//   variables   the stage's components of v_m, bounds |v_m,j| <= max_twist_j (eq 23)
//   objective   e^T W e, e = sixFeatureError(s_n(t_f), s_n*) (angles wrapped to (-pi, pi]),
//               W = diag(feature_weights) restricted to the stage's features (eq 21)
//   constraints every value of every TrajectoryConstraint at the camera poses bMc(t_k),
//               t_k = k t_f / N, k = 1..N (N = samples_per_stage, so t_N = t_f), with the bounds
//               the constraint reports. Before the samples of each candidate trajectory the
//               planner calls reset() and replays the poses already committed (the initial pose
//               and, for the translation stage, every sample of the rotation stage; values
//               discarded), so a stateful constraint (an IK branch) sees one continuous motion.
//               The initial pose itself is checked once before planning.
//   gradients   objective: analytic, grad = 2 F(t_f) (A(t_f) J_r(xi))^T W e with A(t_f) the
//               feature interaction matrix at the predicted final image and J_r the SE(3) right
//               Jacobian at xi = v_m F(t_f) (FixedInteraction: 2 F A(start)^T W e). Constraint
//               Jacobian: central finite differences of whole trajectories with the absolute step
//               fd_step (default 1e-6 m/s or rad/s) on each variable.
//   Hessian     IPOPT limited-memory quasi-Newton (L-BFGS, 20 pairs); IPOPT prints nothing
//               (print_level 0, banner suppressed) and reads no option file. Other IPOPT
//               options: tol = solver_tolerance, constr_viol_tol = constraint_tolerance,
//               bound_relax_factor 0, mu_strategy adaptive, acceptable_iter 5,
//               max_iter = max_iterations.
//   initial     the linearised solution  v = -(W^1/2 A_sub F(t_f))^+ W^1/2 e0  with A_sub the
//   guess       stage's rows/columns of A at the stage start, each component clipped to
//               +-0.95 max_twist.
//
// Results: PlanResult carries a status (never an exception for numerical failure), the plan as
// data (Plan: per stage v_m, profile, start time; twistAt(t) for an executor) and per-stage
// reports (IPOPT status text, iterations, objective, wall time, predicted errors, constraint
// margins). Bad settings or problem input throw InvalidArgument naming the field.
// Evaluation functions used inside the optimisation allocate nothing once a stage is set up.
#pragma once

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "vservo/core/types.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/planning/constraints.hpp"
#include "vservo/planning/velocity_profile.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

enum class PredictionModel { Exact, FixedInteraction };
enum class PlanMode { Decoupled, Coupled };

constexpr std::string_view toString(PredictionModel v) {
  switch (v) {
    case PredictionModel::Exact: return "exact";
    case PredictionModel::FixedInteraction: return "fixed_interaction";
  }
  return "exact";
}

constexpr std::string_view toString(PlanMode v) {
  switch (v) {
    case PlanMode::Decoupled: return "decoupled";
    case PlanMode::Coupled: return "coupled";
  }
  return "decoupled";
}

/// Immutable planner description; validated once by the TrajectoryPlanner constructor.
/// How the sampled trajectory constraints reach IPOPT.
enum class ConstraintAggregation {
  PerSample,  ///< one IPOPT constraint per value and sample (N x values constraints)
  /// Per value, a log-sum-exp smooth maximum over the samples of the violation of each bound
  /// (2 x values constraints). It over-estimates the true maximum by at most
  /// aggregation_slack x (bound range), so a plan that satisfies it satisfies every sample's
  /// bounds; IPOPT's linear systems shrink from hundreds of rows to a few dozen.
  SmoothMax,
};

/// The Hessian IPOPT works with.
enum class PlannerHessian {
  GaussNewton,    ///< 2 G^T W G of the weighted feature error (G = d e / d v_m); constraints' curvature left out
  LimitedMemory,  ///< IPOPT's L-BFGS approximation
};

constexpr std::string_view toString(ConstraintAggregation v) {
  switch (v) {
    case ConstraintAggregation::PerSample: return "per_sample";
    case ConstraintAggregation::SmoothMax: return "smooth_max";
  }
  return "smooth_max";
}

constexpr std::string_view toString(PlannerHessian v) {
  switch (v) {
    case PlannerHessian::GaussNewton: return "gauss_newton";
    case PlannerHessian::LimitedMemory: return "limited_memory";
  }
  return "gauss_newton";
}

struct PlannerSettings {
  CameraIntrinsics camera;  ///< used for pixel errors; must validate
  VelocityProfile profile;  ///< shape and duration of every stage (paper: half-sine, 10 s)
  /// Symmetric bounds |v_m,j| <= max_twist_j (eq 23): m/s for j = 0..2, rad/s for j = 3..5.
  Vector6d max_twist = (Vector6d() << 0.1, 0.1, 0.1, 0.1, 0.1, 0.3).finished();
  /// Diagonal of Q for (x_c, y_c, p_z, theta_x, theta_y, theta_z); >= 0, at least one > 0 among
  /// the first three and among the last three.
  Vector6d feature_weights = Vector6d::Ones();
  int samples_per_stage = 40;  ///< N: constraint samples t_k = k t_f / N, k = 1..N
  PredictionModel model = PredictionModel::Exact;
  /// A plan is Reached when every predicted final point is within this many pixels of its
  /// desired position.
  double reach_tolerance_px = 0.5;
  double solver_tolerance = 1e-9;      ///< IPOPT tol (scaled KKT error)
  double constraint_tolerance = 1e-7;  ///< IPOPT constr_viol_tol, and the violation threshold
  int max_iterations = 200;            ///< IPOPT max_iter per stage
  double fd_step = 1e-6;               ///< constraint-Jacobian finite-difference step (m/s, rad/s)
  ConstraintAggregation constraint_aggregation = ConstraintAggregation::SmoothMax;
  /// Use the constraints' analytic derivatives (TrajectoryConstraint::derivative) for the
  /// constraint Jacobian when they all provide one; otherwise (or when false) central
  /// differences of whole trajectories with step fd_step.
  bool analytic_constraint_jacobian = true;
  PlannerHessian hessian = PlannerHessian::GaussNewton;
  double aggregation_slack = 1e-3;     ///< SmoothMax conservatism, fraction of each bound's range

  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;
};

/// One planning task. The constraints are not owned and must outlive plan().
struct PlanningProblem {
  Points3x4 c0P = Points3x4::Zero();  ///< target points in the initial camera frame, metres
  Points4 s_star = Points4::Zero();   ///< desired normalised image points, same order
  Pose bMc0 = Pose::Identity();       ///< initial camera pose in the robot base frame
  std::vector<TrajectoryConstraint*> constraints;

  /// From the initial image and (estimated) depths: c0P = backProject(s0, Z0).
  static PlanningProblem fromImage(const Points4& s0, const Vector4d& Z0, const Points4& s_star,
                                   const Pose& bMc0);
};

/// One stage of a plan, playable by an executor.
struct PlannedStage {
  std::string name;  ///< "rotation", "translation" or "coupled"
  Twist v_m = Twist::Zero();  ///< peak twist, camera frame (m/s, rad/s)
  VelocityProfile profile;
  double start_time = 0.0;  ///< s, from the start of the plan

  /// Camera twist in the camera frame at stage time t (0 outside [0, t_f]).
  Twist twistAt(double t) const { return v_m * profile.value(t); }
  /// Body-frame derivative of the twist components (m/s^2, rad/s^2).
  Twist accelerationAt(double t) const { return v_m * profile.rate(t); }
  /// csMc(t): camera pose at stage time t relative to the stage start.
  Pose displacementAt(double t) const { return expSE3(v_m * profile.integral(t)); }
};

/// The stages in order; times t are measured from the start of the plan.
struct Plan {
  std::vector<PlannedStage> stages;
  double duration() const;
  /// Camera twist (camera frame) at plan time t; zero before 0 and after duration().
  Twist twistAt(double t) const;
  Twist accelerationAt(double t) const;
  /// c0Mc(t): camera pose at plan time t relative to the initial camera frame.
  Pose displacementAt(double t) const;
};

enum class PlanStatus {
  Reached,       ///< feasible, every predicted final point within reach_tolerance_px
  NotReached,    ///< the solver converged and the plan is feasible, but the predicted final
                 ///< image is farther than reach_tolerance_px (bounds or constraints prevent it,
                 ///< or decoupling leaves a residual): a closed-loop stage must finish the task
  Infeasible,    ///< no trajectory respects the constraints (IPOPT's verdict, a violated margin
                 ///< at the solution, or an initial pose that already violates a constraint)
  SolverFailed,  ///< IPOPT error, iteration limit or non-finite numbers, and not reached
};

constexpr std::string_view toString(PlanStatus v) {
  switch (v) {
    case PlanStatus::Reached: return "reached";
    case PlanStatus::NotReached: return "not_reached";
    case PlanStatus::Infeasible: return "infeasible";
    case PlanStatus::SolverFailed: return "solver_failed";
  }
  return "solver_failed";
}

struct StageReport {
  std::string name;
  std::string solver_status;  ///< IPOPT's ApplicationReturnStatus, e.g. "Solve_Succeeded"
  bool solver_converged = false;  ///< Solve_Succeeded, Solved_To_Acceptable_Level or
                                  ///< Search_Direction_Becomes_Too_Small (no further progress)
  int iterations = 0;
  double objective = 0.0;    ///< final objective as the stage's prediction model sees it
  double wall_time_s = 0.0;  ///< IPOPT set-up and solve, steady clock
  int objective_evaluations = 0;   ///< objective and gradient evaluations
  int trajectory_evaluations = 0;  ///< constraint trajectories evaluated (incl. differences)
  Twist initial_guess = Twist::Zero();
  Twist v_m = Twist::Zero();              ///< planned peaks (zero for the other stage's variables)
  Vector6d feature_error = Vector6d::Zero();  ///< exact predicted s_n - s_n* at the stage end
  Vector4d pixel_error = Vector4d::Zero();    ///< per-point distance to the desired point, px
  double min_constraint_margin = 0.0;  ///< min over samples of min(g - lo, up - g); +inf if none
  std::string tightest_constraint;     ///< "name at t = ... s" of that margin
  /// The peaks the stage would need without velocity bounds or constraints (exact model, from
  /// the stage's start), computed before solving; NaN when that solve did not reach the stage's
  /// features.
  Twist required_v_m = Twist::Constant(kNaN);
  /// Non-empty when required_v_m exceeds max_twist: the component, the turn or move the image
  /// asks for, what t_f allows, and the t_f_s (or max_twist) that would fit, e.g. "stage rotation
  /// at the w_z bound: the image asks for a turn of 125 deg about the camera's z axis, and
  /// half_sine over t_f_s = 10 at |w_z| <= 0.3 rad/s turns at most 109.4 deg: t_f_s >= 11.5
  /// needed (or max_twist w_z >= 0.329 rad/s)". PlanResult::message then ends with
  /// "; cause: " and the first such note.
  std::string bound_note;
  std::vector<std::string> at_bound;  ///< components of v_m at their bound ("w_z", ...)
};

struct PlanResult {
  PlanStatus status = PlanStatus::SolverFailed;
  std::string message;  ///< one line explaining the status
  Plan plan;            ///< stages solved so far (all of them unless a stage failed)
  std::vector<StageReport> stages;
  Vector6d final_feature_error = Vector6d::Zero();  ///< exact prediction at the plan's end
  Vector4d final_pixel_error = Vector4d::Zero();
  double max_pixel_error = 0.0;
  double min_constraint_margin = 0.0;
  Points4 s_final = Points4::Zero();    ///< predicted final normalised points
  Pose bMc_final = Pose::Identity();    ///< predicted final camera pose in the base frame
  double wall_time_s = 0.0;
};

class TrajectoryPlanner {
 public:
  /// Throws InvalidArgument ("PlannerSettings: field: reason") if the settings do not validate.
  explicit TrajectoryPlanner(const PlannerSettings& settings);

  /// Plans the task. Throws InvalidArgument for bad problem input (non-finite values, a point
  /// behind the initial camera, a degenerate image, a null or ill-sized constraint); every
  /// numerical outcome is a status in the result (PlanResult::status, PlanStatus above):
  ///   Reached       every predicted final point within reach_tolerance_px
  ///   NotReached    every stage converged and the plan is feasible, but the predicted final image
  ///                 is farther than reach_tolerance_px
  ///   Infeasible    the initial pose already violates a constraint, or a stage is infeasible
  ///                 (IPOPT's verdict, or a margin below -constraint_tolerance at its solution)
  ///   SolverFailed  non-finite numbers in a stage, or a stage did not converge (IPOPT error,
  ///                 iteration limit) and the plan is not reached
  /// PlanResult::message says which stage and why.
  PlanResult plan(const PlanningProblem& problem, PlanMode mode = PlanMode::Decoupled) const;

  const PlannerSettings& settings() const { return settings_; }

 private:
  PlannerSettings settings_;
};

// ---- Prediction helpers (used by the planner, public for tests, studies and executors) ----

/// Exact image after the camera moved by csMc = expSE3(xi) from the frame in which the points
/// csP are given: s = project(csMc^-1 csP). Allocation-free.
Points4 predictPoints(const Points3x4& csP, const Vector6d& xi);

/// The paper's eq 15 for the six features: s_n(start) + A(start) v_m F, angles wrapped.
Vector6d predictSixFeaturesLinear(const Points4& s_start, const Vector4d& Z_start,
                                  const Twist& v_m, double F);

/// Reference integration of the point velocities (eq 3) with the depth rate
/// Z_dot = -v_z + Z (x w_y - y w_x) under cV(t) = v_m f(t): classical RK4 with `steps` equal
/// steps over [0, t]. For verification of predictPoints.
Points4 integratePointVelocities(const Points4& s0, const Vector4d& Z0, const Twist& v_m,
                                 const VelocityProfile& profile, double t, int steps);


/// d e / d v_m of the Exact model at the end of a stage (6x6); false when a point is behind the
/// camera or the image is degenerate.
bool exactStageErrorJacobian(const Points3x4& csP, const Twist& v_m, double F, Matrix6d& G);

/// Objective e^T W e of the Exact model for points csP, desired features sn_star, weights W and
/// displacement xi = v_m F; if gradient is not null, writes d objective / d v_m (all six
/// components). Returns NaN when a point reaches Z <= 1e-9 or the image degenerates.
double exactStageObjective(const Points3x4& csP, const Vector6d& sn_star, const Vector6d& weights,
                           const Twist& v_m, double F, Vector6d* gradient);

}  // namespace vservo
