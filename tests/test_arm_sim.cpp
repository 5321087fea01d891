// The eye-in-hand arm simulation: velocity and acceleration modes against closed-form camera
// motions, speed scaling, joint-limit refusal, singularity, camera frame timing, observation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/simulation/arm_plant.hpp"
#include "vservo/simulation/arm_sim.hpp"

using namespace vservo;

namespace {

Pose simHandEye() {
  Pose eMc = Pose::Identity();
  eMc.translation() << 0.02, 0.0, 0.06;
  eMc.linear() = Eigen::AngleAxisd(-kPi / 2, Vector3d::UnitZ()).toRotationMatrix();
  return eMc;
}
const JointVector kGeneric = jointsFromDegrees({10, 30, 60, 20, 50, -30});

double rotErr(const Pose& A, const Pose& B) { return rotationAngle(A.linear().transpose() * B.linear()); }
}  // namespace

TEST(EyeInHandArm, VelocityModeFollowsAConstantCameraTwist) {
  Twist cV;
  cV << 0.03, -0.02, 0.04, 0.1, -0.15, 0.2;
  auto run = [&](double rate_hz, double& dp, double& dr) {
    ArmSimSettings s;
    s.joint_rate_hz = rate_hz;
    EyeInHandArm sim(densoVs6556g(), simHandEye(), kGeneric, s);
    const Pose bMc0 = sim.bMc();
    // The joint rates of a step reproduce the twist exactly at the configuration they were
    // computed at.
    ArmJacobian J;
    sim.arm().jacobianFlange(sim.q(), J);
    EXPECT_EQ(sim.stepVelocity(cV), StepStatus::Ok);
    EXPECT_LT((J * sim.qDot() - twistTransform(simHandEye()) * cV).norm(), 1e-12);
    const long n = std::lround(rate_hz);
    for (long k = 1; k < n; ++k) EXPECT_EQ(sim.stepVelocity(cV), StepStatus::Ok);
    EXPECT_NEAR(sim.time(), 1.0, 1e-9);
    EXPECT_EQ(sim.lastSpeedScale(), 1.0);
    EXPECT_LT((sim.cameraTwist() - cV).norm(), 1e-3 * cV.norm());
    const Pose expected = integrateBodyTwist(bMc0, cV, 1.0);
    dp = (sim.bMc().translation() - expected.translation()).norm();
    dr = rotErr(sim.bMc(), expected);
  };
  double dp1, dr1, dp2, dr2;
  run(1000.0, dp1, dr1);
  run(2000.0, dp2, dr2);
  // Zero-order hold of q_dot: the deviation from the exact screw motion is first order in dt.
  EXPECT_LT(dp1, 1e-4);
  EXPECT_LT(dr1, 1e-4);
  EXPECT_NEAR(dp1 / dp2, 2.0, 0.1);
  EXPECT_NEAR(dr1 / dr2, 2.0, 0.1);
}

TEST(EyeInHandArm, AccelerationModeFollowsAConstantCameraAcceleration) {
  // From rest with a constant body acceleration A the twist is A t and keeps its direction,
  // so the camera moves exactly by exp(A t^2 / 2).
  EyeInHandArm sim(densoVs6556g(), simHandEye(), kGeneric, {});
  Twist cA;
  cA << 0.1, 0.05, -0.08, 0.3, 0.2, -0.4;
  const Pose bMc0 = sim.bMc();
  const double T = 0.5;
  for (int k = 0; k < 500; ++k) ASSERT_EQ(sim.stepAcceleration(cA), StepStatus::Ok);
  EXPECT_LT((sim.cameraTwist() - cA * T).norm(), 1e-3 * (cA * T).norm());
  const Pose expected = bMc0 * expSE3(cA * (0.5 * T * T));
  EXPECT_LT((sim.bMc().translation() - expected.translation()).norm(), 1e-5);
  EXPECT_LT(rotErr(sim.bMc(), expected), 1e-5);
}

