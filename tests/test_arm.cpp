// Serial arm kinematics: FK against hand-computed DH products, IK round trips on every branch,
// Jacobians and their derivatives against finite differences, reach and joint-limit statuses.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "test_helpers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;
using vservo::testing::relativeError;

namespace {

JointVector randomJoints(const SerialArm& arm, std::mt19937_64& rng, double shrink = 1.0) {
  JointVector q(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) {
    const double mid = 0.5 * (arm.lowerLimits()(i) + arm.upperLimits()(i));
    const double half = 0.5 * (arm.upperLimits()(i) - arm.lowerLimits()(i)) * shrink;
    std::uniform_real_distribution<double> u(mid - half, mid + half);
    q(i) = u(rng);
  }
  return q;
}

double poseError(const Pose& A, const Pose& B) {
  return std::max((A.translation() - B.translation()).norm(),
                  (A.linear() - B.linear()).cwiseAbs().maxCoeff());
}

/// Largest |a_i - b_i| with each difference wrapped to (-pi, pi].
double angularDistance(const JointVector& a, const JointVector& b) {
  double m = 0.0;
  for (int i = 0; i < a.size(); ++i) m = std::max(m, std::abs(std::remainder(a(i) - b(i), 2.0 * kPi)));
  return m;
}

/// A PUMA-560-like arm (alpha_1 = +pi/2, a shoulder offset d_3) with a tilted, offset tool
/// (a_6, d_6, alpha_6 != 0): exercises the general branches of the closed-form IK.
SerialArm pumaLikeArm() {
  SerialArmParameters p;
  p.name = "puma_like";
  p.joints = {{0.0, 0.0, 0.0, kPi / 2, -kPi, kPi, 2.0},
              {0.0, 0.0, 0.4318, 0.0, -kPi, kPi, 2.0},
              {0.0, 0.15005, 0.0203, -kPi / 2, -kPi, kPi, 2.0},
              {0.0, 0.4318, 0.0, kPi / 2, -kPi, kPi, 2.0},
              {0.0, 0.0, 0.0, -kPi / 2, -kPi, kPi, 2.0},
              {0.3, 0.1, 0.02, 0.4, -2 * kPi, 2 * kPi, 2.0}};
  return SerialArm(p);
}

/// Same-sign wrist twists (alpha_4 = alpha_5 = -pi/2) and alpha_3 = +pi/2.
SerialArm flippedWristArm() {
  SerialArmParameters p;
  p.name = "flipped_wrist";
  p.joints = {{0.1, 0.3, 0.05, -kPi / 2, -kPi, kPi, 2.0},
              {-kPi / 2, 0.0, 0.3, 0.0, -kPi, kPi, 2.0},
              {0.0, -0.04, 0.06, kPi / 2, -kPi, kPi, 2.0},
              {0.0, 0.28, 0.0, -kPi / 2, -kPi, kPi, 2.0},
              {0.0, 0.0, 0.0, -kPi / 2, -kPi, kPi, 2.0},
              {0.0, 0.07, 0.0, 0.0, -kPi, kPi, 2.0}};
  return SerialArm(p);
}
}  // namespace

// ---------------------------------------------------------------- model and FK

TEST(SerialArm, DensoModelMatchesTheNotesTable) {
  const SerialArm arm = densoVs6556g();
  ASSERT_EQ(arm.dof(), 6);
  EXPECT_TRUE(arm.ikSupported()) << arm.ikSupportReason();
  const double d[6] = {0.335, 0, 0, 0.295, 0, 0.080};
  const double a[6] = {0.075, 0.270, 0.090, 0, 0, 0};
  const double alpha[6] = {-kPi / 2, 0, -kPi / 2, kPi / 2, -kPi / 2, 0};
  const double lo[6] = {-170, -100, -119, -190, -120, -360}, hi[6] = {170, 135, 166, 190, 120, 360};
  const double speed[6] = {262.5, 240, 300, 300, 300, 480};
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(arm.joint(i).d, d[i]);
    EXPECT_DOUBLE_EQ(arm.joint(i).a, a[i]);
    EXPECT_DOUBLE_EQ(arm.joint(i).alpha, alpha[i]);
    EXPECT_NEAR(arm.lowerLimits()(i), lo[i] * kRadPerDeg, 1e-15);
    EXPECT_NEAR(arm.upperLimits()(i), hi[i] * kRadPerDeg, 1e-15);
    EXPECT_NEAR(arm.speedLimits()(i), speed[i] * kRadPerDeg, 1e-15);
  }
  EXPECT_DOUBLE_EQ(arm.joint(1).theta_offset, -kPi / 2);
}

