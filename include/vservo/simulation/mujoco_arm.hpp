// vservo/simulation/mujoco_arm.hpp - a 6-joint eye-in-hand arm simulated by MuJoCo (Debian's
// libmujoco 2.2.2, physics only): link masses and inertias, gravity, and joints driven by velocity
// servos with finite gains and torque limits, the camera on the flange.
//
// The model (mjcfFromDh): an MJCF document generated from the arm's standard DH table
// (robots/serial_arm.hpp). Body i carries joint i, a hinge about its own z axis through its
// origin, and sits in body i-1 at Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) Rz(theta_offset_i)
// (body 1 at Rz(theta_offset_1) in the base frame b = MuJoCo's world), so that body i's frame is
// the DH frame i-1 turned by q_i; the flange site is Tz(d_6) Tx(a_6) Rx(alpha_6) in body 6 and the
// camera site flange * eMc. Link i's mass (ArmInertia::link_mass_kg) is spread as a solid cylinder
// of radius ArmInertia::link_radius_m along the segment from its joint to the next one (its common
// normal and offset, a_i x_i and d_i z_{i-1}), with a point-mass floor for the wrist links; each
// joint has a reflected rotor inertia (armature). The defaults (densoVs6556gInertia) spread the
// data sheet's total mass (about 36 kg with the fixed base) over the links: documented as an
// approximation in docs/mujoco.md, not a measured identification.
//
// The servo (per physics step, timestep_s): tau = K_v (q_dot_ref - q_dot) + tau_ff, clamped to
// +-torque_limit_nm per joint, with tau_ff the model's gravity and Coriolis torque (MuJoCo's
// qfrc_bias; gravity_compensation false: none). K_v = 2 pi servo_bandwidth_hz M_ii(q0) per joint
// (M the joint-space inertia at the start configuration): each joint alone would follow a velocity
// step as 1 - exp(-t / tau_i), tau_i = 1 / (2 pi bandwidth).
//
// As a Robot (one send() per joint period dt = 1 / joint_rate_hz, several physics steps): a camera
// twist cV becomes q_dot_ref = eJe(q)^+ eVc cV at the MEASURED q; a camera acceleration cA becomes
// q_ddot = eJe^+ (eVc cA - eJe_dot q_dot) (measured q, q_dot) integrated into the reference,
// q_dot_ref += q_ddot dt (the reference the servo follows with its lag);
// a joint velocity is q_dot_ref itself. Then, as the kinematic plant does: speed limits (scale or
// stop), and a reference that would take a joint outside [q_min, q_max] within the period is
// refused (JointLimit, the servo brakes to q_dot_ref = 0); a singular eJe is Singular. With a
// workspace set, a period that ends with the camera outside it returns WorkspaceLimit. stop()
// sets q_dot_ref = 0: the servo brakes the arm (it does not stop instantly: it has inertia).
// state(): q, q_dot from the physics, bMc from MuJoCo's camera site (its own forward kinematics),
// cV = cVe eJe(q) q_dot.
// Units: SI (m, kg, s, rad, N m).
#pragma once

#include <memory>
#include <string>

#include "vservo/control/least_squares.hpp"
#include "vservo/simulation/arm_plant.hpp"
#include "vservo/simulation/arm_sim.hpp"

namespace vservo {

/// Mass distribution of the links (6 entries each).
struct ArmInertia {
  Vector6d link_mass_kg = Vector6d::Zero();    ///< links 1..6 (the moving parts)
  Vector6d link_radius_m = Vector6d::Zero();   ///< solid-cylinder radius of each link
  Vector6d armature_kg_m2 = Vector6d::Zero();  ///< reflected rotor inertia per joint
  std::string validate() const;
};

/// The approximation of the DENSO VS-6556G's masses used by default (docs/mujoco.md).
ArmInertia densoVs6556gInertia();

struct MujocoArmSettings {
  double timestep_s = 0.0005;  ///< physics step (divides the joint period)
  /// Velocity-servo bandwidth; validate() refuses 2 pi servo_bandwidth_hz timestep_s > 0.25 (80 Hz at
  /// 0.5 ms): the servo is integrated once per timestep and is unstable beyond.
  double servo_bandwidth_hz = 25.0;
  Vector6d torque_limit_nm = (Vector6d() << 300, 300, 150, 40, 40, 20).finished();
  bool gravity_compensation = true;
  ArmInertia inertia = densoVs6556gInertia();
  std::string validate() const;
};

/// True when this vservo was built with MuJoCo (libmujoco-dev): MujocoArm can be constructed.
bool mujocoAvailable();

/// The MJCF text of the arm (see the header comment), with the camera site at flange * eMc.
std::string mjcfFromDh(const SerialArm& arm, const Pose& eMc, const ArmInertia& inertia, double timestep_s);

class MujocoArm final : public ArmPlant {
 public:
  /// arm: 6 joints; q0 inside the limits. Throws InvalidArgument on bad settings, when MuJoCo
  /// cannot load the generated model (its message), or without MuJoCo (mujocoAvailable()).
  MujocoArm(SerialArm arm, const Pose& eMc, const JointVector& q0, const ArmSimSettings& sim,
            const MujocoArmSettings& settings = {});
  ~MujocoArm() override;
  MujocoArm(const MujocoArm&) = delete;
  MujocoArm& operator=(const MujocoArm&) = delete;

