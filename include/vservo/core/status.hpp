// vservo/core/status.hpp - how a run ends and how a single control step went.
//
// Numerical code never throws inside the loop: a step returns a StepStatus and the caller sends a
// safe command (zero velocity) whenever it is not Ok.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace vservo {

/// Final state of a servoing run, as written to summary.json ("status").
enum class RunStatus {
  Converged,       ///< the stop rule's error tolerance was met
  MaxIterations,   ///< the iteration budget ran out before convergence
  Diverged,        ///< the error or the camera depth grew past the divergence bound
  FeatureLost,     ///< a feature left the image or went behind the camera
  JointLimit,      ///< a joint position or speed limit was reached
  WorkspaceLimit,  ///< the end effector / camera left the allowed workspace
  Failed,          ///< a numerical failure (singular matrix, NaN, kinematics failure)
  Interrupted,     ///< stopped by a signal (SIGINT / SIGTERM) or the caller's interrupt flag
  StaleImage,      ///< wall clock: the newest image was older than the loop's max_image_age_s
  DeadlineMissed,  ///< wall clock: cycles finished after their deadline (more than allowed)
  RobotSilent,     ///< the robot stopped answering (no state or no acknowledgement in time)
};

/// Outcome of one control-law evaluation.
enum class StepStatus {
  Ok,
  FeatureLost,    ///< a feature is missing, outside the image, or behind the camera
  Singular,       ///< the interaction matrix is rank deficient or too ill-conditioned
  NotFinite,      ///< a NaN or Inf reached the control law (input or output)
  JointLimit,     ///< a joint position limit would be violated
  JointSpeedLimit,   ///< a joint speed limit would be exceeded (SpeedLimitAction::Stop)
  KinematicsFailed,  ///< inverse / forward kinematics failed
  WorkspaceLimit,    ///< the camera / end effector would leave the allowed workspace
  StaleImage,        ///< the image the command would be based on is too old (wall clock)
  DeadlineMissed,    ///< the cycle finished after its deadline (wall clock)
  RobotSilent,       ///< the robot did not answer (no state, no acknowledgement)
  InvalidInput,      ///< an input of the wrong size: a programming error of the caller
};

constexpr std::string_view toString(RunStatus s) {
  switch (s) {
    case RunStatus::Converged: return "converged";
    case RunStatus::MaxIterations: return "max_iterations";
    case RunStatus::Diverged: return "diverged";
    case RunStatus::FeatureLost: return "feature_lost";
    case RunStatus::JointLimit: return "joint_limit";
    case RunStatus::WorkspaceLimit: return "workspace_limit";
    case RunStatus::Failed: return "failed";
    case RunStatus::Interrupted: return "interrupted";
    case RunStatus::StaleImage: return "stale_image";
    case RunStatus::DeadlineMissed: return "deadline_missed";
    case RunStatus::RobotSilent: return "robot_silent";
  }
  return "failed";
}

constexpr std::string_view toString(StepStatus s) {
  switch (s) {
    case StepStatus::Ok: return "ok";
    case StepStatus::FeatureLost: return "feature_lost";
    case StepStatus::Singular: return "singular";
    case StepStatus::NotFinite: return "not_finite";
    case StepStatus::JointLimit: return "joint_limit";
    case StepStatus::JointSpeedLimit: return "joint_speed_limit";
    case StepStatus::KinematicsFailed: return "kinematics_failed";
    case StepStatus::WorkspaceLimit: return "workspace_limit";
    case StepStatus::StaleImage: return "stale_image";
    case StepStatus::DeadlineMissed: return "deadline_missed";
    case StepStatus::RobotSilent: return "robot_silent";
    case StepStatus::InvalidInput: return "invalid_input";
  }
  return "not_finite";
}

/// The run status a failed step ends the run with:
///   FeatureLost     for FeatureLost
///   JointLimit      for JointLimit and JointSpeedLimit
///   WorkspaceLimit  for WorkspaceLimit
///   Failed          for Singular, NotFinite, KinematicsFailed and InvalidInput
///   StaleImage, DeadlineMissed, RobotSilent  for the step statuses of the same names
///   Converged       for Ok (not a failure: the loop never asks for it)
constexpr RunStatus runStatusFor(StepStatus s) {
  switch (s) {
    case StepStatus::Ok: return RunStatus::Converged;  // not used for Ok
    case StepStatus::FeatureLost: return RunStatus::FeatureLost;
    case StepStatus::JointLimit:
    case StepStatus::JointSpeedLimit: return RunStatus::JointLimit;
    case StepStatus::WorkspaceLimit: return RunStatus::WorkspaceLimit;
    case StepStatus::Singular:
    case StepStatus::NotFinite:
    case StepStatus::KinematicsFailed:
    case StepStatus::InvalidInput: return RunStatus::Failed;
    case StepStatus::StaleImage: return RunStatus::StaleImage;
    case StepStatus::DeadlineMissed: return RunStatus::DeadlineMissed;
    case StepStatus::RobotSilent: return RunStatus::RobotSilent;
  }
  return RunStatus::Failed;
}

/// What a simulated robot does with a joint velocity above its speed limit.
enum class SpeedLimitAction {
  Scale,  ///< scale the whole joint velocity by one factor (direction kept) and go on
  Stop,   ///< refuse the step: StepStatus::JointSpeedLimit, zero joint velocity
};

constexpr std::string_view toString(SpeedLimitAction a) {
  switch (a) {
    case SpeedLimitAction::Scale: return "scale";
    case SpeedLimitAction::Stop: return "stop";
  }
  return "scale";
}

/// Outcome of an inverse-kinematics call (serial arms and the I4R).
enum class IkStatus : std::uint8_t {
  Ok,
  OutOfReach,          ///< no solution reaches the pose (a leg cannot close; the wrist centre is
                       ///< too far or too close)
  OutsideJointLimits,  ///< reachable, but every solution violates a joint limit
  NotSupported,        ///< the arm has no closed-form IK (SerialArm::ikSupportReason)
  InvalidInput,        ///< a NaN in the pose, a reference of the wrong size, an invalid model
};

constexpr std::string_view toString(IkStatus s) {
  switch (s) {
    case IkStatus::Ok: return "ok";
    case IkStatus::OutOfReach: return "out_of_reach";
    case IkStatus::OutsideJointLimits: return "outside_joint_limits";
    case IkStatus::NotSupported: return "not_supported";
    case IkStatus::InvalidInput: return "invalid_input";
  }
  return "invalid_input";
}

/// Exit status of the command-line program for a run that ended with `s`.
constexpr int exitCodeFor(RunStatus s) { return s == RunStatus::Converged ? 0 : 1; }

}  // namespace vservo