TEST(EyeInHandArm, AccelerationModeNeedsTheJacobianDerivativeTerm) {
  // Zero camera acceleration from a moving state must keep the twist constant, which needs
  // q_ddot = -eJe^+ eJe_dot q_dot != 0.
  EyeInHandArm sim(densoVs6556g(), simHandEye(), kGeneric, {});
  Twist cV;
  cV << 0.05, 0.0, 0.02, 0.0, 0.3, 0.3;
  sim.stepVelocity(cV);
  const Twist start = sim.cameraTwist();
  const JointVector qd_start = sim.qDot();
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(sim.stepAcceleration(Twist::Zero()), StepStatus::Ok);
  const double err = (sim.cameraTwist() - start).norm();
  EXPECT_LT(err, 1e-3 * start.norm());
  // Without the term q_dot would have stayed at its start value, and the twist drifted:
  ArmJacobian J;
  sim.arm().jacobianFlange(sim.q(), J);
  const Twist frozen = twistTransform(simHandEye().inverse()) * (J * qd_start);
  EXPECT_GT((frozen - start).norm(), 20.0 * err);
}

TEST(EyeInHandArm, SpeedLimitsScaleTheWholeJointVelocity) {
  EyeInHandArm sim(densoVs6556g(), simHandEye(), kGeneric, {});
  Twist cV;
  cV << 2.0, -1.0, 1.5, 3.0, 2.0, -4.0;  // far beyond the joint speeds
  ArmJacobian J;
  sim.arm().jacobianFlange(sim.q(), J);
  const Vector6d unlimited = J.inverse() * (twistTransform(simHandEye()) * cV);
  ASSERT_EQ(sim.stepVelocity(cV), StepStatus::Ok);
  EXPECT_LT(sim.lastSpeedScale(), 1.0);
  const JointVector ratio = sim.qDot().cwiseAbs().cwiseQuotient(sim.arm().speedLimits());
  EXPECT_NEAR(ratio.maxCoeff(), 1.0, 1e-12);
  EXPECT_LT((sim.qDot() - sim.lastSpeedScale() * unlimited).norm(), 1e-9);  // direction kept
}

TEST(EyeInHandArm, SpeedLimitActionStopRefusesTheStepWithAZeroCommand) {
  ArmSimSettings settings;
  settings.speed_limit = SpeedLimitAction::Stop;
  EyeInHandArm sim(densoVs6556g(), simHandEye(), kGeneric, settings);
  Twist slow;
  slow << 0.01, 0.0, 0.0, 0.0, 0.0, 0.0;
  ASSERT_EQ(sim.stepVelocity(slow), StepStatus::Ok);  // below every limit: moves
  EXPECT_EQ(sim.lastSpeedScale(), 1.0);
  EXPECT_GT(sim.qDot().norm(), 0.0);
  const JointVector q_before = sim.q();
  Twist fast;
  fast << 2.0, -1.0, 1.5, 3.0, 2.0, -4.0;
  EXPECT_EQ(sim.stepVelocity(fast), StepStatus::JointSpeedLimit);
  EXPECT_LT(sim.lastSpeedScale(), 1.0);  // how far over the limit the command was
  EXPECT_EQ(sim.qDot(), JointVector::Zero(6));
  EXPECT_EQ(sim.q(), q_before);
  // The same in acceleration control: a huge acceleration exceeds the speed within one step.
  EyeInHandArm acc(densoVs6556g(), simHandEye(), kGeneric, settings);
  Twist cA;
  cA << 0.0, 0.0, 0.0, 0.0, 0.0, 1e5;
  EXPECT_EQ(acc.stepAcceleration(cA), StepStatus::JointSpeedLimit);
  EXPECT_EQ(acc.qDot(), JointVector::Zero(6));
  EXPECT_EQ(acc.q(), kGeneric);
}

TEST(EyeInHandArm, JointLimitRefusesTheStepWithAZeroCommand) {
  const JointVector q0 = jointsFromDegrees({0, 30, 60, 0, 119.99, 0});
  EyeInHandArm sim(densoVs6556g(), simHandEye(), q0, {});
  // A camera rotation that turns joint 5 only: the twist of joint 5's column.
  ArmJacobian J;
  sim.arm().jacobianFlange(q0, J);
  const Twist cV = twistTransform(simHandEye().inverse()) * J.col(4) * 0.5;  // q5_dot = 0.5 rad/s
  StepStatus st = StepStatus::Ok;
  int k = 0;
  for (; k < 100 && st == StepStatus::Ok; ++k) st = sim.stepVelocity(cV);
  EXPECT_EQ(st, StepStatus::JointLimit);
  EXPECT_EQ(k, 1);  // 0.01 deg of margin is 0.35 ms at 0.5 rad/s: the first step would cross
  EXPECT_EQ(sim.qDot(), JointVector::Zero(6));
  EXPECT_EQ(sim.q(), q0);
  EXPECT_TRUE(sim.arm().withinLimits(sim.q()));
}

