// Uses the installed library: one IBVS control step on a square, checked against a known sign.
#include <cstdio>

#include <vservo/control/ibvs.hpp>
#include <vservo/geometry/camera.hpp>
#include <vservo/version.hpp>

int main() {
  using namespace vservo;
  PointIbvsSettings settings;
  settings.lambda = 1.0;
  PointIbvs ibvs(settings, 4);
  Eigen::Matrix2Xd s_star(2, 4), s(2, 4);
  s_star << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  s = s_star.array() + 0.02;  // every point shifted right and down
  ibvs.setDesired(s_star, Eigen::VectorXd::Constant(4, 1.0));
  Twist v;
  if (ibvs.step(s, Eigen::VectorXd::Constant(4, 1.0), v) != StepStatus::Ok) return 1;
  // The image must move left/up, so the camera moves right/down (+x, +y) in its own frame.
  std::printf("vservo %s consumer: v = %.4f %.4f %.4f\n", std::string(kVersion).c_str(), v(0), v(1), v(2));
  return (v(0) > 0 && v(1) > 0) ? 0 : 1;
}
