// vservo/simulation/arm_plant.hpp - what the arm experiments read from a simulated eye-in-hand
// arm, whichever plant simulates it: the kinematic EyeInHandArm (simulation/arm_sim.hpp) or the
// MuJoCo physics plant (simulation/mujoco_arm.hpp).
//
// Frames: b base, e flange, c camera (bMc = bMe eMc). Units: metres, radians, seconds. A plant is
// a Robot (robots/robot.hpp) that accepts camera twists, camera accelerations and joint
// velocities, plus the true state the experiments log and the workspace bound it checks.
#pragma once

#include "vservo/robots/robot.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/robots/workspace.hpp"

namespace vservo {

class ArmPlant : public Robot {
 public:
  /// Joint positions and velocities (true, measured by a simulated encoder).
  virtual const JointVector& q() const = 0;
  virtual const JointVector& qDot() const = 0;
  /// The plant's clock (s) and the number of joint periods stepped.
  virtual double time() const = 0;
  virtual long steps() const = 0;
  /// The joint period (s).
  virtual double dt() const = 0;
  /// The true camera pose in the base frame.
  virtual Pose bMc() const = 0;
  /// The camera's twist in the camera frame (m/s, rad/s).
  virtual Twist cameraTwist() const = 0;
  /// Scale applied by the speed limits at the last step (1 = not limited).
  virtual double lastSpeedScale() const = 0;
  /// Condition number of eJe at the last step.
  virtual double lastCondition() const = 0;
  virtual const SerialArm& arm() const = 0;
  virtual const Pose& eMc() const = 0;
  /// The camera must stay inside these bounds (checked after every joint period: WorkspaceLimit).
  virtual void setWorkspace(const WorkspaceBounds& bounds) = 0;
  /// A hand-eye calibration error: the plant's controller-side model of the hand-eye transform
  /// (eMc_model, where it believes the camera is) differs from the true one given at
  /// construction (where the camera is: bMc(), and what the camera sees). Commanded camera
  /// twists and accelerations are mapped to the joints with eVc_model = twistTransform(eMc_model);
  /// state() reports the model's camera pose fk(q) eMc_model and twist cVe_model eJe q_dot.
  /// cameraTwist() and bMc() stay the true ones. Never called: the plant behaves exactly as
  /// before (no error). Throws InvalidArgument for a non-finite transform.
  virtual void setHandEyeModel(const Pose& eMc_model) = 0;
  /// min_i of the signed distance to the nearest joint limit, per joint (rad).
  JointVector limitMargins() const { return arm().limitMargins(q()); }
};

}  // namespace vservo