TEST(SerialArm, FkAtZeroPutsFlangeAt450_0_695WithToolAlongXb) {
  const SerialArm arm = densoVs6556g();
  const Pose bMe = arm.fk(JointVector::Zero(6));
  EXPECT_LT((bMe.translation() - Vector3d(0.450, 0.0, 0.695)).norm(), 1e-12);
  Matrix3d R;  // columns x_e, y_e, z_e by hand: z_0, -y_0, x_0
  R << 0, 0, 1,  //
      0, -1, 0,  //
      1, 0, 0;
  EXPECT_LT((bMe.linear() - R).cwiseAbs().maxCoeff(), 1e-12);
  // The wrist centre is d_6 behind the flange along the tool axis.
  EXPECT_LT((arm.linkPose(JointVector::Zero(6), 4).translation() - Vector3d(0.370, 0, 0.695)).norm(), 1e-12);
}

TEST(SerialArm, FkMatchesHandComputedConfigurations) {
  const SerialArm arm = densoVs6556g();
  Matrix3d down;  // x_e = x_0, y_e = -y_0, z_e = -z_0 (tool pointing down)
  down << 1, 0, 0,  //
      0, -1, 0,     //
      0, 0, -1;
  struct Case {
    JointVector q;
    Vector3d p;
    Matrix3d R;
  };
  Matrix3d R0;
  R0 << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  const Case cases[] = {
      // Joint 1 at 90 deg turns the q = 0 pose about z_0.
      {jointsFromDegrees({90, 0, 0, 0, 0, 0}), {0.0, 0.450, 0.695},
       Eigen::AngleAxisd(kPi / 2, Vector3d::UnitZ()).toRotationMatrix() * R0},
      // q2 = 90: upper arm horizontal (o2 = (0.345, 0, 0.335)), o3 = (0.435, 0, 0.335), forearm
      // down: wrist centre (0.435, 0, 0.040), flange 0.08 lower.
      {jointsFromDegrees({0, 90, 0, 0, 0, 0}), {0.435, 0.0, -0.040}, down},
      // q3 = 90: o3 = (0.165, 0, 0.605), forearm down: wrist (0.165, 0, 0.310).
      {jointsFromDegrees({0, 0, 90, 0, 0, 0}), {0.165, 0.0, 0.230}, down},
      // q5 = 90 at q = 0: the tool turns about y_0 (z_4) from +x_0 to -z_0; frame 5 is
      // frame 4 (x4 = z0, y4 = x0, z4 = y0) times Rz(90) Rx(-90): x5 = x0, y5 = -y0, z5 = -z0.
      {jointsFromDegrees({0, 0, 0, 0, 90, 0}), {0.370, 0.0, 0.615}, down},
  };
  for (const Case& c : cases) {
    const Pose M = arm.fk(c.q);
    EXPECT_LT((M.translation() - c.p).norm(), 1e-12) << c.q.transpose() / kRadPerDeg;
    EXPECT_LT((M.linear() - c.R).cwiseAbs().maxCoeff(), 1e-12) << c.q.transpose() / kRadPerDeg;
  }
}

