// The PBVS controller (control/pose_controllers.hpp) in the one servo loop on the free camera:
// both errors converge, the camera's path (c*Mc) or the target's path in the camera (cMo) is the
// straight one, the twist is held between frames, and a robot without a camera pose stops the run.
#include <gtest/gtest.h>

#include <vector>

#include "vservo/control/pose_controllers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/simulation/point_camera.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

const CameraIntrinsics kTaskCam{800, 800, 320, 240, 640, 480};

Eigen::Matrix3Xd targetSquare() {
  Eigen::Matrix3Xd P(3, 4);
  P << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  return P;
}

struct PathRecorder final : LoopObserver {
  std::vector<Vector3d> camera, target;  // bMc's origin; c t_o
  const Pose* bMo = nullptr;
  void onCycle(const CycleInfo& c) override {
    if (!c.robot || !c.robot->has_camera_pose) return;
    camera.push_back(c.robot->bMc.translation());
    target.push_back((c.robot->bMc.inverse() * *bMo).translation());
  }
};

double straightness(const std::vector<Vector3d>& path) {
  const Vector3d a = path.front(), b = path.back(), d = (b - a).normalized();
  double worst = 0.0;
  for (const Vector3d& p : path) worst = std::max(worst, ((p - a) - (p - a).dot(d) * d).norm());
  return worst / (b - a).norm();
}

}  // namespace

TEST(PbvsLoop, BothErrorsConvergeOnTheFreeCameraWithTheirStraightPath) {
  const Pose bMo = Pose::Identity();  // the target at the base frame's origin
  const Pose cMo0 = poseFromTranslationRotationVector({0.08, -0.05, 1.0}, Vector3d(10, -10, 40) * kRadPerDeg);
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero());
  for (PbvsError err : {PbvsError::CdMc, PbvsError::CMo}) {
    FreeCameraRobot robot(bMo * cMo0.inverse(), 0.001);
    PointCameraSettings cs;
    cs.camera = kTaskCam;
    PointCamera camera(cs, targetSquare(), [&] { return robot.bMc(); });
    PassThroughExtractor ex(4, 0);
    PbvsSettings law;
    law.error = err;
    law.gain = AdaptiveGain::constant(1.0);
    PbvsController pbvs(law, bMo);
    pbvs.setDesired(cdMo);
    ServoLoop loop(robot, camera, ex);
    PathRecorder rec;
    rec.bMo = &bMo;
    LoopRun run;
    run.controller = &pbvs;
    run.observer = &rec;
    run.stop.feature_error = 1e-5;
    run.stop.max_time_s = 30.0;
    const LoopResult r = loop.run(run);
    EXPECT_EQ(r.status, RunStatus::Converged) << toString(err);
    EXPECT_LT(pbvs.errorNorm(), 1e-5);
    const Pose cMo = robot.bMc().inverse() * bMo;
    EXPECT_LT((cMo.matrix() - cdMo.matrix()).cwiseAbs().maxCoeff(), 1e-4) << toString(err);
    const double cam = straightness(rec.camera), tgt = straightness(rec.target);
    if (err == PbvsError::CdMc) {
      EXPECT_LT(cam, 1e-3);
      EXPECT_GT(tgt, 1e-2);
    } else {
      EXPECT_LT(tgt, 1e-3);
      EXPECT_GT(cam, 1e-2);
    }
  }
}

TEST(PbvsLoop, NoCameraPoseIsNotFiniteAndHoldsBetweenFrames) {
  PbvsController pbvs({}, Pose::Identity());
  pbvs.setDesired(poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero()));
  Measurements m;
  RobotState state;  // no camera pose
  ControlInput in;
  in.measurements = &m;
  in.robot = &state;
  Command c;
  EXPECT_EQ(pbvs.update(in, c), StepStatus::NotFinite);
  EXPECT_TRUE(c.value.isZero());
  state.has_camera_pose = true;
  state.bMc = poseFromTranslationRotationVector({0.1, 0.0, -1.0}, Vector3d(0, 0.2, 0));
  EXPECT_EQ(pbvs.update(in, c), StepStatus::Ok);
  const Twist at_frame = c.value;
  EXPECT_FALSE(at_frame.isZero());
  in.measurements = nullptr;  // no frame: the same twist
  state.bMc = Pose::Identity();
  EXPECT_EQ(pbvs.update(in, c), StepStatus::Ok);
  EXPECT_EQ(Twist(c.value), at_frame);
  Pose scaled = Pose::Identity();
  scaled.linear() *= 2.0;
  EXPECT_THROW(PbvsController({}, scaled), InvalidArgument);
}
