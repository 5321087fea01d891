// vservo/experiments/arm.hpp - the eye-in-hand arm experiments of Keshmiri & Xie on the servo
// loop: classic point IBVS on the arm (the baseline, scenario kind arm_ibvs) and the
// trajectory-planned method (scenario kind planning).
//
// Frames: b robot base, e flange, c camera (bMc = bMe eMc), o target (bMo fixed), cd the camera
// at the desired pose (cdMo). Units: SI (m, rad, s); pixels where named _px.
//
// The parts (loop/servo_loop.hpp): the robot is an EyeInHandArm (simulation/arm_sim.hpp: joint
// rate 1 kHz, camera twists mapped through eJe^+, speed and position limits, the workspace of
// eq 18 checked at every joint step). The camera takes frames at camera_fps: a PointCamera
// (simulation/point_camera.hpp: the exact projection, plus Gaussian pixel noise of pixel_noise_px,
// fresh at every frame, seeded by `seed`) or, with vision: images, a RenderedTargetCamera whose
// images the CornerExtractor tracks (vision/corner_extractor.hpp). The controller turns pixels
// into normalised coordinates with its own intrinsics, modelCamera() = camera + intrinsics_error
// (the true camera when the error is zero); the desired pixels, the depth estimate and the
// planner's predictions use the same model. The simulated arm, the rendering and every reported
// error use the true camera.
//
// Classic IBVS on the arm (runArmIbvs): at each frame cV = -lambda L^+ (s - s*)
// (PointIbvsController), saturated if asked, held until the next frame. The run stops with
//   converged        every point within stop.pixel_error_px of its desired pixel (at a frame,
//                    before the law)
//   feature_lost     a point left the image or went behind the camera (at a frame)
//   joint_limit      the next joint step would leave the joint range (the step is refused)
//   workspace_limit  the camera left the workspace of eq 18 (checked at every joint step)
//   diverged         a point is farther than stop.max_depth_m
//   failed           a singular arm Jacobian or interaction matrix, a NaN
//   max_iterations   stop.max_time_s of simulated time passed
// Rows of trajectory.csv are written at every camera frame and at the final joint step.
//
// The planned method (runPlanningArm), in four stages on the same loop, each one run() with its
// own controller:
//   1 depth estimate  the camera moves by b along its own x axis (LateralMotion, a half-sine speed
//                     profile over depth.duration_s); Z_i = b / (x_i,before - x_i,after)
//                     (planning/depth_estimation.hpp) from the frames before and after (or the
//                     means of depth_frames frames at rest, HoldStill, before and after).
//   2 planning        from the image after stage 1 and the estimated depths, the planner
//                     (planning/planner.hpp, IPOPT) plans the rotation then the translation (or one
//                     coupled stage), subject to the joint limits through the IK
//                     (ArmJointLimitConstraint, started at the current configuration) and the
//                     workspace (WorkspaceConstraint). No simulated time passes; the solver's wall
//                     time is reported.
//   3 execution       the plan is played open loop (PlanPlayer, the twist at the middle of each
//                     joint period); frames keep being taken and logged (in_view = 0 when a point
//                     is outside the image) but do not stop the run. At the end, the tracker
//                     restarts at the pixels the plan predicted and one frame checks the image.
//   4 AIBVS           acceleration-command IBVS (AibvsController) at the camera rate, the
//                     acceleration held between frames, with depths either estimated (the stage-1
//                     points moved with the arm's forward kinematics, DepthSource::BasePoints) or
//                     true (Measured), until every point is within stop.pixel_error_px or a stop
//                     rule fires.
// Ends of the run: converged (at the end of stage 3 already, or in stage 4), feature_lost
// (stages 1, 4; or the image at the end of stage 3 has a point outside), joint_limit,
// workspace_limit (any stage), failed (the planner returned infeasible or solver_failed, the depth
// estimate failed, or a singular matrix), diverged, max_iterations (stop.max_time_s of simulated
// time, or aibvs.max_time_s in stage 4).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "vservo/control/aibvs.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/experiments/run_result.hpp"
#include "vservo/experiments/vision_mode.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/planning/predictive.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/robots/workspace.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/simulation/mujoco_arm.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

/// Where a setup given as pixels came from (reported in summary.json): the pixels of the
/// scenario file and the RMS residual of the PnP pose that replaced them.
struct ArmSetupProvenance {
  bool initial_from_pixels = false;
  Points4 initial_pixels = Points4::Zero();
  double initial_pnp_rms_px = 0.0;
  bool desired_from_pixels = false;
  Points4 desired_pixels = Points4::Zero();
  double desired_pnp_rms_px = 0.0;
};