TEST(SerialArm, BadParametersThrowNamingTheJointAndField) {
  SerialArmParameters p = densoVs6556gParameters();
  p.joints[2].q_min = p.joints[2].q_max;
  try {
    SerialArm arm(p);
    FAIL() << "accepted q_min == q_max";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("joint 3 q_min"), std::string::npos) << e.what();
  }
  p = densoVs6556gParameters();
  p.joints[4].qdot_max = 0.0;
  EXPECT_THROW(SerialArm{p}, InvalidArgument);
  p = densoVs6556gParameters();
  p.joints[0].d = kNaN;
  EXPECT_THROW(SerialArm{p}, InvalidArgument);
  p.joints.clear();
  EXPECT_THROW(SerialArm{p}, InvalidArgument);
}

TEST(SerialArm, IkIsNotSupportedWithoutASphericalWrist) {
  SerialArmParameters p = densoVs6556gParameters();
  p.joints[4].d = 0.01;  // d_5 != 0
  const SerialArm arm(p);
  EXPECT_FALSE(arm.ikSupported());
  EXPECT_NE(arm.ikSupportReason().find("spherical wrist"), std::string::npos);
  JointVector q(6);
  EXPECT_EQ(arm.ikNearest(arm.fk(JointVector::Zero(6)), JointVector::Zero(6), q), IkStatus::NotSupported);
}

// ---------------------------------------------------------------- Jacobians

TEST(SerialArm, JacobianMatchesFiniteDifferencesOfFk) {
  std::mt19937_64 rng(11);
  for (const SerialArm& arm : {densoVs6556g(), pumaLikeArm(), flippedWristArm()}) {
    for (int k = 0; k < 50; ++k) {
      const JointVector q0 = randomJoints(arm, rng);
      const Pose M0 = arm.fk(q0);
      // Base frame: flange-origin velocity and angular velocity.
      auto fb = [&](const Eigen::VectorXd& q) {
        const Pose M = arm.fk(JointVector(q));
        Vector6d y;
        y << M.translation(), logSO3(M.linear() * M0.linear().transpose());
        return Eigen::VectorXd(y);
      };
      // Flange frame: body twist.
      auto fe = [&](const Eigen::VectorXd& q) { return Eigen::VectorXd(logSE3(M0.inverse() * arm.fk(JointVector(q)))); };
      ArmJacobian bJ, eJe;
      arm.jacobian(q0, bJ);
      arm.jacobianFlange(q0, eJe);
      const Eigen::VectorXd x = q0;
      EXPECT_LT(relativeError(bJ, vservo::testing::numericJacobian(fb, x, 1e-6)), 1e-6) << arm.name();
      EXPECT_LT(relativeError(eJe, vservo::testing::numericJacobian(fe, x, 1e-6)), 1e-6) << arm.name();
    }
  }
}

TEST(SerialArm, JacobianDerivativesMatchFiniteDifferencesAlongTheMotion) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (const SerialArm& arm : {densoVs6556g(), pumaLikeArm(), flippedWristArm()}) {
    for (int k = 0; k < 50; ++k) {
      const JointVector q = randomJoints(arm, rng);
      JointVector qd(arm.dof());
      for (int i = 0; i < arm.dof(); ++i) qd(i) = u(rng);
      const double h = 1e-6;
      ArmJacobian Jp, Jm, Jd, Ep, Em, Ed;
      arm.jacobian(q + h * qd, Jp);
      arm.jacobian(q - h * qd, Jm);
      arm.jacobianDerivative(q, qd, Jd);
      arm.jacobianFlange(q + h * qd, Ep);
      arm.jacobianFlange(q - h * qd, Em);
      arm.jacobianFlangeDerivative(q, qd, Ed);
      EXPECT_LT(relativeError(Jd, (Jp - Jm) / (2 * h)), 1e-6) << arm.name();
      EXPECT_LT(relativeError(Ed, (Ep - Em) / (2 * h)), 1e-6) << arm.name();
    }
  }
}

// ---------------------------------------------------------------- inverse kinematics

