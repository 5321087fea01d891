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

TEST(TwoHalfDLoop, FromTheRobotPoseConvergesAndGivesTheTwistOfTheHomographyController) {
  const Pose bMo = Pose::Identity();
  const Pose cMo0 = poseFromTranslationRotationVector({0.08, -0.05, 1.0}, Vector3d(10, -10, 40) * kRadPerDeg);
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero());
  const Eigen::Matrix3Xd oP = targetSquare();
  Eigen::Matrix2Xd xy_star(2, 4);
  for (int i = 0; i < 4; ++i) {
    const Vector3d P = cdMo * Vector3d(oP.col(i));
    xy_star.col(i) = P.head<2>() / P.z();
  }
  TwoHalfDSettings law;
  law.gain = AdaptiveGain::constant(1.0);
  TwoHalfDPoseController pose_ctl(law, bMo, cdMo, Vector3d(oP.col(0)));
  // The same law from the homography with the exact Z*: the same twist at the start.
  TwoHalfDController h_ctl(law, 4, 0, Vector3d::UnitZ());
  h_ctl.setDesired(xy_star, (cdMo * Vector3d(oP.col(0))).z());
  Measurements m(4, 0);
  for (int i = 0; i < 4; ++i) {
    const Vector3d P = cMo0 * Vector3d(oP.col(i));
    m.xy.col(i) = P.head<2>() / P.z();
    m.point_status[static_cast<std::size_t>(i)] = FeatureStatus::Ok;
  }
  RobotState state;
  state.has_camera_pose = true;
  state.bMc = bMo * cMo0.inverse();
  ControlInput in;
  in.measurements = &m;
  in.robot = &state;
  Command a, b;
  ASSERT_EQ(pose_ctl.update(in, a), StepStatus::Ok);
  ASSERT_EQ(h_ctl.update(in, b), StepStatus::Ok);
  EXPECT_LT((a.value - b.value).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(a.value.norm(), 1e-2);
  // No camera pose: not_finite and a zero twist.
  RobotState none;
  in.robot = &none;
  EXPECT_EQ(pose_ctl.update(in, a), StepStatus::NotFinite);
  EXPECT_TRUE(a.value.isZero());

  FreeCameraRobot robot(bMo * cMo0.inverse(), 0.01);
  PointCameraSettings cs;
  cs.camera = kTaskCam;
  PointCamera camera(cs, oP, [&] { return robot.bMc(); });
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  LoopRun run;
  run.controller = &pose_ctl;
  run.stop.feature_error = 1e-6;
  run.stop.max_time_s = 30.0;
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Converged);
  const Pose cMo = robot.bMc().inverse() * bMo;
  EXPECT_LT((cMo.matrix() - cdMo.matrix()).cwiseAbs().maxCoeff(), 1e-5);
  // bad setup: the reference point behind the desired camera, a rotation that is not one
  EXPECT_THROW(TwoHalfDPoseController(law, bMo, cdMo, Vector3d(0, 0, -1.0)), InvalidArgument);
  Pose scaled = Pose::Identity();
  scaled.linear() *= 2.0;
  EXPECT_THROW(TwoHalfDPoseController(law, scaled, cdMo, Vector3d(oP.col(0))), InvalidArgument);
}

TEST(SmoothStart, FirstCommandIsExactlyZeroThenTheViSPTermIsAdded) {
  SmoothStart s;
  s.mu = 4.0;
  SmoothStartState st;
  Twist cV0;
  cV0 << 0.3, -0.2, 0.1, 0.05, -0.04, 0.7;
  Twist cV = cV0;
  st.apply(s, 0.8, 2.0, cV);  // the first step, at t0 = 2 s
  EXPECT_TRUE(cV.isZero(0.0));
  // Later: cV - (lambda / lambda0) exp(-mu (t - t0)) cV0 = -lambda x + lambda x0 exp(-mu (t - t0)).
  Twist later;
  later << -0.1, 0.2, 0.0, 0.01, 0.02, -0.3;
  cV = later;
  st.apply(s, 1.6, 2.25, cV);
  const Twist expected = later - 2.0 * std::exp(-4.0 * 0.25) * cV0;
  EXPECT_LT((cV - expected).cwiseAbs().maxCoeff(), 1e-15);
  // Off (mu = 0): the law's command unchanged; reset(): the next step is a first step again.
  SmoothStartState off;
  cV = later;
  off.apply(SmoothStart{}, 1.0, 0.0, cV);
  EXPECT_EQ(cV, later);
  st.reset();
  cV = later;
  st.apply(s, 1.0, 5.0, cV);
  EXPECT_TRUE(cV.isZero(0.0));
  EXPECT_FALSE(SmoothStart{-1.0}.validate().empty());
  EXPECT_FALSE(SmoothStart{kNaN}.validate().empty());
  EXPECT_TRUE(SmoothStart{0.0}.validate().empty());
}

TEST(SmoothStart, PbvsTranslationFollowsTheClosedFormWithZeroInitialSlope) {
  // A pure translation (no rotation): L L^+ = I and constant, so the continuous law gives
  // e(t) = e0 (lambda exp(-mu t) - mu exp(-lambda t)) / (lambda - mu). 1 ms steps.
  const double lambda = 1.0, mu = 4.0, dt = 1e-3;
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero());
  Pose bMc = poseFromTranslationRotationVector({0.1, -0.05, 1.0}, Vector3d::Zero()).inverse();
  PbvsSettings law;
  law.gain = AdaptiveGain::constant(lambda);
  PbvsController pbvs(law, Pose::Identity());
  pbvs.setDesired(cdMo);
  pbvs.setSmoothStart(SmoothStart{mu});
  Measurements m;
  RobotState state;
  state.has_camera_pose = true;
  ControlInput in;
  in.measurements = &m;
  in.robot = &state;
  pbvs.start(in);
  Command c;
  Vector3d e0 = Vector3d::Zero(), e1 = Vector3d::Zero(), e2 = Vector3d::Zero();
  double worst = 0.0, worst_plain = 0.0;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * dt;
    state.bMc = bMc;
    in.time_s = t;
    ASSERT_EQ(pbvs.update(in, c), StepStatus::Ok);
    const Vector3d e = pbvs.law().error().head<3>();
    if (k == 0) {
      e0 = e;
      EXPECT_TRUE(c.value.isZero(0.0)) << "the first command";
    }
    if (k == 1) e1 = e;
    if (k == 2) e2 = e;
    const double closed = (lambda * std::exp(-mu * t) - mu * std::exp(-lambda * t)) / (lambda - mu);
    worst = std::max(worst, (e - closed * e0).norm() / e0.norm());
    worst_plain = std::max(worst_plain, (e - std::exp(-lambda * t) * e0).norm() / e0.norm());
    EXPECT_LT(pbvs.law().error().tail<3>().norm(), 1e-12);  // no rotation appears
    bMc = integrateBodyTwist(bMc, c.value, dt);
  }
  EXPECT_LT(worst, 2e-3);        // the discretisation of 1 ms steps
  EXPECT_GT(worst_plain, 0.1);   // and not the plain exponential
  // The finite differences of the error at the start: the first step does not move the camera,
  // the second moves it at about lambda mu dt |e0| (the slope grows from zero), not lambda |e0|.
  EXPECT_LT((e1 - e0).norm(), 1e-15);
  EXPECT_LT((e2 - e1).norm() / dt, 2.0 * lambda * mu * dt * e0.norm());
  EXPECT_THROW(pbvs.setSmoothStart(SmoothStart{-1.0}), InvalidArgument);
}
