// vservo/experiments/run_result.hpp - what a scenario run takes (RunControl) and returns
// (RunResult): a typed summary and the trajectory table.
//
// The summary's fields are what summary.json holds (io/results.hpp writes it; docs/cli.md lists
// the keys): SI units unless the field's name says otherwise (_deg, _mm, _px). The kind-specific
// parts are optional members, set for the kinds they belong to. Nothing here is JSON: sweeps and
// tests read the fields.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "vservo/core/image.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"
#include "vservo/experiments/trajectory_log.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

/// Receives the camera images of a run (vision: images), e.g. to save them as PNG.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// `image`: the grey image the extractor saw; `overlay`: a colour (BGR) copy with the extracted
  /// features drawn. index -1 is the image taken at the desired pose (teach by showing). Called
  /// outside the control step.
  virtual void frame(long index, double time_s, const Image& image, const Image& overlay) = 0;
};

/// Lets a caller stop a run from another thread or a signal handler, and receive its frames.
struct RunControl {
  const std::atomic<bool>* interrupt = nullptr;
  FrameSink* frames = nullptr;
  bool interrupted() const { return interrupt && interrupt->load(std::memory_order_relaxed); }
};

constexpr double kNoValue = kNaN;

/// Classic IBVS of the free camera (kind ibvs).
struct IbvsRunDetails {
  double dt_s = 0.0;
  long points = 0;
  double final_feature_error_px_max = kNoValue;
  std::string controller = "ibvs";  ///< controller.type: "ibvs", "pbvs" or "2.5d"
  double law_error = kNoValue;      ///< |e| of the law's own error at its last update (PBVS: m and rad)
};

/// Largest |error| per axis over the last tail_s seconds (the paper's Table II).
struct I4rTail {
  double start_s = 0.0, end_s = 0.0;
  double tx_mm = 0.0, ty_mm = 0.0, tz_mm = 0.0, theta_deg = 0.0;
};

/// The I4R's leg-edge IBVS (kind i4r).
struct I4rRunDetails {
  double camera_rate_hz = 0.0;
  double joint_rate_hz = 0.0;
  std::string error_frame;  ///< "pixel" or "camera"
  int rods_per_leg = 2;
  double edge_noise_max_deg = 0.0;
  bool images = false;
  double max_extraction_error_deg = kNoValue;  ///< images only
  long edge_reinitialisations = 0;             ///< images only
  double first_converged_s = kNoValue;         ///< NaN: never
  Vector3d final_position_error_mm = Vector3d::Zero();
  I4rTail tail;
  double max_u_reconstruction_error_deg = 0.0;
  double max_B_reconstruction_error_mm = 0.0;
};

/// The hexapod (kind hexapod): the leg-observation laws or the joint-space baseline.
struct HexapodRunDetails {
  double camera_rate_hz = 0.0;
  double joint_rate_hz = 0.0;
  std::string controller;  ///< "leg_direction", "edge_normal" or "joint_space"
  std::array<bool, 6> legs{true, true, true, true, true, true};  ///< legs whose error is used
  int edges_per_leg = 2;
  double edge_noise_max_deg = 0.0;
  double first_converged_s = kNoValue;  ///< NaN: never
  Vector3d final_position_error_mm = Vector3d::Zero();  ///< platform origin, base frame
  I4rTail tail;  ///< largest |error| per axis over the tail (theta_deg: the rotation angle)
  /// The hidden robot's measure: sigma_min and condition of the stacked matrix N over the run's
  /// law evaluations (NaN for joint_space).
  double min_sigma = kNoValue, final_sigma = kNoValue, max_condition = kNoValue;
  double max_u_reconstruction_error_deg = 0.0;  ///< rebuilt vs true leg directions
  /// The leg lengths the actuators report against those of the pose rebuilt from the observed
  /// lines with the controller's model (largest |difference| at the end, mm): a converged image
  /// error with a large value here is a wrong assembly mode of the hidden robot or a model error.
  double final_leg_length_consistency_mm = kNoValue;
  /// Largest |q_i - q_i*| at the end (mm), q* the leg lengths the actuators reported when the goal
  /// image was taken (teach by showing). Above wrong_pose_tolerance_mm (1 mm) at a converged image
  /// error: wrong_pose_detected, the platform rests in another assembly mode of the hidden robot
  /// (or the observed legs leave some motion unseen).
  double final_leg_length_error_mm = kNoValue;
  bool wrong_pose_detected = false;
  static constexpr double wrong_pose_tolerance_mm = 1.0;
  Vector6d q_start_m = Vector6d::Zero(), q_final_m = Vector6d::Zero(), q_goal_m = Vector6d::Zero();  ///< leg lengths
  long base_calibration_poses = 0;  ///< controller.calibrate_base_poses
  /// Largest |calibrated - true| base joint (camera frame, mm) and the largest rms distance of a
  /// leg's lines from its calibrated point (mm); NaN without calibration.
  double base_calibration_max_error_mm = kNoValue, base_calibration_rms_mm = kNoValue;
  bool images = false;
  double max_extraction_error_deg = kNoValue;  ///< images: tracked vs true edge normals, over the run
  long edge_reinitialisations = 0;             ///< images
  double speed_limited_fraction = 0.0;
};

