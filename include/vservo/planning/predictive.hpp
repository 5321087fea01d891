// vservo/planning/predictive.hpp - visual predictive control (receding-horizon, constrained IBVS)
// of four image points: at each camera frame (or every solve_every frames), from the measured
// points and their depth estimates, IPOPT solves for the camera motion over a horizon with the
// exact SE(3) prediction of the planner (planner.hpp), the first part is applied, and the next
// solve starts from the next frame, warm-started from the shifted solution. After Allibert,
// Courtial and Chaumette (IEEE T-RO 26(6), 2010) and Hajiloo, Keshmiri, Xie and Wang (IEEE TIE
// 63(4), 2016); docs/predictive.md has the formulation, the choices and the measurements.
//
// Frames
//   c0   the camera frame at the frame being solved from (the measured points s0 are in it);
//   c    the predicted camera frame at horizon time t; c0Mc(t) is the predicted displacement;
//   b    the robot's base frame (arm constraints only): bMc0 is the camera pose the robot
//        reports (its forward kinematics with its MODEL hand-eye eMc), e the flange.
// Units: SI (m, rad, s); pixels where named _px; image points in normalised coordinates.
//
// Parameterisation: the camera body twist over the horizon [0, T] (T = horizon_s) is piecewise
// constant in `blocks` blocks of durations T_0 .. T_{blocks-1} (T_0 = first_block_s, the others
// equal; all equal when first_block_s = 0): cV(t) = v_j on block j (m/s, rad/s, constant
// components in the moving camera frame). The prediction is exact for a rigid, static target
// with correct depths:
//   c0Mc(t) = exp(v_0 T_0) ... exp(v_{j-1} T_{j-1}) exp(v_j (t - t_j)),  t_j the start of block j,
//   cP(t) = c0Mc(t)^-1 c0P,  c0P = backProject(s0, Z0),  s(t) = project(cP(t)).
// A short first block (the part that is applied before the next solve) and long later ones let a
// horizon long enough to see the joint limits of a whole motion keep a fast first response.
//
// The optimisation at one frame (samples: `samples` in all, spread over the blocks in proportion
// to their count, samples / blocks each (the remainder to the first), evenly inside each block;
// each sample's stage term weighted by w_k = (t_k - t_{k-1}) / T)
//   variables  v_0..v_{blocks-1}, |v_j,i| <= max_twist_i (eq 23 of the planning paper), and one
//              slack sigma_c >= 0 per soft constraint class c (in the class's units).
//   objective  sum_k w_k |Q^1/2 e_k|^2 + terminal_weight |Q^1/2 e_N|^2
//              + point_weight sum_k w_k |s_k - s*|^2 + sum_j |R^1/2 (v_j - v_{j-1})|^2
//              + effort_weight sum_j |v_j ./ max_twist|^2 / blocks
//              + sum_c penalty_c (sigma_c + sigma_c^2 / 2),
//              e_k = sixFeatureError(sixFeatures(s_k), s_n*) (features/six_features.hpp, angles
//              wrapped), v_{-1} = the twist being applied when the frame was taken, Q =
//              diag(feature_weights), R = diag(rate_weight).
//   constraints at every sample, per class (each can be off, hard or soft):
//     visibility    every point's predicted pixel (the controller's camera model) inside
//                   [m, width - m] x [m, height - m], m = visibility_margin_px (8 values: u, v);
//     joint limits  q(t_k) from the inverse kinematics of bMc0 c0Mc(t_k) eMc^-1, the branch
//                   followed from the current configuration (the planner's
//                   ArmJointLimitConstraint rule), inside [q_min + margin, q_max - margin];
//     joint speeds  q_dot(t_k) = eJe(q(t_k))^-1 eVc cV(t_k), |q_dot_i| <= joint_speed_fraction
//                   qdot_max_i;
//     workspace     (R, theta, alpha) of the camera position (eq 18, robots/workspace.hpp).
//   Samples are aggregated per value and side by a log-sum-exp smooth maximum (as in the
//   planner; conservative by at most aggregation_slack times a scale per class):
//   hard  smax_k(g - up) <= 0, soft  smax_k(g - up) <= sigma_c (the same for lower bounds). A
//   hard bound the current state violates (or is within the conservatism of) is moved out to
//   the current value (zero motion stays feasible), so a hard constraint never makes the problem
//   infeasible by itself; a soft one reports its slack.
//   Derivatives: analytic (the SE(3) right Jacobian of each block, the feature and point
//   interaction matrices, eJe^-1 eVc, the derivative of eJe^-1 through eJe_dot for the joint
//   speeds); Hessian: Gauss-Newton of the least-squares terms plus the slacks' (exact);
//   all checked against finite differences (tests/test_predictive.cpp).
//
// The receding horizon (update(), at every loop cycle; the Controller interface):
//   at a frame on which a solve is due (every solve_every frames): solve; a solved plan starts at
//   that frame's time t0. Between solves, and whenever a solve is late or failed, the last plan
//   continues: the command is the plan's twist at t - t0, or zero once t - t0 reaches the
//   horizon (the plan is exhausted). The command is therefore always a plan twist inside
//   max_twist, or zero. Per frame status (PredictiveSolve): solved, held (no solve due), late
//   (the solve took longer than deadline_s of wall time, or IPOPT stopped at that CPU time: its
//   result is not used), failed (no convergence within max_iterations, a numerical failure, an
//   input it cannot solve from), with counters and timings in stats(). update() returns Ok in
//   all of these; it returns FeatureLost (a point not Ok), NotFinite (a non-finite point or
//   depth) or KinematicsFailed (arm constraints on and no joint state) with a zero command, as
//   the other point controllers do.
//   Solve modes: Synchronous (the solve runs inside update(): deterministic, for simulated time),
//   Background (a worker thread solves the newest due frame while update() keeps playing the
//   current plan, and adopts a new plan at the first cycle after it is ready: for the wall clock,
//   where a 10 ms solve inside a 1 ms cycle would miss deadlines).
//
// Allocation: update() at a cycle without a solve, and every evaluation of the objective, the
// constraints and their derivatives, allocate nothing (tests/test_no_alloc.cpp). The IPOPT solve
// itself allocates internally (IPOPT and MUMPS); the controller's own workspaces are preallocated
// at construction. Bad settings throw InvalidArgument naming the field; nothing in update()
// throws.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "vservo/control/controller.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/robots/workspace.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

