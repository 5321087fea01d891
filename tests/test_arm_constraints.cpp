// The arm's trajectory constraints: joint limits through the branch-following IK, and the
// workspace in polar form (eq 18).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/planning/arm_constraints.hpp"
#include "vservo/planning/constraints.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/robots/workspace.hpp"

using namespace vservo;

namespace {

Pose constraintHandEye() {
  Pose eMc = Pose::Identity();
  eMc.translation() << 0.0, 0.03, 0.05;
  eMc.linear() = Eigen::AngleAxisd(kPi / 2, Vector3d::UnitZ()).toRotationMatrix();
  return eMc;
}

/// A smooth joint path inside the limits, with J6 unwrapping past 180 deg.
JointVector pathAt(double s) {
  return jointsFromDegrees({-40 + 80 * s, 10 + 30 * s, 50 - 40 * s, -60 + 150 * s, 30 - 70 * s, 100 + 200 * s});
}
}  // namespace

TEST(ArmJointLimitConstraint, FollowsTheBranchOfTheStartAndReportsTheJointAngles) {
  const SerialArm arm = densoVs6556g();
  const Pose eMc = constraintHandEye();
  ArmJointLimitConstraint c(arm, eMc, pathAt(0.0));
  ASSERT_EQ(c.size(), 6);
  Eigen::VectorXd lo(6), up(6), g(6);
  c.bounds(lo, up);
  EXPECT_LT((lo - Eigen::VectorXd(arm.lowerLimits())).norm(), 1e-15);
  EXPECT_LT((up - Eigen::VectorXd(arm.upperLimits())).norm(), 1e-15);
  EXPECT_EQ(c.name(0), "q1");
  EXPECT_EQ(c.name(5), "q6");
  for (int pass = 0; pass < 2; ++pass) {  // reset() restarts from q_start: same values twice
    c.reset();
    for (int k = 0; k <= 100; ++k) {
      const JointVector q = pathAt(k / 100.0);
      ASSERT_TRUE(c.evaluate(arm.fk(q) * eMc, g)) << k;
      EXPECT_LT((g - Eigen::VectorXd(q)).cwiseAbs().maxCoeff(), 1e-9) << "sample " << k;
    }
  }
  EXPECT_NEAR(g(5), 300 * kRadPerDeg, 1e-9);  // unwrapped, not folded to -60 deg
}

