#include "vservo/control/stop_rule.hpp"
#include "vservo/core/units.hpp"

#include <cmath>
#include <limits>

namespace vservo {

std::string StopRule::validate() const {
  if (!(feature_error >= 0.0) || !std::isfinite(feature_error)) return "feature_error: must be a finite number >= 0";
  if (!(pixel_error_px >= 0.0) || !std::isfinite(pixel_error_px)) return "pixel_error_px: must be a finite number >= 0";
  if (!(hold_s >= 0.0) || !std::isfinite(hold_s)) return "hold_s: must be a finite number >= 0";
  if (!(max_time_s > 0.0)) return "max_time_s: must be > 0";
  if (max_iterations < 1) return "max_iterations: must be >= 1";
  if (!(divergence_error > feature_error)) return "divergence_error: must be larger than feature_error";
  if (!(max_depth_m > 0.0)) return "max_depth_m: must be > 0";
  if (run_full_time && !std::isfinite(max_time_s)) return "run_full_time: needs a finite max_time_s";
  if (!hasTolerance() && !std::isfinite(max_time_s) && max_iterations == std::numeric_limits<long>::max())
    return "max_time_s: no tolerance (feature_error, pixel_error_px) and no budget (max_time_s, max_iterations): "
           "the run would never end";
  return {};
}

StopMonitor::StopMonitor(const StopRule& rule, double period_s) : rule_(rule), period_s_(period_s) {
  reset(0);
}

void StopMonitor::reset(long start_cycle) {
  start_cycle_ = start_cycle;
  max_cycles_ = std::numeric_limits<long>::max();
  if (std::isfinite(rule_.max_time_s) && period_s_ > 0.0) {
    const double c = std::round(rule_.max_time_s / period_s_);
    if (c < 9e18) max_cycles_ = static_cast<long>(c);
  }
  frames_ = 0;
  below_since_ = -1.0;
  converged_now_ = false;
  first_converged_ = kNaN;
}

double StopMonitor::maxPixelError(const Measurements& m) const {
  if (uv_star_.cols() != m.uv.cols() || uv_star_.cols() == 0) return kNaN;
  double e = 0.0;
  for (Eigen::Index i = 0; i < m.uv.cols(); ++i) {
    if (m.point_status[static_cast<std::size_t>(i)] != FeatureStatus::Ok) return kNaN;
    e = std::max(e, (m.uv.col(i) - uv_star_.col(i)).norm());
  }
  return e;
}

void StopMonitor::holdUpdate(double t, bool below) {
  if (below) {
    if (below_since_ < 0.0) below_since_ = t;
  } else {
    below_since_ = -1.0;
  }
  converged_now_ = below_since_ >= 0.0 && t - below_since_ >= rule_.hold_s - 1e-12;
  if (converged_now_ && std::isnan(first_converged_)) first_converged_ = t;
}

std::optional<StopDecision> StopMonitor::beforeControl(const Measurements& m) {
  ++frames_;
  if (!(rule_.pixel_error_px > 0.0) || rule_.feature_error > 0.0) return std::nullopt;
  const double e = maxPixelError(m);
  holdUpdate(m.time_s, e < rule_.pixel_error_px);
  if (converged_now_ && !rule_.run_full_time) return StopDecision{RunStatus::Converged, StepStatus::Ok};
  return std::nullopt;
}

std::optional<StopDecision> StopMonitor::afterControl(const Measurements& m, StepStatus law, double error_norm) {
  if (law != StepStatus::Ok) {
    if (rule_.feature_error > 0.0) holdUpdate(m.time_s, false);
    return StopDecision{runStatusFor(law), law};
  }
  if (rule_.feature_error > 0.0) {
    if (!std::isfinite(error_norm)) return StopDecision{RunStatus::Failed, StepStatus::NotFinite};
    bool below = error_norm < rule_.feature_error;
    if (rule_.pixel_error_px > 0.0) below = below && maxPixelError(m) < rule_.pixel_error_px;
    holdUpdate(m.time_s, below);
    if (converged_now_ && !rule_.run_full_time) return StopDecision{RunStatus::Converged, StepStatus::Ok};
  }
  if ((std::isfinite(rule_.divergence_error) && error_norm > rule_.divergence_error) ||
      m.maxDepth() > rule_.max_depth_m)
    return StopDecision{RunStatus::Diverged, StepStatus::Ok};
  if (frames_ - 1 >= rule_.max_iterations) return StopDecision{RunStatus::MaxIterations, StepStatus::Ok};
  return std::nullopt;
}

std::optional<StopDecision> StopMonitor::atCycle(long cycle) {
  if (cycle - start_cycle_ >= max_cycles_)
    return StopDecision{rule_.run_full_time && converged_now_ ? RunStatus::Converged : RunStatus::MaxIterations,
                        StepStatus::Ok};
  return std::nullopt;
}

}  // namespace vservo
