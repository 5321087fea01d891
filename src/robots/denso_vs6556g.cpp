#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

SerialArmParameters densoVs6556gParameters() {
  SerialArmParameters p;
  p.name = "denso_vs6556g";
  //               offset     d      a      alpha     q_min        q_max       qdot_max
  p.joints = {{0.0, 0.335, 0.075, -kPi / 2, -170 * kRadPerDeg, 170 * kRadPerDeg, 262.5 * kRadPerDeg},
              {-kPi / 2, 0.0, 0.270, 0.0, -100 * kRadPerDeg, 135 * kRadPerDeg, 240 * kRadPerDeg},
              {0.0, 0.0, 0.090, -kPi / 2, -119 * kRadPerDeg, 166 * kRadPerDeg, 300 * kRadPerDeg},
              {0.0, 0.295, 0.0, kPi / 2, -190 * kRadPerDeg, 190 * kRadPerDeg, 300 * kRadPerDeg},
              {0.0, 0.0, 0.0, -kPi / 2, -120 * kRadPerDeg, 120 * kRadPerDeg, 300 * kRadPerDeg},
              {0.0, 0.080, 0.0, 0.0, -360 * kRadPerDeg, 360 * kRadPerDeg, 480 * kRadPerDeg}};
  return p;
}

SerialArm densoVs6556g() { return SerialArm(densoVs6556gParameters()); }

}  // namespace vservo
