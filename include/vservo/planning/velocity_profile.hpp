// vservo/planning/velocity_profile.hpp - time profiles that scale a planned camera twist
// (Keshmiri & Xie eqs 12-13).
//
// A stage plays V(t) = v_m f(t) for 0 <= t <= t_f: v_m is the peak twist (m/s, rad/s, camera
// frame) and f is a dimensionless shape with f(0) = f(t_f) = 0 and max f = f(t_f / 2) = 1.
// Because every twist component is scaled by the same f, the twist keeps one direction in the
// (moving) camera frame and the camera displacement over [0, t] is exactly exp(v_m F(t)) with
// F(t) = int_0^t f (seconds); see planner.hpp.
// Units: t and t_f in seconds; f dimensionless; F in seconds; f' in 1/s.
//
// Shapes (tau = t / t_f):
//   HalfSine     f = sin(pi tau)                                   (the paper, eq 13)
//                F = t_f / pi (1 - cos(pi tau)),  F(t_f) = 2 t_f / pi
//   Trapezoid    linear ramp up over [0, r t_f], flat at 1, linear ramp down over
//                [(1 - r) t_f, t_f]; r = ramp_fraction in (0, 0.5]; F(t_f) = (1 - r) t_f
//   MinimumJerk  f = 16 tau^2 (1 - tau)^2, the velocity of the quintic minimum-jerk motion
//                10 tau^3 - 15 tau^4 + 6 tau^5 scaled to peak 1; zero acceleration at both ends;
//                F = (8/15) t_f (10 tau^3 - 15 tau^4 + 6 tau^5),  F(t_f) = 8 t_f / 15
// Outside [0, t_f]: f = f' = 0, F(t < 0) = 0, F(t > t_f) = F(t_f).
#pragma once

#include <string>
#include <string_view>

namespace vservo {

enum class ProfileShape { HalfSine, Trapezoid, MinimumJerk };

/// "half_sine", "trapezoid", "minimum_jerk".
constexpr std::string_view toString(ProfileShape v) {
  switch (v) {
    case ProfileShape::HalfSine: return "half_sine";
    case ProfileShape::Trapezoid: return "trapezoid";
    case ProfileShape::MinimumJerk: return "minimum_jerk";
  }
  return "half_sine";
}
/// Inverse of toString; throws InvalidArgument naming the accepted values.
ProfileShape profileShapeFromString(std::string_view name);

/// Immutable description of a profile; validate() once, then evaluate freely (allocation-free).
struct VelocityProfile {
  ProfileShape shape = ProfileShape::HalfSine;
  double t_f = 10.0;            ///< duration, s (> 0)
  double ramp_fraction = 0.25;  ///< Trapezoid only: share of t_f spent on each ramp, (0, 0.5]

  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;

  /// f(t), dimensionless, peak 1.
  double value(double t) const;
  /// F(t) = int_0^t f(tau) dtau, seconds.
  double integral(double t) const;
  /// f'(t), 1/s (one-sided at the trapezoid's corners: the right derivative).
  double rate(double t) const;
  /// F(t_f), seconds: the displacement per unit peak velocity.
  double area() const { return integral(t_f); }
};

}  // namespace vservo