TEST(SerialArm, IkThenFkRoundTripsOnEveryBranch) {
  std::mt19937_64 rng(13);
  for (const SerialArm& arm : {densoVs6556g(), pumaLikeArm(), flippedWristArm()}) {
    int branch_seen[8] = {0};
    int n_solutions = 0;
    double worst = 0.0, worst_self = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const JointVector q0 = randomJoints(arm, rng);
      const Pose M = arm.fk(q0);
      // Ignore the limits: the 8 branches of a generic pose exist, or 4 when the arm reaching
      // over its back (the other shoulder) cannot get that far (the a_1 offset).
      const IkSolutions all = arm.ikAll(M, q0, IkLimits::Ignore);
      ASSERT_EQ(all.status, IkStatus::Ok);
      ASSERT_TRUE(all.count == 8 || all.count == 4) << arm.name() << " q0 = " << q0.transpose();
      n_solutions += all.count;
      for (int s = 0; s < all.count; ++s) {
        const IkSolution& sol = all.solution[static_cast<std::size_t>(s)];
        worst = std::max(worst, poseError(arm.fk(sol.q), M));
        ++branch_seen[sol.branch.index()];
      }
      // The original configuration is one of them, and the nearest to itself.
      JointVector q;
      IkBranch b;
      ASSERT_EQ(arm.ikNearest(M, q0, q, IkLimits::Enforce, &b), IkStatus::Ok);
      worst_self = std::max(worst_self, (q - q0).cwiseAbs().maxCoeff());
      // Enforced solutions are inside the limits and still reproduce the pose.
      const IkSolutions inside = arm.ikAll(M, JointVector::Zero(arm.dof()), IkLimits::Enforce);
      for (int s = 0; s < inside.count; ++s) {
        EXPECT_TRUE(arm.withinLimits(inside.solution[static_cast<std::size_t>(s)].q));
        EXPECT_LT(poseError(arm.fk(inside.solution[static_cast<std::size_t>(s)].q), M), 1e-9);
      }
    }
    EXPECT_LT(worst, 1e-9) << arm.name();
    EXPECT_LT(worst_self, 1e-9) << arm.name();
    // Every branch label occurred, and no label twice for one pose.
    int total = 0;
    for (int b = 0; b < 8; ++b) {
      EXPECT_GT(branch_seen[b], 500) << arm.name() << " branch " << b;
      EXPECT_LE(branch_seen[b], 2000) << arm.name() << " branch " << b;
      total += branch_seen[b];
    }
    EXPECT_EQ(total, n_solutions);
  }
}

TEST(SerialArm, IkBranchesAreDistinctConfigurations) {
  const SerialArm arm = densoVs6556g();
  const JointVector q0 = jointsFromDegrees({20, 30, 60, 40, -50, 70});
  const IkSolutions all = arm.ikAll(arm.fk(q0), q0, IkLimits::Ignore);
  ASSERT_EQ(all.count, 8);
  for (int i = 0; i < 8; ++i)
    for (int j = i + 1; j < 8; ++j)
      EXPECT_GT(angularDistance(all.solution[static_cast<std::size_t>(i)].q,
                                all.solution[static_cast<std::size_t>(j)].q),
                1e-3);
}

