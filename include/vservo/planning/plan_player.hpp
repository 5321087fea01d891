// vservo/planning/plan_player.hpp - open-loop camera motions behind the Controller interface
// (control/controller.hpp): a planned trajectory (planner.hpp) and the lateral motion of the depth
// estimate (depth_estimation.hpp), played at the robot's period.
//
// Both ignore the measurements (the frames taken meanwhile are only logged) and command the camera
// twist cV in the camera frame (m/s, rad/s). At the k-th cycle of the stage (k = 0, 1, ...) the
// command is the twist at the middle of that period, t = (k + 1/2) period_s, so that a robot that
// holds it over the period moves by the plan's displacement to second order. The stage has
// n = round(duration / period_s) commands; finished() is true once the n-th was sent.
#pragma once

#include "vservo/control/controller.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

class PlanPlayer final : public Controller {
 public:
  /// Throws InvalidArgument if period_s is not > 0.
  PlanPlayer(Plan plan, double period_s);
  std::string_view name() const override { return "plan_player"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  void start(const ControlInput& in) override;
  /// The plan's twist at the middle of this cycle's period. Returns Ok (an open-loop player
  /// never fails; the robot refuses what it cannot execute).
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return kNaN; }
  bool finished() const override { return k_ >= n_; }
  const Plan& plan() const { return plan_; }
  long commands() const { return n_; }

 private:
  Plan plan_;
  double period_;
  long n_;
  long k_ = 0;
};

/// Stage 1 of the planned method: the camera moves by `baseline_m` along its own x axis with a
/// half-sine speed, v_x(k) = v_peak sin(pi (k + 1/2) / n), v_peak = b sin(pi / (2 n)) / period_s, over
/// n = max(1, round(duration_s / period_s)) cycles, so that the commands sum to b exactly.
class LateralMotion final : public Controller {
 public:
  /// Throws InvalidArgument if baseline_m is 0 or not finite, or duration_s / period_s not > 0.
  LateralMotion(double baseline_m, double duration_s, double period_s);
  std::string_view name() const override { return "lateral_motion"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  void start(const ControlInput&) override { k_ = 0; }
  /// The half-sine twist of this cycle. Returns Ok (never fails).
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return kNaN; }
  bool finished() const override { return k_ >= n_; }
  /// The motion's actual duration n period_s (s).
  double duration() const { return duration_; }
  long commands() const { return n_; }

 private:
  long n_;
  double duration_;
  double v_peak_;
  long k_ = 0;
};

}  // namespace vservo
