// vservo/simulation/arm_tasks.hpp - the eye-in-hand arm experiments of Keshmiri & Xie: classic
// point IBVS on the arm (the baseline, scenario kind arm_ibvs) and the trajectory-planned method
// (scenario kind planning, see planning_task.hpp).
//
// Frames: b robot base, e flange, c camera (bMc = bMe eMc), o target (bMo fixed), cd the camera
// at the desired pose (cdMo). Units: SI (m, rad, s); pixels where named _px.
//
// Classic IBVS on the arm (runArmIbvs): the camera takes a frame at camera_fps; at each frame the
// four points are measured, cV = -lambda L^+ (s - s*) (control/ibvs.hpp, PointIbvs) is computed,
// saturated if asked, and held until the next frame while the joint loop runs at joint_rate_hz
// (EyeInHandArm::stepVelocity: q_dot = eJe^+ eVc cV, joint speeds scaled uniformly).
// The run stops with
//   converged        every point within stop.pixel_tolerance_px of its desired pixel (at a frame)
//   feature_lost     a point left the image or went behind the camera (at a frame)
//   joint_limit      the next joint step would leave the joint range (the step is refused)
//   workspace_limit  the camera left the workspace of eq 18 (checked at every joint step)
//   diverged         a point is farther than stop.max_depth_m
//   failed           a singular arm Jacobian or interaction matrix
//   max_iterations   stop.max_time_s of simulated time passed
// Rows of trajectory.csv are written at every camera frame and at the final joint step.
//
// Measurement and model (ArmSetup): with vision: geometric the measured pixels are the exact
// projection plus, when pixel_noise_px > 0, Gaussian noise of that standard deviation on each
// coordinate, fresh at every frame (seeded by `seed`); with vision: images they are the corner
// tracker's. The controller turns pixels into normalised coordinates with its own intrinsics,
// modelCamera() = camera + intrinsics_error (the true camera when the error is zero); the desired
// pixels, the depth estimate and the planner's predictions use the same model. The simulated arm,
// the rendering and every reported error use the true camera.
#pragma once

#include <cstdint>
#include <string>

#include "vservo/control/ibvs.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/robots/arm_constraints.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/simulation/point_ibvs_sim.hpp"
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
  ArmSetupProvenance provenance;
  /// vision: images renders the target at every camera frame (vision/corner_tracker.hpp: a
  /// light face with dark corner marks) and extracts its corners (Harris, edge-intersection
  /// refinement, frame-to-frame tracking); the desired pixels are extracted from a rendered
  /// image at the desired pose. Geometric: the exact projection.
  VisionMode vision = VisionMode::Geometric;
  RenderSettings render;            ///< images mode; resolution is the camera's
  CornerTrackerSettings corners;    ///< images mode
  /// Geometric mode: standard deviation of the Gaussian noise on each measured pixel coordinate
  /// (px, >= 0; 0: exact measurements).
  double pixel_noise_px = 0.0;
  std::uint64_t seed = 0;           ///< seeds the pixel noise (and the rendering's, render.seed)
  ArmIntrinsicsError intrinsics_error;  ///< the controller's intrinsics are camera + this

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
};

/// When an arm run ends.
struct ArmStopRule {
  double pixel_tolerance_px = 1.0;  ///< converged when every point is within this (px)
  double max_time_s = 60.0;         ///< max_iterations after this simulated time (s)
  double max_depth_m = 100.0;       ///< diverged when a point is farther than this (m)
  std::string validate() const;
};

struct ArmIbvsTask {
  std::string name;
  ArmSetup setup;
  PointIbvsSettings controller;  ///< lambda, interaction matrix choice, inverse
  DepthSource depth = DepthSource::True;
  double constant_depth_m = 0.4;
  VelocityLimits saturation;     ///< camera twist saturation after the control law (0 = off)
  ArmStopRule stop;
  std::string validate() const;
};

/// Runs classic IBVS on the arm to its stop rule. Throws InvalidArgument if the task does not
/// validate; every in-loop fault ends the run with a status.
RunResult runArmIbvs(const ArmIbvsTask& task, const RunControl& control = {});

}  // namespace vservo
