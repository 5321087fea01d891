// vservo/core/format.hpp - numbers in messages: as short as they can be and still exact enough.
//
// formatNumber(20.0) is "20", formatNumber(654.85) "654.85", formatNumber(0.1 + 0.2) "0.3"
// (%g with `significant` digits: no trailing zeros, no "20.000000"); NaN and infinities are
// "nan", "inf", "-inf"; -0 is "0". For messages and text files, never for numbers read back
// exactly (those use %.17g).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace vservo {

inline std::string formatNumber(double v, int significant = 6) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0.0) return "0";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", significant < 1 ? 1 : (significant > 17 ? 17 : significant), v);
  return buf;
}

/// formatNumber with a unit: "654.85 px", "12.1 s".
inline std::string formatNumber(double v, const char* unit, int significant = 6) {
  return formatNumber(v, significant) + " " + unit;
}

}  // namespace vservo
