// vservo/core/units.hpp - the project's one set of unit and special-value constants.
//
// Convention: SI inside (metres, radians, seconds; frames as in core/types.hpp). Degrees and
// millimetres exist only at the boundary: a scenario file's field named *_deg is converted with
// kRadPerDeg where it is read, a report or file column named *_deg is converted with kDegPerRad
// where it is written, and nothing in between holds degrees.
//
// The names say the direction: `x_deg * kRadPerDeg` is radians, `x_rad * kDegPerRad` degrees.
// No source file defines its own pi, degree factor, NaN or infinity (CTest `units_constants`,
// tests/check_units.py, fails naming the file and line). Numbers in messages and text files are
// formatted by formatNumber (core/format.hpp).
#pragma once

#include <limits>
#include <numbers>

namespace vservo {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
/// Radians per degree (pi / 180): `angle_deg * kRadPerDeg` is in radians.
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
/// Degrees per radian (180 / pi): `angle_rad * kDegPerRad` is in degrees.
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;
/// Quiet NaN: "no value" (not measured, not solved, not applicable).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace vservo
