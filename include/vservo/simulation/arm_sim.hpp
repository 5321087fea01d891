// vservo/simulation/arm_sim.hpp - an eye-in-hand 6-joint arm: joint-level velocity or
// acceleration control at the joint rate, a camera rigidly mounted on the flange and sampled at
// its own frame rate, and a planar square target fixed in the base frame.
//
// Frames
//   b  robot base frame; e flange (serial_arm.hpp); c camera, bMc = bMe eMc (eMc: hand-eye
//      transform, constant); o target frame, bMo constant (the target does not move).
// Twists (v, w), linear first. cV: the camera twist in the camera frame; eV = eVc cV with
// eVc = twistTransform(eMc) (geometry/se3.hpp) is the same rigid motion as the flange's twist in
// the flange frame, and eV = eJe(q) q_dot. Accelerations cA, eA are the time derivatives of
// those twist components (body frame): eA = eVc cA because eVc is constant.
// Units: metres, radians, seconds.
//
// One call of stepVelocity / stepAcceleration advances the state by dt = 1 / joint_rate_hz:
//   velocity      q_dot = eJe(q)^+ eVc cV                       (held over dt: zero-order hold)
//   acceleration  q_ddot = eJe(q)^+ (eVc cA - eJe_dot(q, q_dot) q_dot)   (analytic eJe_dot)
//                 q_dot' = q_dot + q_ddot dt, q' = q + (q_dot + q_dot') dt / 2
// then, explicitly and in this order:
//   speed limits  if some |q_dot_i| > qdot_max_i, with ArmSimSettings::speed_limit
//                 Scale (default): the whole q_dot is scaled by one factor
//                 s = min_i qdot_max_i / |q_dot_i| (the direction of motion is kept);
//                 lastSpeedScale() reports s (1 when nothing was limited), the motion goes on;
//                 Stop: the step is refused, StepStatus::JointSpeedLimit, q_dot = 0 and q
//                 unchanged (lastSpeedScale() still reports s).
//   position      if q' leaves [q_min, q_max] the step is refused: StepStatus::JointLimit,
//   limits        q_dot = 0 and q unchanged (a zero command).
// J^+ is the explicit pseudo-inverse of LeastSquares<6> (control/least_squares.hpp): a step whose
// Jacobian has rank < 6 or a condition number above inverse.max_condition returns Singular and a
// zero command (q_dot = 0); NaN input returns NotFinite. No step allocates or throws.
//
// As a Robot (robots/robot.hpp) it accepts camera twists (stepVelocity), camera accelerations
// (stepAcceleration) and joint velocities (stepJointVelocity), one joint period per send(); its
// state is q, q_dot, the camera pose bMc = fk(q) eMc and the camera twist. With a workspace set
// (setWorkspace), a step that takes the camera outside it is reported as WorkspaceLimit after the
// motion (the arm is then stopped): the bound is checked at every joint step.
#pragma once

#include <string>

#include "vservo/control/least_squares.hpp"
#include "vservo/core/status.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/robots/workspace.hpp"
#include "vservo/robots/robot.hpp"
#include "vservo/simulation/arm_plant.hpp"
#include "vservo/robots/serial_arm.hpp"

namespace vservo {

struct ArmSimSettings {
  double joint_rate_hz = 1000.0;  ///< joint control rate (the paper's 1 kHz)
  double camera_fps = 30.0;       ///< camera frame rate (the paper's 30 fps)
  InverseSettings inverse;        ///< how eJe^+ is computed (SVD by default)
  SpeedLimitAction speed_limit = SpeedLimitAction::Scale;  ///< what a joint speed above the data sheet's limit does
  /// Empty when valid, otherwise "field: reason" (rates > 0, camera_fps <= joint_rate_hz).
  std::string validate() const;
};

/// The simulated robot with its camera. Construct at setup; the step functions never allocate.
class EyeInHandArm final : public ArmPlant {
 public:
  /// arm must have 6 joints; q0 inside the joint limits. Throws InvalidArgument otherwise.
  EyeInHandArm(SerialArm arm, const Pose& eMc, const JointVector& q0, const ArmSimSettings& settings);

  /// One joint period with the camera twist cV (camera frame) held. Returns
  ///   Ok
  ///   NotFinite        a NaN or Inf in cV, or in the joint velocity solved from it
  ///   Singular         eJe of rank < 6 or a condition number above inverse.max_condition
  ///                    (not with DampedLeastSquares)
  ///   JointSpeedLimit  a joint speed above its limit with SpeedLimitAction::Stop
  ///   JointLimit       the step would leave [q_min, q_max]
  /// and, whenever it is not Ok, q_dot = 0 and q unchanged (the arm at rest).
  StepStatus stepVelocity(const Twist& cV);
  /// One joint period with the camera acceleration cA (camera frame) held. Returns the statuses
  /// of stepVelocity (Ok, NotFinite, Singular, JointSpeedLimit, JointLimit) for the same causes,
  /// with cA in place of cV; q_dot = 0 and q unchanged whenever it is not Ok.
  StepStatus stepAcceleration(const Twist& cA);
  /// One joint period with the joint velocity q_dot (rad/s, 6 values) held (speed and position
  /// limits as above). Returns
  ///   Ok
  ///   InvalidInput     q_dot does not have 6 values (a programming error)
  ///   NotFinite        a NaN or Inf in q_dot
  ///   JointSpeedLimit  a joint speed above its limit with SpeedLimitAction::Stop
  ///   JointLimit       the step would leave [q_min, q_max]
  /// and, whenever it is not Ok, q_dot = 0 and q unchanged.
  StepStatus stepJointVelocity(const JointVector& q_dot);
  /// Stops the arm (q_dot = 0) without moving it.
  void stop() override { q_dot_.setZero(); }

