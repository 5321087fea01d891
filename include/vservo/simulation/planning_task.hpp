// vservo/simulation/planning_task.hpp - the whole trajectory-planned IBVS method of Keshmiri &
// Xie on the simulated eye-in-hand arm (scenario kind planning), in four stages:
//   1 depth estimate  the camera moves by b along its own x axis (half-sine speed profile over
//                     depth.duration_s, played at the joint rate); Z_i = b / (x_i,before - x_i,after)
//                     (planning/depth_estimation.hpp) from the frames before and after.
//   2 planning        from the image after stage 1 and the estimated depths, the planner
//                     (planning/planner.hpp, IPOPT) plans the rotation then the translation
//                     (or one coupled stage), subject to the arm's joint limits through the IK
//                     (ArmJointLimitConstraint, started at the current configuration) and the
//                     workspace of eq 18 (WorkspaceConstraint). No simulated time passes; the
//                     solver's wall time is reported.
//   3 execution       the planned twist cV(t) (camera frame) is played open loop at the joint
//                     rate (EyeInHandArm::stepVelocity, twist taken at the middle of each joint
//                     period); the camera keeps taking frames at camera_fps, which are logged
//                     with in_view = 0 when a point is outside the image, but the run does not
//                     stop for that (the paper ignores the field of view during execution).
//   4 AIBVS           from the first frame after execution, acceleration-command IBVS
//                     (control/aibvs.hpp) at the camera rate, the camera acceleration held
//                     between frames (EyeInHandArm::stepAcceleration), with depths either
//                     estimated (the stage-1 points moved by the arm's own forward kinematics)
//                     or true, until every point is within stop.pixel_error_px of its desired
//                     pixel or a stop rule fires.
// Convergence is also checked at every frame of stages 3 and 4: a run whose executed plan
// already brings every point within the tolerance ends converged without stage 4.
// Ends of the run: converged, feature_lost (stages 1, 4; or the image at the end of stage 3 has
// a point outside), joint_limit, workspace_limit (any stage), failed (the planner returned
// infeasible or solver_failed, the depth estimate failed, or a singular matrix), diverged,
// max_iterations (stop.max_time_s of simulated time, or aibvs.max_time_s in stage 4).
//
// Frames and units: as arm_tasks.hpp (b base, e flange, c camera, o target); SI units.
#pragma once

#include <string>

#include "vservo/control/aibvs.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/simulation/arm_tasks.hpp"

namespace vservo {

enum class AibvsDepth {
  Estimated,  ///< the stage-1 points, moved with the arm's forward kinematics (no oracle)
  True,       ///< the simulated true depths
};

struct PlanningArmTask {
  std::string name;
  ArmSetup setup;
  double depth_baseline_m = 0.05;   ///< b, metres along the camera x axis (sign allowed, != 0)
  double depth_duration_s = 1.0;    ///< duration of the stage-1 motion
  /// Frames averaged, arm at rest, for the images before and after the stage-1 motion (>= 1;
  /// 1: one image each, the paper's). The planner starts from the averaged image after it.
  int depth_frames = 1;
  PlannerSettings planner;          ///< planner.camera is overwritten with setup.camera
  PlanMode mode = PlanMode::Decoupled;
  bool joint_limit_constraint = true;
  bool workspace_constraint = true;
  double joint_margin_rad = 0.0;    ///< planner joint bounds shrunk by this on both sides
  AibvsSettings aibvs;
  AibvsDepth aibvs_depth = AibvsDepth::Estimated;
  double aibvs_max_time_s = 30.0;   ///< stage-4 budget (simulated seconds)
  ArmStopRule stop;
  std::string validate() const;
};

/// Runs the four stages. Throws InvalidArgument if the task does not validate; every outcome
/// of the method (an infeasible plan included) is a status in the result.
RunResult runPlanningArm(const PlanningArmTask& task, const RunControl& control = {});

}  // namespace vservo