TEST(ArmJointLimitConstraint, AContinuationPastALimitIsReportedBeyondItsBound) {
  const SerialArm arm = densoVs6556g();
  const Pose eMc = constraintHandEye();
  // J4 runs from 150 to 230 deg: past its +190 deg limit; the folded value -130 deg would be
  // inside the range but is not reachable continuously.
  auto path = [](double s) { return jointsFromDegrees({0, 20, 40, 150 + 80 * s, 40, 0}); };
  ArmJointLimitConstraint c(arm, eMc, path(0.0));
  Eigen::VectorXd lo(6), up(6), g(6);
  c.bounds(lo, up);
  c.reset();
  for (int k = 0; k <= 80; ++k) ASSERT_TRUE(c.evaluate(arm.fk(path(k / 80.0)) * eMc, g));
  EXPECT_NEAR(g(3), 230 * kRadPerDeg, 1e-9);
  EXPECT_GT(g(3), up(3));
  // Started on another branch (elbow flipped), the same poses give other joint values.
  const IkSolutions all = arm.ikAll(arm.fk(path(0.0)), path(0.0), IkLimits::Ignore);
  JointVector other;
  for (int s = 0; s < all.count; ++s)
    if (all.solution[static_cast<std::size_t>(s)].branch.elbow == -1 &&
        all.solution[static_cast<std::size_t>(s)].branch.shoulder == 1)
      other = all.solution[static_cast<std::size_t>(s)].q;
  ASSERT_EQ(other.size(), 6);
  c.setStart(other);
  c.reset();
  ASSERT_TRUE(c.evaluate(arm.fk(path(0.0)) * eMc, g));
  EXPECT_LT((g - Eigen::VectorXd(other)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ArmJointLimitConstraint, MarginShrinksTheBoundsAndUnreachablePosesFail) {
  const SerialArm arm = densoVs6556g();
  ArmJointLimitConstraint c(arm, constraintHandEye(), JointVector::Zero(6), 5 * kRadPerDeg);
  Eigen::VectorXd lo(6), up(6), g(6);
  c.bounds(lo, up);
  EXPECT_NEAR(lo(0), -165 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(up(4), 115 * kRadPerDeg, 1e-12);
  Pose far = Pose::Identity();
  far.translation() << 2.0, 0.0, 0.5;
  c.reset();
  EXPECT_FALSE(c.evaluate(far, g));
  EXPECT_EQ(c.lastStatus(), IkStatus::OutOfReach);
  EXPECT_THROW(ArmJointLimitConstraint(arm, constraintHandEye(), JointVector::Zero(5)), InvalidArgument);
  EXPECT_THROW(ArmJointLimitConstraint(arm, constraintHandEye(), JointVector::Zero(6), -1.0), InvalidArgument);
  EXPECT_THROW(ArmJointLimitConstraint(arm, constraintHandEye(), JointVector::Zero(6), 2.1), InvalidArgument);  // J2 spans 4.1 rad
}

TEST(Workspace, PolarCoordinatesOfHandComputedPoints) {
  const Vector3d o = Vector3d::Zero();
  EXPECT_LT((polarCoordinates({1, 0, 0}, o) - Vector3d(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((polarCoordinates({0, 0, 2}, o) - Vector3d(2, kPi / 2, 0)).norm(), 1e-15);
  EXPECT_LT((polarCoordinates({1, 1, std::sqrt(2.0)}, o) - Vector3d(2, kPi / 4, kPi / 4)).norm(), 1e-15);
  EXPECT_LT((polarCoordinates({-1, 0, -1}, o) - Vector3d(std::sqrt(2.0), -kPi / 4, kPi)).norm(), 1e-15);
  // Around another centre; eq 18 maps back to the point.
  const Vector3d c(0.1, -0.2, 0.3), p(0.5, 0.4, -0.1);
  const Vector3d g = polarCoordinates(p, c);
  const Vector3d back = c + g(0) * Vector3d(std::cos(g(1)) * std::cos(g(2)),
                                            std::cos(g(1)) * std::sin(g(2)), std::sin(g(1)));
  EXPECT_LT((back - p).norm(), 1e-15);
}

TEST(Workspace, DefaultRadiusBoundsEveryCameraPositionOfTheArm) {
  const SerialArm arm = densoVs6556g();
  const Pose eMc = constraintHandEye();
  const WorkspaceBounds w = defaultWorkspace(arm, eMc);
  EXPECT_EQ(w.validate(), "");
  EXPECT_NEAR(w.radius_max, arm.wristCentreReach() + (eMc.translation() - Vector3d(0, 0, -0.08)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(w.elevation_min, 0.0);
  std::mt19937_64 rng(21);
  double farthest = 0.0;
  for (int k = 0; k < 20000; ++k) {
    JointVector q(6);
    for (int i = 0; i < 6; ++i)
      q(i) = std::uniform_real_distribution<double>(arm.lowerLimits()(i), arm.upperLimits()(i))(rng);
    farthest = std::max(farthest, (arm.fk(q) * eMc).translation().norm());
  }
  EXPECT_LE(farthest, w.radius_max);
  EXPECT_GT(farthest, w.radius_max - 0.1);  // and it is not a loose bound
}

TEST(Workspace, ConstraintValuesBoundsAndMargins) {
  WorkspaceBounds w;
  w.radius_max = 0.9;
  w.elevation_min = 10 * kRadPerDeg;
  w.elevation_max = 80 * kRadPerDeg;
  w.azimuth_min = -90 * kRadPerDeg;
  w.azimuth_max = 45 * kRadPerDeg;
  WorkspaceConstraint c(w);
  Eigen::VectorXd lo(3), up(3), g(3);
  c.bounds(lo, up);
  EXPECT_LT((lo - Eigen::Vector3d(0, 10 * kRadPerDeg, -90 * kRadPerDeg)).norm(), 1e-15);
  EXPECT_LT((up - Eigen::Vector3d(0.9, 80 * kRadPerDeg, 45 * kRadPerDeg)).norm(), 1e-15);
  EXPECT_EQ(c.name(0), "workspace_radius");
  Pose bMc = Pose::Identity();
  bMc.translation() << 0.3, 0.3, 0.3 * std::sqrt(2.0);
  ASSERT_TRUE(c.evaluate(bMc, g));
  EXPECT_LT((g - Eigen::Vector3d(0.6, kPi / 4, kPi / 4)).norm(), 1e-15);
  EXPECT_NEAR(workspaceMargin(w, bMc.translation()), 0.0, 1e-15);  // azimuth exactly at 45 deg
  EXPECT_NEAR(workspaceMargin(w, {0.5, 0.0, 0.5 * std::tan(30 * kRadPerDeg)}), 0.9 - 0.5 / std::cos(30 * kRadPerDeg), 1e-12);
  EXPECT_NEAR(workspaceMargin(w, {0.5, 0.0, -0.1}), std::atan2(-0.1, 0.5) - 10 * kRadPerDeg, 1e-12);
  EXPECT_LT(workspaceMargin(w, {1.0, 0.0, 0.2}), 0.0);
  bMc.translation().x() = kNaN;
  EXPECT_FALSE(c.evaluate(bMc, g));
}

TEST(Workspace, BadBoundsThrowNamingTheField) {
  WorkspaceBounds w;
  w.radius_max = 0.0;
  EXPECT_NE(w.validate().find("radius_max"), std::string::npos);
  EXPECT_THROW(WorkspaceConstraint{w}, InvalidArgument);
  w = WorkspaceBounds{};
  w.elevation_min = 1.0;
  w.elevation_max = 0.5;
  EXPECT_NE(w.validate().find("elevation_min"), std::string::npos);
  w = WorkspaceBounds{};
  w.azimuth_max = 4.0;
  EXPECT_NE(w.validate().find("azimuth_max"), std::string::npos);
}

// Issue 25, C3: with the default azimuth [-180, 180] deg (every direction) a path across the
// back of the base (azimuth +-180 deg) met a wall there.
TEST(Workspace, AFullCircleOfAzimuthHasNoSeamAtPlusMinus180Degrees) {
  const WorkspaceBounds w;  // azimuth [-180, 180] deg
  WorkspaceConstraint c(w);
  Eigen::VectorXd lo(3), up(3), g_left(3), g_right(3);
  c.bounds(lo, up);
  Pose a = Pose::Identity(), b = Pose::Identity();
  a.translation() << 0.5 * std::cos(179.9 * kRadPerDeg), 0.5 * std::sin(179.9 * kRadPerDeg), 0.3;
  b.translation() << 0.5 * std::cos(-179.9 * kRadPerDeg), 0.5 * std::sin(-179.9 * kRadPerDeg), 0.3;
  ASSERT_TRUE(c.evaluate(a, g_left));
  ASSERT_TRUE(c.evaluate(b, g_right));
  // Both points are far inside the azimuth bounds (no wall 0.1 deg away).
  for (const Eigen::VectorXd* g : {&g_left, &g_right}) {
    EXPECT_GT((*g)(2) - lo(2), 1.0) << (*g)(2);
    EXPECT_GT(up(2) - (*g)(2), 1.0) << (*g)(2);
  }
  // The margin is the elevation's or the radius's, not the azimuth's.
  for (const Pose* p : {&a, &b}) {
    const WorkspacePosition pos = workspacePosition(w, p->translation());
    EXPECT_NE(pos.nearest, WorkspaceBound::AzimuthMin);
    EXPECT_NE(pos.nearest, WorkspaceBound::AzimuthMax);
    EXPECT_GT(workspaceMargin(w, p->translation()), 0.1);
  }
}

TEST(Workspace, APartialAzimuthRangeAcrossTheBackOfTheBaseIsOneInterval) {
  WorkspaceBounds w;
  w.azimuth_min = 90 * kRadPerDeg;  // 90 .. 180 .. 270 (= -90) deg
  w.azimuth_max = 270 * kRadPerDeg;
  ASSERT_EQ(w.validate(), "");
  WorkspaceConstraint c(w);
  Eigen::VectorXd lo(3), up(3), g1(3), g2(3);
  c.bounds(lo, up);
  auto at = [](double az_deg) {
    Pose p = Pose::Identity();
    p.translation() << 0.5 * std::cos(az_deg * kRadPerDeg), 0.5 * std::sin(az_deg * kRadPerDeg), 0.3;
    return p;
  };
  ASSERT_TRUE(c.evaluate(at(179.9), g1));
  ASSERT_TRUE(c.evaluate(at(-179.9), g2));
  EXPECT_NEAR(g2(2) - g1(2), 0.2 * kRadPerDeg, 1e-9);  // continuous across +-180 deg
  EXPECT_GT(g1(2), lo(2));
  EXPECT_LT(g2(2), up(2));
  EXPECT_GT(workspaceMargin(w, at(-170).translation()), 0.0);  // inside (190 deg)
  EXPECT_GT(workspaceMargin(w, at(100).translation()), 0.0);
  const WorkspacePosition out = workspacePosition(w, at(0).translation());
  EXPECT_FALSE(out.inside());
  EXPECT_TRUE(out.nearest == WorkspaceBound::AzimuthMin || out.nearest == WorkspaceBound::AzimuthMax);
  EXPECT_NEAR(out.nearestMargin(), -90 * kRadPerDeg, 1e-9);
  // More than a full circle is refused.
  w.azimuth_max = w.azimuth_min + 361 * kRadPerDeg;
  EXPECT_NE(w.validate().find("azimuth_max"), std::string::npos);
}

namespace {
/// Central differences of a constraint's values along camera body twists at bMc.
Eigen::Matrix<double, Eigen::Dynamic, 6> fdAlongBodyTwists(TrajectoryConstraint& c, const Pose& bMc) {
  const int n = c.size();
  Eigen::Matrix<double, Eigen::Dynamic, 6> F(n, 6);
  Eigen::VectorXd gp(n), gm(n);
  for (int j = 0; j < 6; ++j) {
    Vector6d xi = Vector6d::Zero();
    xi(j) = 1e-6;
    c.reset();
    EXPECT_TRUE(c.evaluate(bMc * expSE3(xi), gp));
    c.reset();
    EXPECT_TRUE(c.evaluate(bMc * expSE3(-xi), gm));
    F.col(j) = (gp - gm) / 2e-6;
  }
  return F;
}
}  // namespace

TEST(ArmConstraintDerivatives, JointLimitDerivativeMatchesFiniteDifferencesOfTheIk) {
  const SerialArm arm = densoVs6556g();
  Pose eMc = Pose::Identity();
  eMc.translation() << 0.0, 0.0, 0.06;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int k = 0; k < 30; ++k) {
    JointVector q(6);
    for (int i = 0; i < 6; ++i) q(i) = 0.5 * (arm.lowerLimits()(i) + arm.upperLimits()(i)) + 0.6 * u(rng);
    q(4) = 0.6 + 0.5 * std::abs(u(rng));  // away from the wrist singularity
    const Pose bMc = arm.fk(q) * eMc;
    ArmJointLimitConstraint c(arm, eMc, q);
    Eigen::VectorXd g(6);
    c.reset();
    ASSERT_TRUE(c.evaluate(bMc, g));
    Eigen::Matrix<double, Eigen::Dynamic, 6> D(6, 6);
    ASSERT_TRUE(c.derivative(D));
    const auto F = fdAlongBodyTwists(c, bMc);
    EXPECT_LT((D - F).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, F.cwiseAbs().maxCoeff())) << "config " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 30);
}

TEST(ArmConstraintDerivatives, WorkspaceDerivativeMatchesFiniteDifferences) {
  const SerialArm arm = densoVs6556g();
  WorkspaceConstraint c(defaultWorkspace(arm, Pose::Identity()));
  std::mt19937_64 rng(4);
  for (int k = 0; k < 30; ++k) {
    const Pose bMc = poseFromTranslationRotationVector(
        Vector3d(0.5 * std::cos(k), 0.5 * std::sin(k), 0.1 + 0.01 * k), Vector3d(0.3 * std::sin(2.0 * k), 0.2, -0.1 * k));
    Eigen::VectorXd g(3);
    ASSERT_TRUE(c.evaluate(bMc, g));
    Eigen::Matrix<double, Eigen::Dynamic, 6> D(3, 6);
    ASSERT_TRUE(c.derivative(D));
    const auto F = fdAlongBodyTwists(c, bMc);
    EXPECT_LT((D - F).cwiseAbs().maxCoeff(), 1e-7) << "pose " << k;
  }
}

TEST(ArmConstraintDerivatives, NoDerivativeBeforeAnEvaluationOrAtASingularity) {
  const SerialArm arm = densoVs6556g();
  ArmJointLimitConstraint c(arm, Pose::Identity(), jointsFromDegrees({0, 10, 20, 0, 0, 0}));
  Eigen::Matrix<double, Eigen::Dynamic, 6> D(6, 6);
  c.reset();
  EXPECT_FALSE(c.derivative(D));  // nothing evaluated yet
  // theta_5 = 0: wrist singularity, eJe is not invertible.
  Eigen::VectorXd g(6);
  ASSERT_TRUE(c.evaluate(arm.fk(jointsFromDegrees({0, 10, 20, 0, 0, 0})), g));
  EXPECT_FALSE(c.derivative(D));
}