/// Largest number of piecewise-constant blocks of the horizon.
constexpr int kMaxPredictiveBlocks = 4;

enum class ConstraintMode { Off, Hard, Soft };

constexpr std::string_view toString(ConstraintMode m) {
  switch (m) {
    case ConstraintMode::Off: return "off";
    case ConstraintMode::Hard: return "hard";
    case ConstraintMode::Soft: return "soft";
  }
  return "off";
}

/// The constraint classes, in this order in every per-class array.
enum PredictiveConstraint : int { kVisibility = 0, kJointLimits = 1, kJointSpeeds = 2, kWorkspace = 3 };
constexpr int kPredictiveConstraints = 4;

constexpr std::string_view predictiveConstraintName(int c) {
  switch (c) {
    case kVisibility: return "visibility";
    case kJointLimits: return "joint_limits";
    case kJointSpeeds: return "joint_speeds";
    case kWorkspace: return "workspace";
  }
  return "unknown";
}

enum class PredictiveSolveMode { Synchronous, Background };

constexpr std::string_view toString(PredictiveSolveMode m) {
  switch (m) {
    case PredictiveSolveMode::Synchronous: return "synchronous";
    case PredictiveSolveMode::Background: return "background";
  }
  return "synchronous";
}

/// What happened at one frame (and the outcome of one solve).
enum class PredictiveSolve {
  None,    ///< no frame yet, or no solve attempted yet
  Solved,  ///< a new plan from this frame
  Held,    ///< no solve due at this frame (solve_every > 1, or the background solver is busy)
  Late,    ///< the solve exceeded deadline_s: the last plan continues
  Failed,  ///< the solver found no usable plan: the last plan continues
};

constexpr std::string_view toString(PredictiveSolve s) {
  switch (s) {
    case PredictiveSolve::None: return "none";
    case PredictiveSolve::Solved: return "solved";
    case PredictiveSolve::Held: return "held";
    case PredictiveSolve::Late: return "late";
    case PredictiveSolve::Failed: return "failed";
  }
  return "none";
}