/// The joint-limit margins of an arm run (degrees).
struct ArmJointMargins {
  JointVector min_over_run_deg;
  double min_deg = 0.0;
  int min_joint = 1;  ///< 1-based
  JointVector initial_deg, final_deg;
  std::optional<JointVector> desired_deg;
};

/// The camera's motion over an arm run (base frame, metres).
struct ArmCameraStats {
  double max_distance_from_start_m = 0.0;
  double path_length_m = 0.0;
  double final_distance_from_start_m = 0.0;
  double initial_mean_depth_m = kNoValue;
  double max_mean_depth_m = 0.0;
  double max_retreat_m = 0.0;
  double min_depth_m = kNoValue;
  double max_depth_m = 0.0;
  double min_workspace_margin = 0.0;
  Vector3d final_position_b_m = Vector3d::Zero();
};

/// What both arm kinds report (arm_ibvs and planning).
struct ArmRunDetails {
  double dt_s = 0.0;
  double joint_rate_hz = 0.0;
  double camera_fps = 0.0;
  std::string speed_limit;  ///< "scale" or "stop"
  double pixel_noise_px = 0.0;
  std::array<double, 4> intrinsics_error_px{};  ///< fx, fy, u0, v0
  double final_feature_error_px_max = kNoValue;
  Vector4d final_pixel_error_px = Vector4d::Zero();
  Eigen::Matrix<double, 2, 4> initial_pixels, desired_pixels, final_pixels;
  bool final_in_view = false;
  /// Set when the scenario gave pixels: those pixels and the PnP residual of the pose used.
  std::optional<Eigen::Matrix<double, 2, 4>> scenario_initial_pixels, scenario_desired_pixels;
  double scenario_initial_pnp_rms_px = 0.0, scenario_desired_pnp_rms_px = 0.0;
  JointVector q_initial_deg, q_final_deg;
  IkStatus desired_ik_status = IkStatus::Ok;
  std::optional<JointVector> q_desired_deg;
  ArmJointMargins joint_margins;
  ArmCameraStats camera;
  double time_out_of_view_s = 0.0;
  double first_out_of_view_s = kNoValue;  ///< NaN: never
  double speed_limited_fraction = 0.0;
  double max_arm_condition = 0.0;
  bool images = false;
  double max_corner_extraction_error_px = 0.0;  ///< images only
  long frames_with_a_lost_corner = 0;           ///< images only
  long tracker_initialisations = 0;             ///< images, planning only
  double final_twist_norm = kNoValue;           ///< arm_ibvs: the last commanded twist's norm
  /// Smallest distance of a measured point to the image border over the frames (px; negative:
  /// outside). summary.json writes it for predictive runs only (the other kinds' records predate
  /// it); sweeps report it for every arm run.
  double min_image_margin_px = kNoValue;
};

/// Stage 1 of the planned method (and of the predictive controller with estimated depths).
struct DepthEstimateReport {
  double baseline_m = 0.0;
  double duration_s = 0.0;
  int frames = 1;
  Vector4d Z_true_m = Vector4d::Zero();
  bool attempted = false;  ///< false when the run stopped before the estimate
  bool ok = false;
  Vector4d Z_estimated_m = Vector4d::Zero();
  double mean_Z_m = 0.0;
  double max_abs_error_m = 0.0;
  /// The target's points where the controller believes they are (base frame, m): the estimated
  /// depths back-projected from the camera pose the robot reports (its model's forward
  /// kinematics and hand-eye transform), never the plant's true pose. NaN until estimated. Not in
  /// summary.json.
  Eigen::Matrix<double, 3, 4> bP_estimated_m = Eigen::Matrix<double, 3, 4>::Constant(kNaN);
};

struct PlanStageReport {
  std::string name;
  std::string solver_status;
  bool solver_converged = false;
  int iterations = 0;
  double objective = 0.0;
  double wall_time_s = 0.0;
  int objective_evaluations = 0;
  int trajectory_evaluations = 0;
  Vector6d v_m = Vector6d::Zero();
  Vector6d initial_guess = Vector6d::Zero();
  Vector6d predicted_feature_error = Vector6d::Zero();
  Vector4d predicted_pixel_error_px = Vector4d::Zero();
  double min_constraint_margin = 0.0;
  std::string tightest_constraint;
  std::optional<double> start_s, t_f_s;  ///< when the stage is played (simulated time)
};

