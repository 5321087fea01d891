// vservo/control/stop_rule.hpp - when a servoing run ends: one rule for every scenario kind and
// for runs on hardware.
//
// Convergence (when a tolerance is set; with both set, both must hold):
//   feature_error    |e| of the controller's task error (Controller::errorNorm(): normalised
//                    point coordinates for point IBVS, stacked edge errors for the I4R) below this;
//   pixel_error_px   every measured point within this many pixels of its desired pixel;
// continuously for hold_s seconds of capture time (0: at the first frame that meets them). With
// run_full_time the run goes on to max_time_s anyway and ends Converged if it is converged then.
// Divergence: |e| above divergence_error, or a measured depth (Measurements::depth_m) beyond
// max_depth_m. Budget: max_time_s of loop time (checked at every cycle: the run ends at cycle
// lround(max_time_s / period)) and max_iterations, a bound on the frame index within the run
// (0, 1, ...), checked after the law: with max_iterations = N the run ends at frame N, after the
// law's (N + 1)-th update at a frame, whose command is not sent (N commands computed at frames are
// sent). A rule needs a tolerance or a budget: one with neither would never end (validate()).
//
// The order of the checks at a frame (StopMonitor, called by loop/servo_loop.hpp):
//   1 before the control law: the pixel tolerance (when feature_error is off): a converged frame
//     sends no new command;
//   2 the law's own status (a lost feature, a NaN, a singular matrix) ends the run with
//     runStatusFor(status);
//   3 after the law: the feature-error tolerance with its hold, then divergence, then
//     max_iterations;
// and at every cycle: max_time_s, then the caller's interrupt. Times and tolerances are SI (s, px).
#pragma once

#include <limits>
#include <optional>
#include <string>

#include "vservo/core/measurement.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

struct StopRule {
  double feature_error = 0.0;   ///< |e| tolerance (> 0 to use it)
  double pixel_error_px = 0.0;  ///< per-point pixel tolerance (> 0 to use it)
  double hold_s = 0.0;          ///< a tolerance must hold this long (s, >= 0)
  bool run_full_time = false;   ///< keep going to max_time_s after convergence
  double max_time_s = kInf;  ///< loop-time budget (s, > 0)
  /// Frame budget (>= 1): the run ends at frame index max_iterations (N + 1 law updates, N sent).
  long max_iterations = std::numeric_limits<long>::max();
  double divergence_error = kInf;  ///< |e| bound
  double max_depth_m = kInf;       ///< measured-depth bound (m)

  /// Empty when valid, otherwise "field: reason" (field names as in scenario files' stop block).
  /// Besides each field's range: a rule with no tolerance (feature_error, pixel_error_px) and no
  /// budget (a finite max_time_s, or max_iterations) is refused, since nothing would end the run.
  std::string validate() const;
  bool hasTolerance() const { return feature_error > 0.0 || pixel_error_px > 0.0; }
};

/// Why a run stops, as the stop rule or the loop decides it.
struct StopDecision {
  RunStatus status = RunStatus::Converged;
  StepStatus step = StepStatus::Ok;  ///< the step status that caused it (Ok for convergence, budgets)
};

/// Applies a StopRule along a run (allocation-free). Desired pixels are needed for
/// pixel_error_px (setDesiredPixels, setup).
class StopMonitor {
 public:
  StopMonitor() = default;
  /// period_s: the loop's cycle period, to turn max_time_s into a number of cycles.
  StopMonitor(const StopRule& rule, double period_s);

  void setDesiredPixels(const Eigen::Matrix2Xd& uv_star) { uv_star_ = uv_star; }
  const Eigen::Matrix2Xd& desiredPixels() const { return uv_star_; }
  /// A new run (or stage) starting at loop cycle `start_cycle`.
  void reset(long start_cycle);

  /// Step 1 at a frame: the pixel tolerance (used alone, without feature_error). Returns
  /// {Converged, Ok} when it holds (for hold_s; not with run_full_time), else no decision.
  std::optional<StopDecision> beforeControl(const Measurements& m);
  /// Steps 2-3 at a frame: the law's status, the feature-error tolerance, divergence, the frame
  /// budget. `error_norm`: the controller's |e| (ignored unless law == Ok). Returns, in this order
  ///   {runStatusFor(law), law}  law is not Ok: FeatureLost, JointLimit, WorkspaceLimit, Failed,
  ///                             StaleImage, DeadlineMissed or RobotSilent (core/status.hpp)
  ///   {Failed, NotFinite}       feature_error is set and error_norm is not finite
  ///   {Converged, Ok}           the tolerances hold (for hold_s; not with run_full_time)
  ///   {Diverged, Ok}            |e| above divergence_error, or a depth beyond max_depth_m
  ///   {MaxIterations, Ok}       the frame budget is used up (frame index >= max_iterations)
  /// or no decision.
  std::optional<StopDecision> afterControl(const Measurements& m, StepStatus law, double error_norm);
  /// At every cycle (after the frame's checks): the time budget. Returns {MaxIterations, Ok} when
  /// max_time_s is used up ({Converged, Ok} instead with run_full_time when converged then), else
  /// no decision.
  std::optional<StopDecision> atCycle(long cycle);

  /// Largest pixel distance of a measured point to its desired pixel (NaN if a point is missing
  /// or no desired pixels are set).
  double maxPixelError(const Measurements& m) const;
  /// Whether the tolerances hold now (with hold_s), and since when (capture time, NaN if never).
  bool convergedNow() const { return converged_now_; }
  double firstConvergedTime() const { return first_converged_; }
  /// Frames seen since reset().
  long frames() const { return frames_; }
  const StopRule& rule() const { return rule_; }
  long maxCycles() const { return max_cycles_; }

 private:
  void holdUpdate(double t, bool below);
  StopRule rule_;
  double period_s_ = 1.0;
  long start_cycle_ = 0;
  long max_cycles_ = std::numeric_limits<long>::max();
  Eigen::Matrix2Xd uv_star_;
  long frames_ = 0;
  double below_since_ = -1.0;
  bool converged_now_ = false;
  double first_converged_ = kNaN;
};

}  // namespace vservo
