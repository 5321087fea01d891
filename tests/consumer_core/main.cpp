// A core-only user: the servo loop, a controller and a robot of their own, with no OpenCV header on the
// include path and no OpenCV, JSON, YAML or IPOPT header included (the checks below fail the build).
#include <cstdio>

#include <vservo/control/point_controllers.hpp>
#include <vservo/geometry/camera.hpp>
#include <vservo/geometry/se3.hpp>
#include <vservo/loop/servo_loop.hpp>
#include <vservo/robots/denso_vs6556g.hpp>

// OpenCV lives in /usr/include/opencv4, off the default include path: only the package could have
// added it. nlohmann_json and IPOPT sit on the system path, so for them check that no vservo header
// included them (their include guards / version macros).
#if __has_include(<opencv2/core.hpp>)
#error "OpenCV headers are reachable from a core-only consumer"
#endif
#ifdef CV_VERSION
#error "a core header included OpenCV"
#endif
#ifdef NLOHMANN_JSON_VERSION_MAJOR
#error "a core header included nlohmann_json"
#endif
#ifdef __IPTNLP_HPP__
#error "a core header included IPOPT"
#endif
#ifdef YAML_CPP_API
#error "a core header included yaml-cpp"
#endif

int main() {
  using namespace vservo;
  const SerialArm arm = densoVs6556g();
  const JointVector q = jointsFromDegrees({0, -30, 100, 0, 20, 0});
  JointVector q_back;
  if (arm.ikNearest(arm.fk(q), q, q_back) != IkStatus::Ok || (q_back - q).cwiseAbs().maxCoeff() > 1e-9) return 1;
  PointIbvsSettings settings;
  PointIbvsController ibvs(settings, 4);
  std::printf("core-only consumer: %s, IK round trip ok\n", std::string(ibvs.name()).c_str());
  return 0;
}