/// Immutable description; validated by the PredictiveController constructor.
struct PredictiveSettings {
  CameraIntrinsics camera;      ///< the controller's camera model (pixels of the visibility bound)
  double horizon_s = 2.0;       ///< T, s (> 0)
  int samples = 20;             ///< N, cost and constraint samples over the horizon, [1, 200]
  int blocks = 1;               ///< piecewise-constant twists over the horizon, [1, kMaxPredictiveBlocks]
  /// Duration of the first block (s); the other blocks share the rest of the horizon equally.
  /// 0: all blocks equal. With blocks >= 2, in [0, horizon_s).
  double first_block_s = 0.0;
  int solve_every = 1;          ///< solve at every k-th frame, >= 1
  /// |v_j,i| <= max_twist_i: m/s (i = 0..2), rad/s (i = 3..5); the planner's eq 23 by default.
  Vector6d max_twist = (Vector6d() << 0.1, 0.1, 0.1, 0.1, 0.1, 0.3).finished();
  /// Q: weights of (x_c, y_c, p_z, theta_x, theta_y, theta_z), >= 0, one of them > 0 unless
  /// point_weight > 0.
  Vector6d feature_weights = Vector6d::Ones();
  double terminal_weight = 1.0;  ///< weight of the last sample's six-feature error, >= 0
  double point_weight = 0.0;     ///< weight of the normalised point error |s_k - s*|^2, >= 0
  /// R: weights of the twist changes v_j - v_{j-1} (s^2/m^2, s^2/rad^2), >= 0.
  Vector6d rate_weight = Vector6d::Zero();
  /// Weight of the control effort sum_j |v_j ./ max_twist|^2 / blocks (dimensionless), >= 0: a
  /// small value keeps the Gauss-Newton Hessian well conditioned along directions the features
  /// barely see.
  double effort_weight = 1e-6;

  std::array<ConstraintMode, kPredictiveConstraints> modes = {ConstraintMode::Hard, ConstraintMode::Hard,
                                                              ConstraintMode::Soft, ConstraintMode::Hard};
  /// Slack penalty per soft class, per unit of its values (px, rad, rad/s, workspace units), > 0.
  std::array<double, kPredictiveConstraints> penalty = {10.0, 1000.0, 100.0, 1000.0};
  double visibility_margin_px = 10.0;  ///< >= 0, less than half the image
  double joint_margin_rad = 0.0349065850398866;  ///< 2 deg, >= 0
  double joint_speed_fraction = 1.0;   ///< of the arm's speed limits, (0, 1]
  /// The workspace bounds shrunk by this distance (m): the radius by it, the elevation and
  /// azimuth bounds by it divided by the camera's current distance from the centre. >= 0.
  /// (An azimuth range of the full circle is no constraint: atan2 would jump at +-180 deg.)
  double workspace_margin_m = 0.01;

  int max_iterations = 60;        ///< IPOPT max_iter per solve, >= 1
  double tolerance = 1e-6;        ///< IPOPT tol, > 0
  /// IPOPT acceptable_tol (> 0): a solve also ends after 3 consecutive iterations below it.
  double acceptable_tolerance = 1e-3;
  double deadline_s = 0.0;        ///< wall-clock budget of one solve (s); 0: none
  /// Smooth-max conservatism, (0, 0.1]: the maximum of a class's value over the samples is
  /// over-estimated by at most this times 100 px (visibility), 1 rad (joint angles), 10 rad/s
  /// (joint speeds), 1 m or rad (workspace). A hard bound is moved out to the current value plus
  /// this much when the state is within it (zero motion stays feasible): the predicted
  /// trajectory may then end that much beyond the bound (0.1 px, 1e-3 rad by default).
  double aggregation_slack = 1e-3;
  /// true: one constraint per value, side and sample (2 x values x samples rows) instead of the
  /// smooth maxima (2 x values rows).
  bool per_sample_constraints = false;
  /// The Hessian IPOPT gets: false: Gauss-Newton of the least-squares terms (the constraints'
  /// curvature left out); true: the Lagrangian's, by forward differences of its analytic
  /// gradient (variables() extra derivative evaluations per iteration).
  bool exact_hessian = true;
  PredictiveSolveMode solve_mode = PredictiveSolveMode::Synchronous;
  /// A solve without a plan to warm-start from (the first one, or after the last plan ended)
  /// starts from several guesses - zero motion, the linearised least-squares twist, and a turn
  /// about the optical axis each way at 0.9 max_twist - and keeps the best solved plan: the
  /// direction of a large rotation is a choice a local solver started at rest cannot make.
  bool multi_start = true;

  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;
};

