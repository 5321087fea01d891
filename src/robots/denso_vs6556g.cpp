#include "vservo/robots/denso_vs6556g.hpp"

#include <numbers>

namespace vservo {

SerialArmParameters densoVs6556gParameters() {
  constexpr double pi = std::numbers::pi;
  constexpr double deg = pi / 180.0;
  SerialArmParameters p;
  p.name = "denso_vs6556g";
  //               offset     d      a      alpha     q_min        q_max       qdot_max
  p.joints = {{0.0, 0.335, 0.075, -pi / 2, -170 * deg, 170 * deg, 262.5 * deg},
              {-pi / 2, 0.0, 0.270, 0.0, -100 * deg, 135 * deg, 240 * deg},
              {0.0, 0.0, 0.090, -pi / 2, -119 * deg, 166 * deg, 300 * deg},
              {0.0, 0.295, 0.0, pi / 2, -190 * deg, 190 * deg, 300 * deg},
              {0.0, 0.0, 0.0, -pi / 2, -120 * deg, 120 * deg, 300 * deg},
              {0.0, 0.080, 0.0, 0.0, -360 * deg, 360 * deg, 480 * deg}};
  return p;
}

SerialArm densoVs6556g() { return SerialArm(densoVs6556gParameters()); }

}  // namespace vservo
