// vservo/robots/robot.hpp - the robot as the servo loop sees it: a simulated plant or real
// hardware behind one interface.
//
// A Robot takes one command per control period (core/command.hpp) of a kind it declares
// (accepts()): a camera twist cV (camera frame c, m/s and rad/s), a camera acceleration cA, joint
// velocities q_dot or joint accelerations q_ddot (rad/s, rad/s^2 per joint). It reports its state
// when it has one (joint positions and velocities, and, for an arm with a kinematic model and a
// hand-eye transform, the camera pose bMc in its base frame b and the camera twist cV), its limits,
// and stops on stop().
//
// Timing. period_s() is the control period the robot expects (1 / its command rate). With the
// servo loop in simulated time, send() integrates the motion over one period (the robot's own
// clock advances by period_s()); with the loop on the wall clock, a hardware robot transmits the
// command and returns at once, and the loop keeps the rate.
//
// Safety. send() refuses a command it cannot execute safely and stops: it returns the reason
// (listed at send() below) and the robot is left at rest. The servo loop then ends the run with
// that status after calling stop(). stop() must always be safe to call, also twice and from a
// signal-driven shutdown path.
//
// Writing your own (docs/architecture.md): accept the kinds your hardware takes, forward send()
// to the driver, fill state() from its feedback, and map a missing acknowledgement to RobotSilent.
#pragma once

#include <string_view>

#include "vservo/core/command.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"

namespace vservo {

/// What a robot reports about itself. Fields it does not know stay empty / false.
struct RobotState {
  double time_s = 0.0;  ///< the robot's clock (simulated time, or its driver's timestamp), s
  JointVector q;        ///< joint positions (rad or m); size 0 when unknown
  JointVector q_dot;    ///< joint velocities; size 0 when unknown
  bool has_camera_pose = false;
  Pose bMc = Pose::Identity();  ///< camera pose in the robot's base frame b (from its kinematics)
  bool has_camera_twist = false;
  Twist cV = Twist::Zero();     ///< camera twist in the camera frame (m/s, rad/s)
};

/// Joint limits (sizes 0 when the robot does not report them).
struct RobotLimits {
  JointVector q_min, q_max;  ///< rad (or m)
  JointVector qdot_max;      ///< rad/s (or m/s), > 0
};

class Robot {
 public:
  virtual ~Robot() = default;

  /// A short name for messages ("eye_in_hand_arm", "my_ur5", ...).
  virtual std::string_view name() const = 0;
  /// The command kinds send() takes.
  virtual CommandKinds accepts() const = 0;
  /// Control period in seconds (> 0).
  virtual double period_s() const = 0;
  /// Applies `command` for one period (see the header comment). Returns Ok or why it refused (the
  /// robot is then at rest). Never throws. What an implementation may return:
  ///   Ok                the command is being executed
  ///   InvalidInput      a kind it does not accept or a value of the wrong size (a programming
  ///                     error: the loop checks the kinds at setup)
  ///   NotFinite         a NaN or Inf in the command (or in what the robot computed from it)
  ///   Singular          its Jacobian is singular or too ill-conditioned for a Cartesian command
  ///   JointSpeedLimit   a joint speed above its limit, refused rather than scaled
  ///   JointLimit        a joint would leave its position limits
  ///   WorkspaceLimit    the camera / end effector would leave, or has left, its workspace
  ///   KinematicsFailed  its kinematic model failed (no forward or inverse solution)
  ///   RobotSilent       hardware: no acknowledgement in time
  /// The servo loop ends the run at any status but Ok (with runStatusFor(status) of
  /// core/status.hpp and last_step = status) and calls stop().
  virtual StepStatus send(const Command& command) = 0;
  /// Fills `state` with what the robot knows. Returns Ok, or RobotSilent when its feedback is
  /// missing or late (hardware); the servo loop ends the run with RobotSilent then (any other
  /// status: it goes on without a robot state for that cycle). Never throws.
  virtual StepStatus state(RobotState& state) = 0;
  /// Joint limits, when the robot has them.
  virtual RobotLimits limits() const { return {}; }
  /// Brings the robot to rest (zero velocity). Safe to call at any time, repeatedly.
  virtual void stop() = 0;
};

}  // namespace vservo