TEST(SerialArm, IkUsesTwoPiMultiplesOfWideJoints) {
  const SerialArm arm = densoVs6556g();
  // J6 spans +-360 deg: 300 deg and -60 deg are the same flange pose, both inside the range.
  const JointVector qa = jointsFromDegrees({10, 20, 30, 40, 50, 300});
  const Pose M = arm.fk(qa);
  JointVector q;
  ASSERT_EQ(arm.ikNearest(M, qa, q), IkStatus::Ok);
  EXPECT_NEAR(q(5), 300 * kRadPerDeg, 1e-9);
  JointVector ref = qa;
  ref(5) = -50 * kRadPerDeg;
  ASSERT_EQ(arm.ikNearest(M, ref, q), IkStatus::Ok);
  EXPECT_NEAR(q(5), -60 * kRadPerDeg, 1e-9);
  // J4 spans +-190 deg: 185 deg and -175 deg are both valid.
  const JointVector qb = jointsFromDegrees({10, 20, 30, 185, 50, 0});
  ref = qb;
  ref(3) = -170 * kRadPerDeg;
  ASSERT_EQ(arm.ikNearest(arm.fk(qb), ref, q), IkStatus::Ok);
  EXPECT_NEAR(q(3), -175 * kRadPerDeg, 1e-9);
  // J1 spans +-170 deg only: at 175 deg the same branch is not allowed.
  const JointVector qc = jointsFromDegrees({175, 20, 30, 40, 50, 0});
  const IkSolutions all = arm.ikAll(arm.fk(qc), qc, IkLimits::Enforce);
  for (int s = 0; s < all.count; ++s)
    EXPECT_NE(all.solution[static_cast<std::size_t>(s)].branch.shoulder, 1);
}

TEST(SerialArm, IkIgnoringLimitsFollowsTheReferenceContinuously) {
  // Following a motion sample by sample keeps the branch and unwraps the angles.
  const SerialArm arm = densoVs6556g();
  JointVector q_prev = jointsFromDegrees({0, 30, 60, 0, 45, 0});
  const IkBranch b0 = [&] {
    JointVector tmp;
    IkBranch b;
    arm.ikNearest(arm.fk(q_prev), q_prev, tmp, IkLimits::Ignore, &b);
    return b;
  }();
  for (int k = 1; k <= 400; ++k) {
    JointVector q_true = jointsFromDegrees({0.5 * k, 30, 60, 0, 45, 1.0 * k});  // J6 to 400 deg
    JointVector q;
    IkBranch b;
    ASSERT_EQ(arm.ikNearest(arm.fk(q_true), q_prev, q, IkLimits::Ignore, &b), IkStatus::Ok);
    EXPECT_LT((q - q_true).cwiseAbs().maxCoeff(), 1e-9) << k;
    EXPECT_EQ(b, b0);
    q_prev = q;
  }
  EXPECT_NEAR(q_prev(5), 400 * kRadPerDeg, 1e-9);
  EXPECT_FALSE(arm.withinLimits(q_prev));  // the continuation is reported past the J6 limit
}

TEST(SerialArm, WristSingularityKeepsTheReferenceWristAngle) {
  const SerialArm arm = densoVs6556g();
  const JointVector q0 = jointsFromDegrees({10, 20, 30, 25, 0, 40});  // theta_5 = 0
  JointVector ref = q0;
  ref(3) = 25 * kRadPerDeg;
  JointVector q;
  ASSERT_EQ(arm.ikNearest(arm.fk(q0), ref, q), IkStatus::Ok);
  EXPECT_LT((q - q0).cwiseAbs().maxCoeff(), 1e-9);
  ref(3) = -30 * kRadPerDeg;
  ASSERT_EQ(arm.ikNearest(arm.fk(q0), ref, q), IkStatus::Ok);
  EXPECT_NEAR(q(3), -30 * kRadPerDeg, 1e-9);
  EXPECT_LT(poseError(arm.fk(q), arm.fk(q0)), 1e-9);
}