/// The robot model behind the joint-limit, joint-speed and workspace constraints (the
/// controller's model: with a hand-eye error, eMc is the calibrated one, not the true one).
struct PredictiveArmModel {
  SerialArmParameters arm;
  Pose eMc = Pose::Identity();
  bool has_workspace = false;
  WorkspaceBounds workspace;
};

/// The state a solve starts from.
struct PredictiveState {
  Points4 s = Points4::Zero();    ///< measured normalised points (the controller's camera model)
  Vector4d Z = Vector4d::Ones();  ///< their depths, m
  JointVector q;                  ///< joint angles (arm constraints; size 0: none)
  Pose bMc = Pose::Identity();    ///< the robot's camera pose (arm constraints)
  Twist v_prev = Twist::Zero();   ///< the twist being applied (the rate term's v_{-1})
};

/// A plan: the blocks' twists from time t0.
struct PredictivePlan {
  bool valid = false;
  double t0_s = 0.0;     ///< loop time of the frame it was solved from
  int blocks = 0;
  std::array<double, kMaxPredictiveBlocks> duration{};  ///< of each block, s
  std::array<Twist, kMaxPredictiveBlocks> v{};
  double horizon() const;
  /// The twist at time tau after t0 (zero outside [0, horizon)).
  Twist twistAt(double tau) const;
  /// c0Mc(tau): the displacement after tau (clamped to the horizon).
  Pose displacementAt(double tau) const;
};

/// One solve.
struct PredictiveSolveReport {
  PredictiveSolve status = PredictiveSolve::None;
  const char* solver_status = "";  ///< IPOPT's return status (a literal), or why no solve ran
  int iterations = 0;
  double wall_time_s = 0.0;
  double objective = 0.0;           ///< including the slack penalties
  Twist v_first = Twist::Zero();    ///< the first block's twist
  /// Slack of each soft class at the solution (its units; 0 for hard or off classes).
  std::array<double, kPredictiveConstraints> slack{};
  /// Smallest margin of each class along the predicted trajectory with its unrelaxed bounds
  /// (negative: predicted violation; +inf: class off).
  std::array<double, kPredictiveConstraints> min_margin{};
  double predicted_final_error_px = 0.0;  ///< largest point error at the horizon's end, model px
};

/// Counters of a run (since construction or resetStats()).
struct PredictiveStats {
  long frames = 0, solves = 0, solved = 0, held = 0, late = 0, failed = 0;
  long exhausted_cycles = 0;  ///< cycles whose plan had ended (zero command)
  long max_consecutive_unsolved = 0;  ///< longest run of solves in a row that were late or failed
  long iterations_total = 0;
  int iterations_max = 0;
  double wall_time_total_s = 0.0, wall_time_max_s = 0.0;
  /// Wall times of the solves in 0.1 ms bins (the last bin: >= 99.9 ms): percentiles without
  /// allocation.
  std::array<long, 1000> wall_time_histogram{};
  std::array<double, kPredictiveConstraints> max_slack{};
  std::array<long, kPredictiveConstraints> solves_with_slack{};  ///< solved with slack > 1e-9
  /// Nearest-rank percentile of the solve wall times from the histogram (bin upper edge), s.
  double wallTimePercentile(double p) const;
};

class PredictiveController final : public Controller {
 public:
  /// n = 4 points (the six features need four). arm: the model for the joint and workspace
  /// constraints, or null (then those classes are off whatever settings.modes say: a free
  /// camera, any robot). Throws InvalidArgument naming the field on bad settings, depth
  /// settings or arm model.
  PredictiveController(const PredictiveSettings& settings, const PointDepthSettings& depth,
                       const PredictiveArmModel* arm = nullptr);
  ~PredictiveController() override;
  PredictiveController(const PredictiveController&) = delete;
  PredictiveController& operator=(const PredictiveController&) = delete;