/// Error of the controller's intrinsics: its camera is the true one plus these offsets (px).
struct ArmIntrinsicsError {
  double fx = 0.0, fy = 0.0, u0 = 0.0, v0 = 0.0;
  bool isZero() const { return fx == 0.0 && fy == 0.0 && u0 == 0.0 && v0 == 0.0; }
};

/// Which simulator moves the arm: the kinematic plant (simulation/arm_sim.hpp, the default) or the
/// MuJoCo physics plant (simulation/mujoco_arm.hpp: masses, gravity, velocity servos).
enum class ArmPlantKind { Kinematic, Mujoco };

constexpr std::string_view toString(ArmPlantKind k) {
  switch (k) {
    case ArmPlantKind::Kinematic: return "kinematic";
    case ArmPlantKind::Mujoco: return "mujoco";
  }
  return "kinematic";
}

/// The eye-in-hand setup shared by the arm experiments. Immutable description.
struct ArmSetup {
  SerialArmParameters arm = densoVs6556gParameters();
  Pose eMc = Pose::Identity();     ///< hand-eye transform
  CameraIntrinsics camera;
  PlanarSquareTarget target;       ///< side and bMo
  JointVector q0;                  ///< initial configuration (inside the joint limits)
  Pose cdMo = Pose::Identity();    ///< desired target pose in the camera frame
  WorkspaceBounds workspace;       ///< eq 18
  ArmSimSettings sim;
  ArmPlantKind plant = ArmPlantKind::Kinematic;
  MujocoArmSettings mujoco;        ///< plant: mujoco
  ArmSetupProvenance provenance;
  /// vision: images renders the target at every camera frame (a light face with dark corner
  /// marks) and extracts its corners (Harris, edge-intersection refinement, frame-to-frame
  /// tracking); the desired pixels are extracted from a rendered image at the desired pose.
  /// Geometric: the exact projection.
  VisionMode vision = VisionMode::Geometric;
  RenderSettings render;            ///< images mode; resolution is the camera's
  CornerTrackerSettings corners;    ///< images mode
  /// Geometric mode: standard deviation of the Gaussian noise on each measured pixel coordinate
  /// (px, >= 0; 0: exact measurements).
  double pixel_noise_px = 0.0;
  std::uint64_t seed = 0;           ///< seeds the pixel noise (and the rendering's, render.seed)
  ArmIntrinsicsError intrinsics_error;  ///< the controller's intrinsics are camera + this
  /// Hand-eye calibration error: the controller's model of the hand-eye transform is
  /// eMc_model = eMc * hand_eye_error (eMc stays where the camera really is). The plant maps the
  /// commanded camera twists to joints with eMc_model (eJe^+ eVc_model) and reports the camera
  /// pose and twist of its model; the camera sees from the true eMc. Identity: no error (the
  /// plants then run exactly as without this field).
  Pose hand_eye_error = Pose::Identity();

  /// Empty when valid, otherwise "field: reason": a bad arm, camera or target; q0 outside the
  /// limits; a point outside the initial or desired image; the initial camera outside the
  /// workspace.
  std::string validate() const;
  /// Camera pose at q0, and the desired camera pose bMcd = bMo cdMo^-1.
  Pose bMc0() const;
  Pose bMcd() const;
  /// The desired pixels (projection at cdMo).
  Points4 desiredPixels() const;
  /// The controller's camera: the true intrinsics plus intrinsics_error (same image size).
  CameraIntrinsics modelCamera() const;
  /// True when hand_eye_error is not the identity.
  bool hasHandEyeError() const;
  /// The controller's hand-eye transform: eMc * hand_eye_error (eMc itself without an error).
  Pose modelHandEye() const;
};

/// The plant of a setup, at q0, with the workspace set. Throws InvalidArgument (the MuJoCo plant
/// without MuJoCo, bad plant settings).
std::unique_ptr<ArmPlant> makeArmPlant(const ArmSetup& setup);

/// The arm kinds' stop rule: pixel_error_px 1, max_time_s 60, max_depth_m 100.
StopRule defaultArmStopRule();

/// The closed-loop law of an arm_ibvs run (scenario field controller.type).
/// Pbvs and TwoHalfD (docs/tasks.md "Scenario fields") see what a real system would: the
/// camera pose the arm reports (its model: fk(q) eMc_model), the known target pose bMo, the
/// model camera's normalisation of the measured pixels.
enum class ArmControllerType { Ibvs, Predictive, Pbvs, TwoHalfD };

