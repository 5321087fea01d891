// The MuJoCo plant of the arm (simulation/mujoco_arm.hpp): the generated MJCF reproduces the DH
// kinematics, gravity is held (with the feed-forward) or makes the arm sag at the rate the servo
// gains predict (without it), a velocity step is followed with the lag of the linear servo model,
// torques stay within their limits, camera twists are tracked and unsafe commands are refused.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <numbers>
#include <random>

#include "vservo/core/error.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/simulation/mujoco_arm.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

Pose handEye() {
  Pose M = Pose::Identity();
  M.translation() << 0.0, 0.0, 0.06;
  return M;
}

const JointVector kQ0 = jointsFromDegrees({10, -20, 90, 5, 40, -15});

/// q_dot(t) of the linear servo model M q_ddot = K_v (q_dot_ref - q_dot) from rest:
/// (I - expm(-M^-1 K_v t)) q_dot_ref, through the symmetric S = K^1/2 M^-1 K^1/2.
Vector6d linearServoResponse(const Matrix6d& M, const Vector6d& kv, const Vector6d& ref, double t) {
  const Vector6d k_half = kv.cwiseSqrt();
  const Matrix6d S = k_half.asDiagonal() * M.inverse() * k_half.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Matrix6d> es(S);
  const Matrix6d E = es.eigenvectors() * (-es.eigenvalues() * t).array().exp().matrix().asDiagonal() *
                     es.eigenvectors().transpose();
  const Matrix6d expm = k_half.cwiseInverse().asDiagonal() * E * k_half.asDiagonal();
  return (Matrix6d::Identity() - expm) * ref;
}
}  // namespace

class MujocoArmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!mujocoAvailable()) GTEST_SKIP() << "built without MuJoCo";
  }
};

