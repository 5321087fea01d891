#include "vservo/control/stop_rule.hpp"

#include <cmath>

namespace vservo {

std::string StopRule::validate() const {
  if (!std::isfinite(tolerance) || tolerance <= 0.0) return "tolerance: must be a finite number > 0";
  if (max_iterations < 1) return "max_iterations: must be >= 1";
  if (!std::isfinite(divergence_error) || divergence_error <= tolerance)
    return "divergence_error: must be finite and larger than tolerance";
  if (!std::isfinite(max_depth_m) || max_depth_m <= 0.0) return "max_depth_m: must be a finite number > 0";
  return {};
}

std::optional<RunStatus> evaluateStop(const StopRule& rule, long iteration, double error_norm,
                                      double max_depth) {
  if (!std::isfinite(error_norm)) return RunStatus::Failed;
  if (error_norm < rule.tolerance) return RunStatus::Converged;
  if (error_norm > rule.divergence_error || max_depth > rule.max_depth_m) return RunStatus::Diverged;
  if (iteration >= rule.max_iterations) return RunStatus::MaxIterations;
  return std::nullopt;
}

}  // namespace vservo