  // Robot
  std::string_view name() const override { return "eye_in_hand_arm"; }
  CommandKinds accepts() const override {
    return {CommandKind::CameraTwist, CommandKind::CameraAcceleration, CommandKind::JointVelocity};
  }
  double period_s() const override { return dt_; }
  /// The step of the command's kind, then the workspace check (when set). Returns the step's
  /// status (Ok, NotFinite, Singular, JointSpeedLimit, JointLimit; stepVelocity,
  /// stepAcceleration, stepJointVelocity), or
  ///   InvalidInput    a kind it does not accept (JointAcceleration) or a value of the wrong size
  ///                   (a programming error)
  ///   WorkspaceLimit  the step took the camera outside the workspace (the arm has moved, then
  ///                   stopped)
  /// The arm is at rest (q_dot = 0) whenever it is not Ok.
  StepStatus send(const Command& command) override;
  /// Returns Ok (a simulation always knows its state).
  StepStatus state(RobotState& state) override;
  RobotLimits limits() const override;
  /// The camera must stay inside these bounds (eq 18; validated: throws InvalidArgument).
  void setWorkspace(const WorkspaceBounds& bounds) override;
  void setHandEyeModel(const Pose& eMc_model) override;

  const JointVector& q() const override { return q_; }
  const JointVector& qDot() const override { return q_dot_; }
  double time() const override { return time_; }
  long steps() const override { return steps_; }
  double dt() const override { return dt_; }
  Pose bMe() const { return arm_.fk(q_); }
  Pose bMc() const override { return arm_.fk(q_) * eMc_; }
  /// The camera's current twist in the camera frame, cVe eJe(q) q_dot.
  Twist cameraTwist() const override;
  /// Scale applied by the speed limits at the last step (1 = not limited).
  double lastSpeedScale() const override { return speed_scale_; }
  /// Condition number of eJe at the last step.
  double lastCondition() const override { return solver_.report().condition; }

  const SerialArm& arm() const override { return arm_; }
  const Pose& eMc() const override { return eMc_; }
  const ArmSimSettings& settings() const { return settings_; }

 private:
  StepStatus solve(const Vector6d& rhs, Vector6d& x);
  StepStatus limitSpeed(JointVector& q_dot_next);
  StepStatus commit(const JointVector& q_next, const JointVector& q_dot_next);

  SerialArm arm_;
  Pose eMc_;
  bool has_model_ = false;  ///< setHandEyeModel was called
  Pose eMc_model_ = Pose::Identity();
  Matrix6d cVe_model_ = Matrix6d::Identity();
  bool has_workspace_ = false;
  WorkspaceBounds workspace_;
  Matrix6d eVc_;
  Matrix6d cVe_;
  ArmSimSettings settings_;
  double dt_;
  JointVector q_, q_dot_;
  double time_ = 0.0;
  long steps_ = 0;
  double speed_scale_ = 1.0;
  ArmJacobian J_, J_dot_;
  LeastSquares<6>::MatrixA A_;
  Eigen::VectorXd rhs_;
  LeastSquares<6> solver_;
};

/// When the camera takes a frame: frame k at time k / fps, at the first joint step whose time
/// is >= that (joint step i at time i / joint_rate_hz).
class FrameClock {
 public:
  /// Both rates finite and > 0, camera_fps <= joint_rate_hz (else InvalidArgument).
  FrameClock(double joint_rate_hz, double camera_fps);
  /// True when a frame is due at joint step `step` (call once per step, in order).
  bool due(long step) {
    if (static_cast<double>(step) * fps_ + 1e-9 * rate_ < static_cast<double>(next_) * rate_) return false;
    ++next_;
    return true;
  }
  long frames() const { return next_; }

 private:
  double rate_, fps_;
  long next_ = 0;
};

/// A square of side `side_m` in the plane z_o = 0, centred on the origin of o, its corners in
/// the order 1 (-s/2, -s/2), 2 (+s/2, -s/2), 3 (+s/2, +s/2), 4 (-s/2, +s/2): seen by a camera
/// whose axes are aligned with o (looking along +z_o), 1-2-3-4 run clockwise from the top left
/// as in the paper's Table II.
struct PlanarSquareTarget {
  double side_m = 0.04;
  Pose bMo = Pose::Identity();
  Points3x4 pointsInObject() const;
  Points3x4 pointsInBase() const { return bMo * pointsInObject(); }
  std::string validate() const;
};

/// What the camera sees of the four points at bMc: pixels, normalised points, depths, and
/// whether every point is in front of the camera and inside the image. A point behind the camera,
/// or any point of a camera whose intrinsics do not validate, has NaN pixels and makes both false.
struct PointObservation {
  Points4 uv = Points4::Zero();
  Points4 xy = Points4::Zero();
  Vector4d Z = Vector4d::Zero();
  bool all_in_front = false;
  bool all_in_image = false;
};
PointObservation observePoints(const CameraIntrinsics& camera, const Pose& bMc, const Points3x4& bP);

}  // namespace vservo
