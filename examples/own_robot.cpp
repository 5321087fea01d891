// Plugging your own robot and camera into vservo's servo loop (docs/tutorial.md, step 3;
// docs/architecture.md).
//
// MyRobot stands in for a driver (ur_rtde, franky, an rclpy node...): it takes camera twists and
// here just integrates them. MyCamera stands in for a camera whose features you measure yourself:
// it sees four target points. The control law is vservo's point IBVS; the loop and the stop rule
// are vservo's. Frames: the robot's base b is the world here and the target points wP are in it;
// bMc is the camera pose in the base (what every Robot reports); twists are in the camera frame
// (m/s, rad/s). Build: see examples/CMakeLists.txt.
#include <cstdio>

#include <vservo/control/point_controllers.hpp>
#include <vservo/geometry/camera.hpp>
#include <vservo/geometry/se3.hpp>
#include <vservo/loop/servo_loop.hpp>

using namespace vservo;

// ---- your robot: accept a camera twist per period, report the camera pose, stop on request ----
class MyRobot final : public Robot {
 public:
  explicit MyRobot(const Pose& bMc) : bMc_(bMc) {}
  std::string_view name() const override { return "my_robot"; }
  CommandKinds accepts() const override { return {CommandKind::CameraTwist}; }
  double period_s() const override { return 0.01; }  // 100 Hz
  StepStatus send(const Command& c) override {
    if (c.kind != CommandKind::CameraTwist || !c.sizeValid()) return StepStatus::InvalidInput;
    if (!c.allFinite()) return StepStatus::NotFinite;
    bMc_ = integrateBodyTwist(bMc_, c.twist(), period_s());  // a driver would transmit c.twist()
    return StepStatus::Ok;
  }
  StepStatus state(RobotState& s) override {
    s.has_camera_pose = true;
    s.bMc = bMc_;
    return StepStatus::Ok;
  }
  void stop() override {}  // a driver would send a zero twist
  Pose bMc_;
};

// ---- your camera: a frame per cycle with the four points' pixels and normalised coordinates ----
class MyCamera final : public CameraSource {
 public:
  MyCamera(const CameraIntrinsics& k, const Eigen::Matrix3Xd& wP, const MyRobot& r) : k_(k), wP_(wP), r_(r) {}
  std::string_view name() const override { return "my_camera"; }
  FrameStatus grab(const FrameRequest& req, Frame& f) override {
    f.has_features = true;
    f.features.resize(4, 0);  // (a real source would size once; fine for an example)
    f.capture_time_s = req.time_s;
    for (int i = 0; i < 4; ++i) {
      const Projection p = project(k_, r_.bMc_.inverse() * Vector3d(wP_.col(i)));
      f.features.uv.col(i) = p.uv;
      f.features.xy.col(i) = p.xy;
      f.features.depth_m(i) = p.Z;
      f.features.point_status[i] = p.visibility == Visibility::InView ? FeatureStatus::Ok : FeatureStatus::OutOfView;
    }
    return FrameStatus::New;
  }
  CameraIntrinsics k_;
  Eigen::Matrix3Xd wP_;
  const MyRobot& r_;
};

int main() {
  const CameraIntrinsics k{800, 800, 320, 240, 640, 480};
  Eigen::Matrix3Xd wP(3, 4);
  wP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;  // a 20 cm square in z = 0
  MyRobot robot(poseFromTranslationRotationVector({0.05, -0.03, -0.8}, {0.1, -0.1, 0.3}));
  MyCamera camera(k, wP, robot);
  PassThroughExtractor features(4, 0);

  // Desired: the camera 0.6 m in front of the square, looking at it.
  const Pose cdMw = poseFromTranslationRotationVector({0, 0, 0.6}, {0, 0, 0});
  Eigen::Matrix2Xd xy_star(2, 4);
  Eigen::VectorXd Z_star(4);
  for (int i = 0; i < 4; ++i) {
    const Projection p = project(k, cdMw * Vector3d(wP.col(i)));
    xy_star.col(i) = p.xy;
    Z_star(i) = p.Z;
  }
  PointIbvsSettings law;
  law.lambda = 1.0;
  // Depths: the default DepthSource::Measured reads Measurements::depth_m, which MyCamera fills
  // in. A real camera measures no depth: give PointDepthSettings{DepthSource::Desired} (or
  // Constant) instead, else the first frame ends the run with not_finite (control/point_depth.hpp).
  PointIbvsController ibvs(law, 4);
  ibvs.setDesired(xy_star, Z_star);

  ServoLoop loop(robot, camera, features);
  LoopRun run;
  run.controller = &ibvs;
  run.stop.feature_error = 1e-6;  // |s - s*| of the normalised points
  run.stop.max_time_s = 20.0;
  const LoopResult r = loop.run(run);
  std::printf("%s after %ld cycles (%.2f s), |e| = %.2e\n", std::string(toString(r.status)).c_str(), r.cycles,
              r.time_s, ibvs.errorNorm());
  return r.status == RunStatus::Converged ? 0 : 1;
}