/// Stage 2.
struct PlanningReport {
  std::string status;  ///< PlanStatus as text
  std::string message;
  double wall_time_s = 0.0;
  double duration_s = 0.0;
  Vector4d predicted_final_pixel_error_px = Vector4d::Zero();
  double predicted_max_pixel_error_px = 0.0;
  double min_constraint_margin = 0.0;
  std::vector<std::string> constraints;
  std::vector<PlanStageReport> stages;
};

/// Stage 3.
struct ExecutionReport {
  Vector4d final_pixel_error_px = Vector4d::Zero();
  double final_max_pixel_error_px = 0.0;
  bool final_in_view = false;
  /// Where the robot reports the camera at the end of the motion against where the plan put it,
  /// both in the controller's model (m): how well the motion followed the plan.
  double final_position_error_m = 0.0;
  double time_out_of_view_s = 0.0;
};

/// Stage 4.
struct AibvsReport {
  long frames = 0;
  double time_s = 0.0;
  double kp = 0.0, kv = 0.0;
  std::string depth;  ///< "true" or "estimated"
};

struct PlanningRunDetails {
  DepthEstimateReport depth_estimate;
  std::optional<PlanningReport> planning;   ///< unset when the run stopped before stage 2
  std::optional<ExecutionReport> execution;  ///< unset when the run stopped before stage 3
  AibvsReport aibvs;
  /// depth_estimate_start_s, depth_estimate_end_s, execution_start_s, execution_end_s,
  /// aibvs_start_s, end_s (simulated time).
  double depth_estimate_start_s = 0.0, depth_estimate_end_s = 0.0, execution_start_s = 0.0,
         execution_end_s = 0.0, aibvs_start_s = 0.0, end_s = 0.0;
  double total_task_time_s = 0.0;
};

/// The visual predictive controller's run (controller.type: predictive).
struct PredictiveRunDetails {
  std::string depth;  ///< "true" or "estimated"
  std::optional<DepthEstimateReport> depth_estimate;
  double control_start_s = 0.0;  ///< when the receding-horizon stage started (simulated time)
  double horizon_s = 0.0;
  int samples = 0, blocks = 0, solve_every = 1;
  std::string solve_mode;
  std::array<std::string, 4> modes;  ///< visibility, joint_limits, joint_speeds, workspace
  long frames = 0, solves = 0, solved = 0, held = 0, late = 0, failed = 0;
  long exhausted_cycles = 0, max_consecutive_unsolved = 0;
  double iterations_mean = 0.0;
  int iterations_max = 0;
  double solve_time_mean_s = 0.0, solve_time_p50_s = kNoValue, solve_time_p99_s = kNoValue, solve_time_max_s = 0.0;
  std::array<double, 4> max_slack{};
  std::array<long, 4> solves_with_slack{};
};

/// summary.json, typed.
struct RunSummary {
  std::string scenario;  ///< the scenario's name
  std::string kind;      ///< "ibvs", "i4r", "hexapod", "arm_ibvs", "planning"
  RunStatus status = RunStatus::Failed;
  StepStatus last_step = StepStatus::Ok;
  std::string message;   ///< why the run ended, when more than the status says (planning stages)
  long iterations = 0;   ///< control-law evaluations with measurements (frames; planning: stage-4 frames)
  double sim_time_s = 0.0;
  std::uint64_t seed = 0;
  double max_condition = 0.0;   ///< of the interaction matrix over the run
  double initial_feature_error = kNoValue;
  double final_feature_error = kNoValue;
  double final_position_error_m = kNoValue;
  double final_rotation_error_deg = kNoValue;
  std::optional<IbvsRunDetails> ibvs;
  std::optional<I4rRunDetails> i4r;
  std::optional<HexapodRunDetails> hexapod;
  std::optional<ArmRunDetails> arm;           ///< arm_ibvs and planning
  std::optional<PlanningRunDetails> planning;  ///< planning
  std::optional<PredictiveRunDetails> predictive;  ///< arm_ibvs with controller.type predictive
  bool converged() const { return status == RunStatus::Converged; }
};

/// One line saying what happened in a run, for people (the command line prints it): the status,
/// when it was reached and after how many frames, the final error, and the kind's essentials
/// (planning: the stages and their durations; i4r with run_full_time: the time of convergence,
/// not the end of the run). E.g. "converged at t = 12.38 s (1238 frames), |e| = 9.96e-07".
std::string describeRun(const RunSummary& summary);

/// For a run that went on to max_time_s after converging (stop.run_full_time): "converged at
/// t = 4.86 s and held to the end (15 s)"; "" for every other run.
std::string describeFullTimeRun(const StopRule& stop, const LoopResult& result);

/// What a run produces: summary.json's content and trajectory.csv's table.
struct RunResult {
  RunSummary summary;
  TrajectoryLog trajectory;
};

}  // namespace vservo