constexpr std::string_view toString(ArmControllerType t) {
  switch (t) {
    case ArmControllerType::Ibvs: return "ibvs";
    case ArmControllerType::Predictive: return "predictive";
    case ArmControllerType::Pbvs: return "pbvs";
    case ArmControllerType::TwoHalfD: return "2.5d";
  }
  return "ibvs";
}

/// The planned method's stage 1 (a lateral motion of the camera), also used by the predictive
/// controller with estimated depths.
struct ArmDepthEstimateSettings {
  double baseline_m = 0.05;  ///< b, along the camera x axis (sign allowed, != 0)
  double duration_s = 1.0;
  int frames = 1;            ///< frames averaged at rest before and after (1: one image each)
};

struct ArmIbvsTask {
  std::string name;
  ArmSetup setup;
  ArmControllerType type = ArmControllerType::Ibvs;
  PointIbvsSettings controller;  ///< ibvs: lambda, interaction matrix choice, inverse
  /// ibvs: Measured (the simulated true depth), Desired or Constant. predictive: Measured, or
  /// BasePoints (the points of a stage-1 depth estimate moved with the robot's camera pose).
  DepthSource depth = DepthSource::Measured;
  double constant_depth_m = 0.4;
  VelocityLimits saturation;     ///< ibvs, pbvs, 2.5d: camera twist saturation after the law (0 = off)
  PbvsSettings pbvs;             ///< pbvs: error, gain, interaction, inverse
  TwoHalfDSettings two_half_d;   ///< 2.5d: gain, interaction, inverse
  TwoHalfDSource two_half_d_source = TwoHalfDSource::Homography;  ///< 2.5d
  int reference_point = 0;       ///< 2.5d: the reference corner, 0-based
  /// The continuous variant of the gain (controller.mu; control/gain.hpp): ibvs, pbvs, 2.5d.
  SmoothStart smooth_start;
  /// predictive (planning/predictive.hpp); its camera is overwritten with the model camera.
  PredictiveSettings predictive;
  ArmDepthEstimateSettings depth_estimate;  ///< predictive with depth BasePoints
  StopRule stop = defaultArmStopRule();
  std::string validate() const;
};

/// Runs classic IBVS on the arm to its stop rule (or, with type Predictive, runArmPredictive).
/// Throws InvalidArgument if the task does not validate; every in-loop fault ends the run with a
/// status.
RunResult runArmIbvs(const ArmIbvsTask& task, const RunControl& control = {});

/// The visual predictive controller on the arm (controller.type: predictive of an arm_ibvs
/// scenario). With depth BasePoints, first the depth estimate of the planned method's stage 1
/// (stage 1 rows), then the receding-horizon controller (stage 5 rows) with the estimated points
/// moved by the robot's camera pose; with Measured, the controller from the start with the
/// simulated true depths. The controller's model: the model camera, eMc_model, the arm's joint
/// and speed limits and the workspace. Same stop rule and statuses as classic IBVS; the summary
/// adds `controller: predictive` and a `predictive` block (solve statistics, slack per soft
/// class, the smallest image margin). Throws InvalidArgument if the task does not validate.
RunResult runArmPredictive(const ArmIbvsTask& task, const RunControl& control = {});

struct PlanningArmTask {
  std::string name;
  ArmSetup setup;
  double depth_baseline_m = 0.05;   ///< b, metres along the camera x axis (sign allowed, != 0)
  double depth_duration_s = 1.0;    ///< duration of the stage-1 motion
  /// Frames averaged, arm at rest, for the images before and after the stage-1 motion (>= 1;
  /// 1: one image each, the paper's). The planner starts from the averaged image after it.
  int depth_frames = 1;
  PlannerSettings planner;          ///< planner.camera is overwritten with the model camera
  PlanMode mode = PlanMode::Decoupled;
  bool joint_limit_constraint = true;
  bool workspace_constraint = true;
  double joint_margin_rad = 0.0;    ///< planner joint bounds shrunk by this on both sides
  AibvsSettings aibvs;
  /// BasePoints: the stage-1 points moved with the arm's own forward kinematics (no oracle);
  /// Measured: the simulated true depths.
  DepthSource aibvs_depth = DepthSource::BasePoints;
  double aibvs_max_time_s = 30.0;   ///< stage-4 budget (simulated seconds)
  StopRule stop = defaultArmStopRule();
  std::string validate() const;
};

/// Runs the four stages. Throws InvalidArgument if the task does not validate; every outcome
/// of the method (an infeasible plan included) is a status in the result.
RunResult runPlanningArm(const PlanningArmTask& task, const RunControl& control = {});

}  // namespace vservo
