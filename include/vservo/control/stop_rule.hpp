// vservo/control/stop_rule.hpp - when a servoing run ends.
#pragma once

#include <optional>
#include <string>

#include "vservo/core/status.hpp"

namespace vservo {

struct StopRule {
  double tolerance = 1e-8;          ///< converged when |e| (norm of the feature error) < tolerance
  long max_iterations = 10000;      ///< control steps before MaxIterations
  double divergence_error = 1e3;    ///< Diverged when |e| exceeds this
  double max_depth_m = 1e3;         ///< Diverged when a point's depth exceeds this (metres)
  std::string validate() const;
};

/// Decides whether the run stops after `iteration` steps with feature-error norm `error_norm`
/// and largest point depth `max_depth` (pass 0 when not applicable).
std::optional<RunStatus> evaluateStop(const StopRule& rule, long iteration, double error_norm,
                                      double max_depth);

}  // namespace vservo