TEST(SerialArm, OutOfReachPoseReportsTheStatus) {
  const SerialArm arm = densoVs6556g();
  Pose far = Pose::Identity();
  far.translation() << 1.2, 0.3, 0.6;
  JointVector q = JointVector::Constant(6, 0.123);
  const JointVector before = q;
  EXPECT_EQ(arm.ikNearest(far, JointVector::Zero(6), q), IkStatus::OutOfReach);
  EXPECT_EQ(q, before);  // untouched
  EXPECT_EQ(arm.ikAll(far, JointVector::Zero(6), IkLimits::Ignore).status, IkStatus::OutOfReach);
  // Just beyond the reach of the wrist centre along the q = 0 direction.
  Pose edge = arm.fk(JointVector::Zero(6));
  const double reach = arm.wristCentreReach();
  Vector3d pw = arm.linkPose(JointVector::Zero(6), 4).translation();
  edge.translation() += pw.normalized() * (reach - pw.norm() + 1e-3);
  EXPECT_EQ(arm.ikNearest(edge, JointVector::Zero(6), q, IkLimits::Ignore), IkStatus::OutOfReach);
  // NaN input.
  Pose bad = Pose::Identity();
  bad.translation().x() = kNaN;
  EXPECT_EQ(arm.ikNearest(bad, JointVector::Zero(6), q), IkStatus::InvalidInput);
  EXPECT_EQ(arm.ikNearest(Pose::Identity(), JointVector::Zero(3), q), IkStatus::InvalidInput);
}

TEST(SerialArm, ReachablePoseOutsideEveryBranchLimitReportsJointLimits) {
  SerialArmParameters p = densoVs6556gParameters();
  for (auto& j : p.joints) j.q_min = -10 * kRadPerDeg, j.q_max = 10 * kRadPerDeg;
  const SerialArm arm(p);
  JointVector q;
  const Pose M = arm.fk(jointsFromDegrees({40, 40, 40, 40, 40, 40}));
  EXPECT_EQ(arm.ikNearest(M, JointVector::Zero(6), q), IkStatus::OutsideJointLimits);
  EXPECT_EQ(arm.ikNearest(M, JointVector::Zero(6), q, IkLimits::Ignore), IkStatus::Ok);
}

TEST(SerialArm, WristCentreReachBoundsEveryConfiguration) {
  const SerialArm arm = densoVs6556g();
  // Straight elbow pointing away from the base origin: |o_1| + a_2 + sqrt(a_3^2 + d_4^2), with
  // o_1 = (a_1, 0, d_1), is inside the joint ranges, so it is the maximum.
  const double l3 = std::hypot(0.090, 0.295);
  EXPECT_NEAR(arm.wristCentreReach(), std::hypot(0.075, 0.335) + 0.270 + l3, 1e-9);
  std::mt19937_64 rng(14);
  double seen = 0.0;
  for (int k = 0; k < 20000; ++k)
    seen = std::max(seen, arm.linkPose(randomJoints(arm, rng), 4).translation().norm());
  EXPECT_LE(seen, arm.wristCentreReach() + 1e-12);
  EXPECT_GT(seen, arm.wristCentreReach() - 5e-3);  // the bound is attained
  // The data sheet's "reach to the wrist centre about 653 mm" is the horizontal distance from
  // the J1 axis: a_1 + a_2 + sqrt(a_3^2 + d_4^2) = 0.6534 m.
  double horizontal = 0.0;
  for (int k = 0; k < 20000; ++k)
    horizontal = std::max(horizontal, arm.linkPose(randomJoints(arm, rng), 4).translation().head<2>().norm());
  EXPECT_LE(horizontal, 0.075 + 0.270 + l3 + 1e-12);
  EXPECT_GT(horizontal, 0.64);
  EXPECT_NEAR(0.075 + 0.270 + l3, 0.653, 1e-3);
  EXPECT_LT((arm.wristCentreInFlange() - Vector3d(0, 0, -0.080)).norm(), 1e-15);
}

TEST(SerialArm, LimitMarginsAreSignedDistancesToTheNearestLimit) {
  const SerialArm arm = densoVs6556g();
  const JointVector q = jointsFromDegrees({160, -100, 0, 200, 0, 0});
  const JointVector m = arm.limitMargins(q);
  EXPECT_NEAR(m(0), 10 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(m(1), 0.0, 1e-12);
  EXPECT_NEAR(m(2), 119 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(m(3), -10 * kRadPerDeg, 1e-12);
  EXPECT_FALSE(arm.withinLimits(q));
  EXPECT_TRUE(arm.withinLimits(jointsFromDegrees({160, -100, 0, 180, 0, 0})));
}
