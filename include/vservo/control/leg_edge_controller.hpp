// vservo/control/leg_edge_controller.hpp - the I4R's leg-edge IBVS (control/leg_edge_ibvs.hpp)
// behind the Controller interface (control/controller.hpp).
//
// Input: the 16 rod edges as pixel-frame lines, Measurements::lines column
// LegEdgeMeasurement::index(leg, rod, edge), with their statuses (only Ok lines are valid). No joint
// value is read: the robot's state is ignored. Output: joint velocities q_dot (rad/s, 4 values),
// and the reduced end-effector twist V = (v_E, w_z) in the camera frame (m/s, rad/s) as an
// accessor.
// Speed limit: with max_joint_speed > 0 a q_dot above it is either scaled by one factor (direction
// kept; SpeedLimitAction::Scale) or refused (Stop: JointSpeedLimit and a zero command).
// Between frames the last q_dot is held. errorNorm() is |e| of the stacked edge errors.
#pragma once

#include <limits>

#include "vservo/control/controller.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

class LegEdgeController final : public Controller {
 public:
  /// Throws InvalidArgument on a bad model or settings, or a max_joint_speed < 0.
  LegEdgeController(const LegEdgeModel& model, const LegEdgeSettings& settings, double max_joint_speed = 0.0,
                    SpeedLimitAction speed_limit = SpeedLimitAction::Scale);
  /// Desired edges (pixel lines, e.g. of an image at the goal). Throws InvalidArgument.
  void setDesired(const LegEdgeMeasurement& desired) { law_.setDesired(desired); }
  /// Desired edges from measurements (16 lines with statuses). Throws InvalidArgument (another
  /// number of lines, a used edge not Ok or not finite).
  void setDesired(const Measurements& desired);

  std::string_view name() const override { return "leg_edge_ibvs"; }
  CommandKinds produces() const override { return {CommandKind::JointVelocity}; }
  int lineCount() const override { return LegEdgeMeasurement::kEdges; }
  void start(const ControlInput& in) override;
  /// At a frame, the joint velocity q_dot. Returns
  ///   Ok
  ///   InvalidInput     measurements without exactly 16 lines, or setDesired() never called
  ///                    (a programming error)
  ///   FeatureLost      a used edge is not Ok (or is a zero line)
  ///   NotFinite        a NaN or Inf in a used edge, in the interaction matrix or in the result
  ///   Singular         degenerate edges, a leg at a serial singularity, or N rank deficient or
  ///                    too ill-conditioned (LegEdgeIbvs::step)
  ///   JointSpeedLimit  q_dot above max_joint_speed with SpeedLimitAction::Stop
  /// and a zero q_dot whenever it is not Ok. Between frames: the last frame's q_dot and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const LegEdgeIbvs& law() const { return law_; }
  /// The reduced twist V of the last frame (zero when the step failed or was refused).
  const Vector4d& reducedTwist() const { return V_; }
  const JointVector4& jointVelocity() const { return q_dot_; }
  /// True when the last frame's law succeeded (its error and diagnostics are valid), also when
  /// the speed limit then refused the command.
  bool lawOk() const { return law_ok_; }

  /// Copies the 16 lines of `m` into the law's measurement type.
  static void toLegEdgeMeasurement(const Measurements& m, LegEdgeMeasurement& out);

 private:
  LegEdgeIbvs law_;
  double max_joint_speed_;
  SpeedLimitAction speed_limit_;
  LegEdgeMeasurement meas_;
  Vector4d V_ = Vector4d::Zero();
  JointVector4 q_dot_ = JointVector4::Zero();
  StepStatus held_ = StepStatus::Ok;
  bool law_ok_ = false;
  double error_norm_ = kNaN;
};

}  // namespace vservo