  // Robot
  std::string_view name() const override { return "mujoco_arm"; }
  CommandKinds accepts() const override {
    return {CommandKind::CameraTwist, CommandKind::CameraAcceleration, CommandKind::JointVelocity};
  }
  double period_s() const override { return dt_; }
  /// One joint period (see the header comment). Returns
  ///   Ok
  ///   InvalidInput     a kind it does not accept (JointAcceleration) or a value of the wrong size
  ///                    (a programming error)
  ///   NotFinite        a NaN or Inf in the command, in the solved reference, or in the state
  ///                    after the physics step
  ///   Singular         eJe of rank < 6 or too ill-conditioned (not with DampedLeastSquares)
  ///   JointSpeedLimit  a reference above a joint's speed limit with SpeedLimitAction::Stop
  ///   JointLimit       the reference would take a joint outside [q_min, q_max] within the period
  ///   WorkspaceLimit   the period ended with the camera outside the workspace
  /// and, whenever it is not Ok, q_dot_ref = 0 (the servo brakes the arm: it has inertia).
  StepStatus send(const Command& command) override;
  /// Returns Ok (a simulation always knows its state).
  StepStatus state(RobotState& state) override;
  RobotLimits limits() const override;
  void stop() override;

  // ArmPlant
  const JointVector& q() const override { return q_; }
  const JointVector& qDot() const override { return q_dot_; }
  double time() const override { return time_; }
  long steps() const override { return steps_; }
  double dt() const override { return dt_; }
  Pose bMc() const override { return bMc_; }
  Twist cameraTwist() const override;
  double lastSpeedScale() const override { return speed_scale_; }
  double lastCondition() const override { return solver_.report().condition; }
  const SerialArm& arm() const override { return arm_; }
  const Pose& eMc() const override { return eMc_; }
  void setWorkspace(const WorkspaceBounds& bounds) override;
  void setHandEyeModel(const Pose& eMc_model) override;

  /// The servo's velocity gains K_v (N m s / rad) and the joint-space inertia at q0 (kg m^2).
  const Vector6d& velocityGains() const { return kv_; }
  const Matrix6d& inertiaAtStart() const { return M0_; }
  /// The joint torques of the last physics step (N m), servo and feed-forward together.
  const Vector6d& lastTorque() const { return tau_; }
  /// The pose of link frame k (1..6: DH frame k; 6 is the flange) as MuJoCo computes it.
  Pose linkPose(int k) const;
  /// Advances the physics by one joint period with the given joint-velocity reference (no limit
  /// checks): the servo alone, for tests.
  void stepServo(const Vector6d& q_dot_ref);
  const std::string& mjcf() const { return mjcf_; }

 private:
  StepStatus refuse(StepStatus st);
  void readState();
  struct Mj;
  std::unique_ptr<Mj> mj_;
  SerialArm arm_;
  Pose eMc_;
  Matrix6d eVc_, cVe_;
  bool has_model_ = false;  ///< setHandEyeModel was called
  Pose eMc_model_ = Pose::Identity();
  Matrix6d cVe_model_ = Matrix6d::Identity();
  ArmSimSettings sim_;
  MujocoArmSettings s_;
  std::string mjcf_;
  double dt_;
  int substeps_;
  bool has_workspace_ = false;
  WorkspaceBounds workspace_;
  JointVector q_, q_dot_;
  Vector6d q_dot_ref_ = Vector6d::Zero();
  Vector6d kv_ = Vector6d::Zero();
  Matrix6d M0_ = Matrix6d::Zero();
  Vector6d tau_ = Vector6d::Zero();
  Pose bMc_ = Pose::Identity();
  double time_ = 0.0;
  long steps_ = 0;
  double speed_scale_ = 1.0;
  ArmJacobian J_, J_dot_;
  LeastSquares<6>::MatrixA A_;
  Eigen::VectorXd rhs_;
  LeastSquares<6> solver_;
};

}  // namespace vservo