  /// The desired normalised points s* (the controller's camera model), same order. Throws
  /// InvalidArgument when one is not finite.
  void setDesired(const Points4& s_star);
  /// Replaces the depth rule (not owned; null restores the settings' rule).
  void setDepth(PointDepth* depth);
  /// Replaces the wall clock of the solves' timings (tests of the late path); null: steady clock.
  void setSolveClock(double (*clock)());

  // Controller
  std::string_view name() const override { return "predictive"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  int pointCount() const override { return 4; }
  /// Forgets the plan (a new stage starts at rest); stats are kept.
  void start(const ControlInput& input) override;
  /// One cycle (header comment): Ok (solved, held, late, failed frames and cycles between
  /// frames), FeatureLost, NotFinite, KinematicsFailed, or InvalidInput (a frame that does not
  /// have four points, or setDesired() never called); every status but Ok with a zero command.
  StepStatus update(const ControlInput& input, Command& command) override;
  double errorNorm() const override { return error_norm_; }

  /// One synchronous solve from `state` at loop time t0_s, warm-started from the current plan:
  /// the plan is adopted when solved. (Tests, benchmarks; update() calls it in Synchronous mode;
  /// not to be called while a Background controller runs.)
  const PredictiveSolveReport& solve(const PredictiveState& state, double t0_s);

  const PredictivePlan& plan() const { return plan_; }
  const PredictiveSolveReport& lastReport() const { return report_; }
  /// The status of the last frame (solved, held, late, failed).
  PredictiveSolve lastFrameStatus() const { return frame_status_; }
  const PredictiveStats& stats() const { return stats_; }
  void resetStats() { stats_ = PredictiveStats{}; }
  const PredictiveSettings& settings() const { return s_; }
  /// Which classes are active (settings and arm model together); c a PredictiveConstraint
  /// (0 .. kPredictiveConstraints - 1), IndexError (core/error.hpp) otherwise.
  ConstraintMode mode(int c) const;

  /// The prediction of the last solved plan from the state it was solved from: normalised points
  /// after tau (s), the joint angles (branch followed from that state; false if unreachable).
  Points4 predictedPoints(double tau) const;
  bool predictedJoints(double tau, JointVector& q) const;

  /// Evaluation of the optimisation at variables x (size variables()), for tests: the objective
  /// and its gradient, the aggregated constraints and their Jacobian (row-major), from the state
  /// of the last solve() (or prepare()). Each returns false where the prediction is undefined.
  void prepare(const PredictiveState& state);
  int variables() const;
  int constraints() const;
  bool objective(const double* x, double& f, double* grad);
  bool constraintValues(const double* x, double* g);
  bool constraintJacobian(const double* x, double* J);

  class Problem;  // the optimisation (predictive.cpp)
  class Worker;   // the background solver

 private:
  PredictiveSolveReport solveInto(const PredictiveState& st, double t0, const Points4& s_star,
                                  const PredictivePlan& warm, PredictivePlan& out);
  void adopt(const PredictiveSolveReport& r, const PredictivePlan& p);
  PredictiveSettings s_;
  std::unique_ptr<Problem> problem_;
  std::unique_ptr<Worker> worker_;
  StandardPointDepth standard_depth_;
  PointDepth* depth_;
  Points4 s_star_ = Points4::Zero();
  bool has_desired_ = false;
  Eigen::VectorXd Z_;
  PredictivePlan plan_;
  PredictiveState state_;   ///< the last solve's start state
  PredictiveSolveReport report_;
  PredictiveSolve frame_status_ = PredictiveSolve::None;
  PredictiveStats stats_;
  long frames_since_solve_ = 0;
  long unsolved_run_ = 0;
  double error_norm_ = kNaN;
  Twist last_command_ = Twist::Zero();
  double (*clock_)() = nullptr;
  bool needs_arm_ = false;
};

}  // namespace vservo
