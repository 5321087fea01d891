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

TEST(TwoHalfDLoop, FromTheHomographyOfTheSquareConvergesOnTheFreeCamera) {
  const Pose bMo = Pose::Identity();
  const Pose cMo0 = poseFromTranslationRotationVector({0.08, -0.05, 1.0}, Vector3d(10, -10, 40) * kRadPerDeg);
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero());
  const Eigen::Matrix3Xd oP = targetSquare();
  Eigen::Matrix2Xd xy_star(2, 4);
  for (int i = 0; i < 4; ++i) {
    const Vector3d P = cdMo * Vector3d(oP.col(i));
    xy_star.col(i) = P.head<2>() / P.z();
  }
  FreeCameraRobot robot(bMo * cMo0.inverse(), 0.01);
  PointCameraSettings cs;
  cs.camera = kTaskCam;
  PointCamera camera(cs, oP, [&] { return robot.bMc(); });
  PassThroughExtractor ex(4, 0);
  TwoHalfDSettings law;
  law.gain = AdaptiveGain::constant(1.0);
  // n* = (0, 0, 1): the goal faces the target; Z* of the reference point 10 % off (an estimate)
  TwoHalfDController ctl(law, 4, 0, Vector3d::UnitZ());
  ctl.setDesired(xy_star, 1.1 * (cdMo * Vector3d(oP.col(0))).z());
  ServoLoop loop(robot, camera, ex);
  LoopRun run;
  run.controller = &ctl;
  run.stop.feature_error = 1e-6;
  run.stop.max_time_s = 30.0;
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Converged);
  const Pose cMo = robot.bMc().inverse() * bMo;
  EXPECT_LT((cMo.matrix() - cdMo.matrix()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(ctl.pointCount(), 4);
  // bad setup
  EXPECT_THROW(TwoHalfDController(law, 4, 4, Vector3d::UnitZ()), InvalidArgument);
  EXPECT_THROW(TwoHalfDController(law, 4, 0, Vector3d::Zero()), InvalidArgument);
  EXPECT_THROW(TwoHalfDController(law, 3, 0, Vector3d::UnitZ()), InvalidArgument);
  Eigen::Matrix2Xd collinear(2, 4);
  collinear << 0.0, 0.1, 0.2, 0.3, 0.0, 0.1, 0.2, 0.3;
  EXPECT_THROW(ctl.setDesired(collinear, 0.6), InvalidArgument);
  // a lost point
  Measurements m(4, 0);
  m.xy = xy_star;
  ControlInput in;
  in.measurements = &m;
  Command c;
  EXPECT_EQ(ctl.update(in, c), StepStatus::FeatureLost);
  EXPECT_TRUE(c.value.isZero());
  for (auto& s : m.point_status) s = FeatureStatus::Ok;
  EXPECT_EQ(ctl.update(in, c), StepStatus::Ok);
}