TEST_F(MujocoArmTest, LinkAndCameraPosesMatchTheDhForwardKinematicsAtRandomConfigurations) {
  const SerialArm arm = densoVs6556g();
  std::mt19937_64 rng(3);
  for (int k = 0; k < 20; ++k) {
    JointVector q(6);
    for (int i = 0; i < 6; ++i) {
      std::uniform_real_distribution<double> u(arm.joint(i).q_min * 0.95, arm.joint(i).q_max * 0.95);
      q(i) = u(rng);
    }
    const MujocoArm mj(arm, handEye(), q, ArmSimSettings{});
    for (int link = 1; link <= 6; ++link)
      EXPECT_LT((mj.linkPose(link).matrix() - arm.linkPose(q, link).matrix()).cwiseAbs().maxCoeff(), 1e-12)
          << "link " << link << " at configuration " << k;
    EXPECT_LT((mj.bMc().matrix() - (arm.fk(q) * handEye()).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST_F(MujocoArmTest, ZeroCommandHoldsTheArmUnderGravityWithTheFeedForward) {
  MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{});
  for (int k = 0; k < 2000; ++k) mj.stepServo(Vector6d::Zero());
  // The feed-forward is the model's own gravity torque: the arm does not move (drift < 1e-9 rad
  // over 2 s), and joint 2 carries a real load.
  EXPECT_LT((mj.q() - kQ0).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(std::abs(mj.lastTorque()(1)), 1.0);
}

TEST_F(MujocoArmTest, WithoutFeedForwardTheArmSagsAtTheRateTheServoGainsPredict) {
  MujocoArmSettings s;
  s.gravity_compensation = false;
  MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{}, s);
  MujocoArmSettings with;
  MujocoArm ref(densoVs6556g(), handEye(), kQ0, ArmSimSettings{}, with);
  ref.stepServo(Vector6d::Zero());
  const Vector6d g = ref.lastTorque();  // the gravity torque at q0 (held by the reference arm)
  for (int k = 0; k < 60; ++k) mj.stepServo(Vector6d::Zero());  // 60 ms >> tau = 6.4 ms
  // Steady state of M q_ddot = -K_v q_dot - g: q_dot = -g / K_v (per joint; small motion).
  for (int i = 0; i < 6; ++i) {
    const double predicted = -g(i) / mj.velocityGains()(i);
    if (std::abs(predicted) < 1e-3) continue;
    EXPECT_NEAR(mj.qDot()(i), predicted, 0.05 * std::abs(predicted)) << "joint " << i + 1;
  }
  EXPECT_GT((mj.q() - kQ0).cwiseAbs().maxCoeff(), 1e-3);  // it does sag
}

TEST_F(MujocoArmTest, VelocityStepIsFollowedWithTheLagOfTheLinearServoModel) {
  for (int joint : {0, 1, 4}) {
    MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{});
    Vector6d step = Vector6d::Zero();
    step(joint) = 0.1;
    double worst = 0.0;
    for (int k = 1; k <= 30; ++k) {
      mj.stepServo(step);
      const Vector6d predicted = linearServoResponse(mj.inertiaAtStart(), mj.velocityGains(), step, k * 1e-3);
      worst = std::max(worst, (Vector6d(mj.qDot()) - predicted).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 0.03 * 0.1) << "joint " << joint + 1;  // within 3 % of the step over 30 ms
    // One time constant: 1 - 1/e of the step (the joint's own inertia dominates).
    MujocoArm fresh(densoVs6556g(), handEye(), kQ0, ArmSimSettings{});
    const double tau = 1.0 / (kTwoPi * 25.0);
    for (int k = 0; k < static_cast<int>(std::lround(tau * 1e3)); ++k) fresh.stepServo(step);
    EXPECT_NEAR(fresh.qDot()(joint) / 0.1, 1.0 - std::exp(-1.0), 0.12) << "joint " << joint + 1;
  }
}

TEST_F(MujocoArmTest, TorquesStayWithinTheirLimits) {
  MujocoArmSettings s;
  s.torque_limit_nm(0) = 5.0;
  MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{}, s);
  Vector6d step = Vector6d::Zero();
  step(0) = 2.0;  // K_v * 2 rad/s is far above 5 N m
  double prev = 0.0;
  for (int k = 0; k < 5; ++k) {
    mj.stepServo(step);
    EXPECT_LE(std::abs(mj.lastTorque()(0)), 5.0 + 1e-12);
    // Accelerating at about the limit over the joint's inertia (coupling aside).
    const double acc = (mj.qDot()(0) - prev) / 1e-3;
    prev = mj.qDot()(0);
    EXPECT_NEAR(acc, 5.0 / mj.inertiaAtStart()(0, 0), 0.2 * 5.0 / mj.inertiaAtStart()(0, 0));
  }
}

TEST_F(MujocoArmTest, CameraTwistIsTrackedAfterTheServoLag) {
  MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{});
  const Twist cV = (Twist() << 0.02, -0.01, 0.015, 0.05, -0.03, 0.08).finished();
  for (int k = 0; k < 60; ++k) ASSERT_EQ(mj.send(Command::cameraTwist(cV)), StepStatus::Ok);
  EXPECT_LT((mj.cameraTwist() - cV).norm(), 0.02 * cV.norm());
  RobotState s;
  ASSERT_EQ(mj.state(s), StepStatus::Ok);
  EXPECT_TRUE(s.has_camera_pose && s.has_camera_twist);
  EXPECT_LT((s.bMc.matrix() - mj.arm().fk(mj.q()).matrix() * handEye().matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(MujocoArmTest, CameraAccelerationIntegratesTheVelocityReferenceAndIsTrackedWithTheServoLag) {
  // A constant camera acceleration from rest: the reference twist grows as cA t and the camera
  // follows it one servo time constant late (a velocity reference integrated from the measured
  // velocity instead would reach only a fraction of it).
  MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{});
  const Twist cA = (Twist() << 0.1, 0.05, -0.08, 0.2, -0.1, 0.15).finished();
  const int n = 150;
  for (int k = 0; k < n; ++k) ASSERT_EQ(mj.send(Command::cameraAcceleration(cA)), StepStatus::Ok);
  const double tau = 1.0 / (kTwoPi * 25.0);
  const Twist expected = cA * (n * 1e-3 - tau);
  EXPECT_LT((mj.cameraTwist() - expected).norm(), 0.06 * expected.norm())
      << mj.cameraTwist().transpose() << " vs " << expected.transpose();
}

TEST_F(MujocoArmTest, UnsafeCommandsAreRefusedAndTheServoBrakes) {
  MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{});
  Command nan = Command::cameraTwist(Twist::Zero());
  nan.value(2) = kNaN;
  EXPECT_EQ(mj.send(nan), StepStatus::NotFinite);
  // Joint 5 at 119.9 deg: a command towards +120 deg would cross the limit within the period.
  JointVector q = kQ0;
  q(4) = 119.9 * kRadPerDeg;
  MujocoArm near(densoVs6556g(), handEye(), q, ArmSimSettings{});
  Command toward = Command::zero(CommandKind::JointVelocity);
  toward.value(4) = 2.0;  // 2 rad/s: 0.11 deg in one millisecond
  EXPECT_EQ(near.send(toward), StepStatus::JointLimit);
  EXPECT_EQ(near.steps(), 0);  // refused before any motion
  // The speed limit scales (default) a command above the data sheet's speeds.
  Command fast = Command::zero(CommandKind::JointVelocity);
  fast.value(0) = 10.0;
  EXPECT_EQ(mj.send(fast), StepStatus::Ok);
  EXPECT_LT(mj.lastSpeedScale(), 1.0);
}

TEST_F(MujocoArmTest, BadSettingsAreRefusedNamingTheField) {
  MujocoArmSettings s;
  s.timestep_s = 0.0003;  // does not divide 1 ms
  try {
    MujocoArm mj(densoVs6556g(), handEye(), kQ0, ArmSimSettings{}, s);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("timestep_s"), std::string::npos) << e.what();
  }
  s = MujocoArmSettings{};
  s.torque_limit_nm(2) = -1.0;
  EXPECT_THROW(MujocoArm(densoVs6556g(), handEye(), kQ0, ArmSimSettings{}, s), InvalidArgument);
  s = MujocoArmSettings{};
  s.inertia.link_mass_kg(3) = 0.0;
  EXPECT_THROW(MujocoArm(densoVs6556g(), handEye(), kQ0, ArmSimSettings{}, s), InvalidArgument);
}

TEST(MujocoModel, GeneratedMjcfNamesEveryJointWithItsLimitsAndTheCameraSite) {
  const SerialArm arm = densoVs6556g();
  const std::string x = mjcfFromDh(arm, handEye(), densoVs6556gInertia(), 0.0005);
  for (int i = 1; i <= 6; ++i) EXPECT_NE(x.find("name=\"j" + std::to_string(i) + "\""), std::string::npos);
  EXPECT_NE(x.find("name=\"camera\""), std::string::npos);
  EXPECT_NE(x.find("timestep=\"0.00050000000000000001\""), std::string::npos) << x.substr(0, 200);
  EXPECT_NE(x.find("limited=\"true\""), std::string::npos);
  double total = densoVs6556gInertia().link_mass_kg.sum();
  EXPECT_NEAR(total, 24.0, 1e-12);  // the moving links of the ~36 kg arm
}
