#include "vservo/control/leg_edge_controller.hpp"

#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

LegEdgeController::LegEdgeController(const LegEdgeModel& model, const LegEdgeSettings& settings,
                                     double max_joint_speed, SpeedLimitAction speed_limit)
    : law_(model, settings), max_joint_speed_(max_joint_speed), speed_limit_(speed_limit) {
  if (!(max_joint_speed >= 0.0) || !std::isfinite(max_joint_speed))
    throw InvalidArgument("LegEdgeController: max_joint_speed: must be a finite number >= 0 (rad/s)");
}

void LegEdgeController::toLegEdgeMeasurement(const Measurements& m, LegEdgeMeasurement& out) {
  for (int k = 0; k < LegEdgeMeasurement::kEdges; ++k) {
    const bool have = k < m.lineCount();
    out.valid[k] = have && m.line_status[static_cast<std::size_t>(k)] == FeatureStatus::Ok;
    if (have) out.pixel_lines[k] = m.lines.col(k);
  }
}

void LegEdgeController::setDesired(const Measurements& desired) {
  if (desired.lineCount() != LegEdgeMeasurement::kEdges ||
      desired.line_status.size() != static_cast<std::size_t>(LegEdgeMeasurement::kEdges))
    throw InvalidArgument("LegEdgeController::setDesired: expected the 16 rod-edge lines, got " +
                          std::to_string(desired.lineCount()));
  LegEdgeMeasurement d;
  toLegEdgeMeasurement(desired, d);
  law_.setDesired(d);
}

void LegEdgeController::start(const ControlInput&) {
  V_.setZero();
  q_dot_.setZero();
  held_ = StepStatus::Ok;
  law_ok_ = false;
  error_norm_ = kNaN;
}

StepStatus LegEdgeController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::JointVelocity;
  if (!in.measurements) {
    command.value = q_dot_;
    return held_;
  }
  const Measurements& m = *in.measurements;
  // Not the 16 lines of LegEdgeMeasurement: a programming error (the wrong extractor), not a
  // lost edge.
  StepStatus st = StepStatus::InvalidInput;
  if (m.lineCount() == LegEdgeMeasurement::kEdges &&
      m.line_status.size() == static_cast<std::size_t>(LegEdgeMeasurement::kEdges)) {
    toLegEdgeMeasurement(m, meas_);
    st = law_.step(meas_, V_, q_dot_);
  }
  law_ok_ = st == StepStatus::Ok;
  error_norm_ = law_ok_ ? law_.error().norm() : kNaN;
  if (law_ok_ && max_joint_speed_ > 0.0) {
    const double m = q_dot_.cwiseAbs().maxCoeff();
    if (m > max_joint_speed_) {
      if (speed_limit_ == SpeedLimitAction::Stop) {
        st = StepStatus::JointSpeedLimit;  // refused: a zero command
      } else {
        const double s = max_joint_speed_ / m;
        q_dot_ *= s;
        V_ *= s;
      }
    }
  }
  if (st != StepStatus::Ok) {
    V_.setZero();
    q_dot_.setZero();
  }
  held_ = st;
  command.value = q_dot_;
  return st;
}

}  // namespace vservo