TEST(EyeInHandArm, WristSingularityIsReportedNotInverted) {
  EyeInHandArm sim(densoVs6556g(), simHandEye(), jointsFromDegrees({0, 30, 60, 0, 0, 0}), {});
  Twist cV;
  cV << 0.01, 0.0, 0.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(sim.stepVelocity(cV), StepStatus::Singular);
  EXPECT_EQ(sim.qDot(), JointVector::Zero(6));
  Twist bad = cV;
  bad(2) = kNaN;
  EyeInHandArm sim2(densoVs6556g(), simHandEye(), kGeneric, {});
  EXPECT_EQ(sim2.stepVelocity(bad), StepStatus::NotFinite);
}

TEST(EyeInHandArm, BadSetupThrows) {
  ArmSimSettings s;
  s.camera_fps = 2000.0;
  EXPECT_THROW(EyeInHandArm(densoVs6556g(), simHandEye(), kGeneric, s), InvalidArgument);
  EXPECT_THROW(EyeInHandArm(densoVs6556g(), simHandEye(), jointsFromDegrees({0, 0, 0, 0, 130, 0}), {}),
               InvalidArgument);
  EXPECT_THROW(EyeInHandArm(densoVs6556g(), simHandEye(), JointVector::Zero(5), {}), InvalidArgument);
}

TEST(FrameClock, ThirtyFramesPerSecondAtOneKilohertz) {
  FrameClock clock(1000.0, 30.0);
  std::vector<long> at;
  for (long i = 0; i <= 1000; ++i)
    if (clock.due(i)) at.push_back(i);
  ASSERT_EQ(at.size(), 31u);  // frames 0 .. 30 at t = k / 30 s
  EXPECT_EQ(at[0], 0);
  EXPECT_EQ(at[1], 34);  // ceil(1000 / 30)
  EXPECT_EQ(at[2], 67);
  EXPECT_EQ(at[3], 100);
  EXPECT_EQ(at[30], 1000);
  FrameClock same(1000.0, 1000.0);
  for (long i = 0; i < 10; ++i) EXPECT_TRUE(same.due(i));
}

TEST(PlanarSquareTarget, PointsAreOrderedClockwiseFromTopLeftInTheImage) {
  PlanarSquareTarget t;
  t.side_m = 0.04;
  t.bMo.translation() << 0.5, 0.0, 0.0;
  t.bMo.linear() = Eigen::AngleAxisd(kPi, Vector3d::UnitX()).toRotationMatrix();  // z_o down
  // A camera 0.4 m above, aligned with o (looking down along +z_o).
  Pose bMc = t.bMo;
  bMc.translation().z() += 0.4;
  const CameraIntrinsics cam = CameraIntrinsics::fromMetric(0.004, 110000, 110000, 160, 120, 320, 240);
  const PointObservation o = observePoints(cam, bMc, t.pointsInBase());
  ASSERT_TRUE(o.all_in_front && o.all_in_image);
  const double half_px = 440.0 * 0.02 / 0.4;  // 22 px
  const double u[4] = {160 - half_px, 160 + half_px, 160 + half_px, 160 - half_px};
  const double v[4] = {120 - half_px, 120 - half_px, 120 + half_px, 120 + half_px};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(o.uv(0, i), u[i], 1e-9);
    EXPECT_NEAR(o.uv(1, i), v[i], 1e-9);
    EXPECT_NEAR(o.Z(i), 0.4, 1e-12);
  }
  // Moved so that the target is behind the camera.
  bMc.translation().z() -= 1.0;
  EXPECT_FALSE(observePoints(cam, bMc, t.pointsInBase()).all_in_front);
}
