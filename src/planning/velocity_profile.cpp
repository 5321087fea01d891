#include "vservo/planning/velocity_profile.hpp"

#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
}

ProfileShape profileShapeFromString(std::string_view name) {
  if (name == "half_sine") return ProfileShape::HalfSine;
  if (name == "trapezoid") return ProfileShape::Trapezoid;
  if (name == "minimum_jerk") return ProfileShape::MinimumJerk;
  throw InvalidArgument("profile shape: '" + std::string(name) +
                        "' is not one of half_sine, trapezoid, minimum_jerk");
}

std::string VelocityProfile::validate() const {
  if (!std::isfinite(t_f) || t_f <= 0.0) return "t_f: must be a finite number > 0 (s)";
  if (shape == ProfileShape::Trapezoid &&
      (!std::isfinite(ramp_fraction) || ramp_fraction <= 0.0 || ramp_fraction > 0.5))
    return "ramp_fraction: must be in (0, 0.5]";
  return {};
}

double VelocityProfile::value(double t) const {
  if (!(t > 0.0) || !(t < t_f)) return 0.0;
  const double tau = t / t_f;
  switch (shape) {
    case ProfileShape::HalfSine: return std::sin(kPi * tau);
    case ProfileShape::Trapezoid: {
      const double r = ramp_fraction;
      if (tau < r) return tau / r;
      if (tau > 1.0 - r) return (1.0 - tau) / r;
      return 1.0;
    }
    case ProfileShape::MinimumJerk: {
      const double q = tau * (1.0 - tau);
      return 16.0 * q * q;
    }
  }
  return 0.0;
}

double VelocityProfile::integral(double t) const {
  if (!(t > 0.0)) return 0.0;
  const double tau = t >= t_f ? 1.0 : t / t_f;
  switch (shape) {
    case ProfileShape::HalfSine: return t_f / kPi * (1.0 - std::cos(kPi * tau));
    case ProfileShape::Trapezoid: {
      const double r = ramp_fraction;
      if (tau <= r) return t_f * 0.5 * tau * tau / r;
      if (tau <= 1.0 - r) return t_f * (tau - 0.5 * r);
      const double rem = 1.0 - tau;  // time left, in units of t_f
      return t_f * ((1.0 - r) - 0.5 * rem * rem / r);
    }
    case ProfileShape::MinimumJerk: {
      const double t3 = tau * tau * tau;
      return (8.0 / 15.0) * t_f * t3 * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    }
  }
  return 0.0;
}

double VelocityProfile::rate(double t) const {
  if (!(t >= 0.0) || !(t < t_f)) return 0.0;
  const double tau = t / t_f;
  switch (shape) {
    case ProfileShape::HalfSine: return kPi / t_f * std::cos(kPi * tau);
    case ProfileShape::Trapezoid: {
      const double r = ramp_fraction;
      if (tau < r) return 1.0 / (r * t_f);
      if (tau >= 1.0 - r) return -1.0 / (r * t_f);
      return 0.0;
    }
    case ProfileShape::MinimumJerk:
      // d/dt 16 tau^2 (1 - tau)^2 = 32 tau (1 - tau)(1 - 2 tau) / t_f
      return 32.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / t_f;
  }
  return 0.0;
}

}  // namespace vservo
