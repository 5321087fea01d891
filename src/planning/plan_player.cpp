#include "vservo/planning/plan_player.hpp"

#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

PlanPlayer::PlanPlayer(Plan plan, double period_s) : plan_(std::move(plan)), period_(period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) throw InvalidArgument("PlanPlayer: period_s must be > 0");
  n_ = std::lround(plan_.duration() / period_);
}

void PlanPlayer::start(const ControlInput&) { k_ = 0; }

StepStatus PlanPlayer::update(const ControlInput&, Command& command) {
  command.kind = CommandKind::CameraTwist;
  command.value = plan_.twistAt((static_cast<double>(k_) + 0.5) * period_);
  ++k_;
  return StepStatus::Ok;
}

LateralMotion::LateralMotion(double baseline_m, double duration_s, double period_s) {
  if (!std::isfinite(baseline_m) || baseline_m == 0.0)
    throw InvalidArgument("LateralMotion: baseline_m must be a finite non-zero number (m)");
  if (!(duration_s > 0.0) || !std::isfinite(duration_s) || !(period_s > 0.0) || !std::isfinite(period_s))
    throw InvalidArgument("LateralMotion: duration_s and period_s must be > 0");
  n_ = std::max<long>(1, std::lround(duration_s / period_s));
  duration_ = static_cast<double>(n_) * period_s;
  // sum_{k<n} sin(pi (k + 1/2) / n) = 1 / sin(pi / (2 n)): with this peak the n commands held
  // over one period each move the camera by b exactly (the continuous-time peak pi b / (2 T)
  // overshot by (pi / 2n) / sin(pi / 2n) - 1: 4.1e-7 at 1 kHz over 1 s, 1.7 % over 5 periods).
  v_peak_ = baseline_m * std::sin(kPi / (2.0 * static_cast<double>(n_))) / period_s;
}

StepStatus LateralMotion::update(const ControlInput&, Command& command) {
  command.kind = CommandKind::CameraTwist;
  command.value.setZero(6);
  command.value(0) = v_peak_ * std::sin(kPi * (static_cast<double>(k_) + 0.5) / static_cast<double>(n_));
  ++k_;
  return StepStatus::Ok;
}

}  // namespace vservo
