// vservo/control/gain.hpp - the gain lambda of a law v = -lambda(x) x, constant or adaptive as
// ViSP's vpAdaptiveGain.
//
//   lambda(x) = (lambda_0 - lambda_inf) exp(-slope_0 x / (lambda_0 - lambda_inf)) + lambda_inf
// with x >= 0 the infinity norm of x = J^+ e (what vpServo::computeControlLaw passes to its
// gain): lambda(0) = lambda_0, lambda(inf) = lambda_inf, and slope_0 the magnitude of the
// (negative) slope at 0, d lambda/dx (0) = -slope_0 (ViSP's `slope_at_zero`, same sign
// convention). A large error gets the small gain lambda_inf (no velocity peak at the start), a
// small one the large gain lambda_0 (fast convergence at the end). Units: lambda in 1/s, slope_0
// in 1/s per unit of x (x mixes m/s and rad/s as J^+ e does). AdaptiveGain::constant(l) is the
// fixed gain (lambda_0 = lambda_inf = l). Every law of vservo takes one (PointIbvsSettings::
// adaptive, TaskSettings, PbvsSettings, TwoHalfDSettings).
//
// The continuous variant (SmoothStart, ViSP's vpServo::computeControlLaw(t) with vpServo::setMu):
//   cV(t) = -lambda(|x|_inf) x + lambda(|x|_inf) x(t0) exp(-mu (t - t0)),      x = L^+ e,
// with x(t0) the law's x at its first step (time t0, s) and mu in 1/s. The first command is zero
// and the velocity grows smoothly instead of jumping to -lambda x(t0) at the start. Where L L^+ is
// the identity and constant (a PBVS translation with no rotation), the error follows
//   e(t) = e(t0) (lambda exp(-mu (t - t0)) - mu exp(-lambda (t - t0))) / (lambda - mu)
// (lambda != mu; e(t0) (1 + lambda (t - t0)) exp(-lambda (t - t0)) when equal): zero slope at t0.
// The controllers of control/point_controllers.hpp and control/pose_controllers.hpp take it
// (setSmoothStart), applied before the velocity saturation.
#pragma once

#include <cmath>
#include <string>

#include "vservo/core/format.hpp"
#include "vservo/core/types.hpp"

namespace vservo {

struct AdaptiveGain {
  double lambda_0 = 0.5;    ///< gain at x = 0 (1/s)
  double lambda_inf = 0.5;  ///< gain as x -> infinity (1/s)
  double slope_0 = 0.0;     ///< -d lambda / dx at x = 0 (> 0 when adaptive)

  static AdaptiveGain constant(double lambda) { return {lambda, lambda, 0.0}; }
  /// vpAdaptiveGain::initStandard(gain_at_zero, gain_at_infinity, slope_at_zero).
  static AdaptiveGain adaptive(double at_zero, double at_infinity, double slope_at_zero) {
    return {at_zero, at_infinity, slope_at_zero};
  }
  bool isConstant() const { return lambda_0 == lambda_inf; }

  /// lambda(x) for x >= 0, in 1/s (vpAdaptiveGain::value).
  double operator()(double x) const {
    const double a = lambda_0 - lambda_inf;
    if (a == 0.0) return lambda_inf;
    return a * std::exp(-(slope_0 / a) * x) + lambda_inf;
  }

  /// Empty when valid, otherwise "field: reason". Refused: a non-finite or non-positive
  /// lambda_0 or lambda_inf; lambda_0 < lambda_inf (the gain would grow with the error and, with
  /// ViSP's formula, turn negative); an adaptive gain (lambda_0 > lambda_inf) without a slope > 0
  /// (it would be the constant lambda_0); a negative or non-finite slope.
  std::string validate() const {
    if (!std::isfinite(lambda_0) || lambda_0 <= 0.0)
      return "lambda_0: must be a finite number > 0 (1/s), not " + formatNumber(lambda_0);
    if (!std::isfinite(lambda_inf) || lambda_inf <= 0.0)
      return "lambda_inf: must be a finite number > 0 (1/s), not " + formatNumber(lambda_inf);
    if (!std::isfinite(slope_0) || slope_0 < 0.0)
      return "slope_0: must be a finite number >= 0, not " + formatNumber(slope_0);
    if (lambda_0 < lambda_inf)
      return "lambda_0: must be >= lambda_inf (" + formatNumber(lambda_inf) + "), not " + formatNumber(lambda_0) +
             ": the gain at zero error is the larger one";
    if (lambda_0 > lambda_inf && slope_0 <= 0.0)
      return "slope_0: must be > 0 when lambda_0 > lambda_inf (with 0 the gain is the constant lambda_0)";
    return {};
  }
};

/// The continuous variant's setting: mu (1/s), 0 for off (the plain law).
struct SmoothStart {
  double mu = 0.0;
  bool enabled() const { return mu > 0.0; }
  /// Empty when valid, otherwise "mu: reason" (a negative or non-finite mu).
  std::string validate() const {
    if (!std::isfinite(mu) || mu < 0.0) return "mu: must be a finite number >= 0 (1/s; 0: off), not " + formatNumber(mu);
    return {};
  }
};

/// The state of the continuous variant over a run: x(t0) and t0. Preallocated, no allocation.
class SmoothStartState {
 public:
  /// Forgets x(t0): the next apply() is the first step of a run.
  void reset() { started_ = false; }
  bool started() const { return started_; }
  /// Adds lambda x(t0) exp(-mu (t_s - t0)) to a law's command cV = -lambda x of time t_s (s),
  /// with lambda > 0 the gain that step used. At the first step after reset() it records
  /// x(t0) = -cV / lambda and t0 = t_s, and the command becomes exactly zero. Nothing when
  /// `s` is off.
  void apply(const SmoothStart& s, double lambda, double t_s, Twist& cV) {
    if (!s.enabled()) return;
    if (!started_) {
      started_ = true;
      t0_ = t_s;
      lambda0_ = lambda;
      cV0_ = cV;  // -lambda0 x(t0)
    }
    // lambda x(t0) = -(lambda / lambda0) cV0: exactly -cV0 at t0 (ratio 1, exp(0) = 1).
    cV -= (lambda / lambda0_) * std::exp(-s.mu * (t_s - t0_)) * cV0_;
  }

 private:
  bool started_ = false;
  double t0_ = 0.0;
  double lambda0_ = 1.0;
  Twist cV0_ = Twist::Zero();
};

}  // namespace vservo
