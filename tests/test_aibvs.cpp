// AIBVS (acceleration-command IBVS): the interaction-matrix rate against finite differences, the
// critically damped closed-form error response on a free-flying camera driven by the commanded
// acceleration, statuses and settings.
#include <cmath>
#include <iostream>

#include "test_helpers.hpp"
#include "vservo/control/aibvs.hpp"
#include "vservo/core/error.hpp"
#include "vservo/features/point.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {
Eigen::Matrix3Xd squareTarget() {
  Eigen::Matrix3Xd oP(3, 4);
  oP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  return oP;
}

void observe(const Pose& cMo, const Eigen::Matrix3Xd& oP, Eigen::Matrix2Xd& xy, Eigen::VectorXd& Z) {
  for (Eigen::Index i = 0; i < oP.cols(); ++i) {
    const Vector3d p = cMo * Vector3d(oP.col(i));
    xy.col(i) << p.x() / p.z(), p.y() / p.z();
    Z(i) = p.z();
  }
}

struct Response {
  double max_deviation = 0.0;  ///< max over time and components of |e - e_closed_form| / max|e0|
  double final_error = 0.0;    ///< |e| at the end
  double initial_error = 0.0;
};

/// Free-flying camera (state oMc, body twist V) under the AIBVS acceleration at step dt: the twist
/// is integrated exactly (V += A dt, A held over the step) and the pose with the mean twist of the
/// step (exact for the first Magnus term; error O(dt^3) per step).
Response simulate(double kp, const Pose& cMo0, const Pose& cdMo, const Twist& V0, double T, double dt) {
  const Eigen::Matrix3Xd oP = squareTarget();
  Eigen::Matrix2Xd xy(2, 4), xy_star(2, 4);
  Eigen::VectorXd Z(4), Zs(4);
  observe(cdMo, oP, xy_star, Zs);
  AibvsSettings s;
  s.kp = kp;
  PointAibvs ctl(s, 4);
  ctl.setDesired(xy_star);
  const double w = std::sqrt(kp);
  Pose oMc = cMo0.inverse();
  Twist V = V0;
  observe(cMo0, oP, xy, Z);
  Eigen::VectorXd e0(8), ed0(8);
  Twist A;
  EXPECT_EQ(ctl.step(xy, Z, V, A), StepStatus::Ok);
  e0 = ctl.error();
  ed0 = ctl.errorRate();
  Response r;
  r.initial_error = e0.norm();
  const double scale = e0.cwiseAbs().maxCoeff();
  for (double t = 0.0; t < T; t += dt) {
    observe(oMc.inverse(), oP, xy, Z);
    EXPECT_EQ(ctl.step(xy, Z, V, A), StepStatus::Ok);
    const Eigen::VectorXd cf = (e0 + (ed0 + w * e0) * t) * std::exp(-w * t);
    r.max_deviation = std::max(r.max_deviation, (ctl.error() - cf).cwiseAbs().maxCoeff() / scale);
    oMc = integrateBodyTwist(oMc, V + 0.5 * dt * A, dt);
    V += A * dt;
  }
  observe(oMc.inverse(), oP, xy, Z);
  r.final_error = (Eigen::Map<const Eigen::VectorXd>(xy.data(), 8) -
                   Eigen::Map<const Eigen::VectorXd>(xy_star.data(), 8)).norm();
  return r;
}
}  // namespace

TEST(Aibvs, InteractionRateMatchesFiniteDifferenceAlongTheMotion) {
  const Eigen::Matrix3Xd oP = squareTarget();
  std::mt19937_64 rng(8);
  for (int k = 0; k < 20; ++k) {
    const Pose cMo = vservo::testing::randomPose(rng, 0.05, 0.3) *
                     poseFromTranslationRotationVector({0, 0, 0.8}, Vector3d::Zero());
    const Twist V = (Twist() << 0.1, -0.05, 0.2, 0.3, -0.2, 0.4).finished() * (0.5 + 0.05 * k);
    Eigen::Matrix2Xd xy(2, 4);
    Eigen::VectorXd Z(4);
    observe(cMo, oP, xy, Z);
    AibvsSettings s;
    PointAibvs ctl(s, 4);
    ctl.setDesired(xy);
    Twist A;
    ASSERT_EQ(ctl.step(xy, Z, V, A), StepStatus::Ok);
    const double h = 1e-6;
    const auto Lat = [&](double tau) {
      const Pose c2Mo = expSE3(V * tau).inverse() * cMo;
      Eigen::Matrix2Xd q(2, 4);
      Eigen::VectorXd Zq(4);
      observe(c2Mo, oP, q, Zq);
      Eigen::Matrix<double, Eigen::Dynamic, 6> L(8, 6);
      for (int i = 0; i < 4; ++i) pointInteraction(q(0, i), q(1, i), Zq(i), L.middleRows<2>(2 * i));
      return L;
    };
    const Eigen::MatrixXd Ld = (Lat(h) - Lat(-h)) / (2 * h);
    EXPECT_LT(vservo::testing::relativeError(ctl.interactionRate(), Ld), 1e-6);
    EXPECT_LT((ctl.errorRate() - ctl.interactionMatrix() * V).norm(), 1e-15);
  }
}

TEST(Aibvs, ErrorFollowsCriticallyDampedClosedFormFromRest) {
  const Pose cdMo = poseFromTranslationRotationVector({0, 0, 0.75}, Vector3d::Zero());
  const Pose cMo = poseFromTranslationRotationVector({0.03, -0.02, 0.8}, {0.05, -0.04, 0.15});
  for (double kp : {1.0, 4.0}) {
    const Response r = simulate(kp, cMo, cdMo, Twist::Zero(), 12.0, 1e-3);
    std::cout << "[aibvs] kp = " << kp << ": max deviation from (e0 + w e0 t) exp(-w t) = "
              << r.max_deviation * 100 << " % of max|e0|, final |e| " << r.final_error << "\n";
    EXPECT_LT(r.max_deviation, 0.03);
    EXPECT_LT(r.final_error, 1e-3 * r.initial_error);
  }
}

TEST(Aibvs, ErrorFollowsClosedFormWithInitialVelocity) {
  const Pose cdMo = poseFromTranslationRotationVector({0, 0, 0.75}, Vector3d::Zero());
  const Pose cMo = poseFromTranslationRotationVector({0.02, -0.02, 0.78}, {0.03, -0.02, 0.1});
  const Twist V0 = (Twist() << 0.01, 0.005, -0.01, 0.02, 0.01, -0.03).finished();
  const Response r = simulate(4.0, cMo, cdMo, V0, 10.0, 1e-3);
  std::cout << "[aibvs] with V0: max deviation " << r.max_deviation * 100 << " %\n";
  EXPECT_LT(r.max_deviation, 0.03);
  EXPECT_LT(r.final_error, 1e-3 * r.initial_error);
}

TEST(Aibvs, DefaultDampingIsCritical) {
  AibvsSettings s;
  s.kp = 9.0;
  EXPECT_DOUBLE_EQ(s.dampingGain(), 6.0);
  s.kv = 1.5;
  EXPECT_DOUBLE_EQ(s.dampingGain(), 1.5);
}

TEST(Aibvs, BadInputGivesStatusAndZeroAcceleration) {
  PointAibvs ctl(AibvsSettings{}, 4);
  Eigen::Matrix2Xd xy(2, 4);
  xy << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  ctl.setDesired(xy * 1.1);
  Eigen::VectorXd Z = Eigen::VectorXd::Constant(4, 0.5);
  Twist A = Twist::Ones(), V = Twist::Zero();
  ASSERT_EQ(ctl.step(xy, Z, V, A), StepStatus::Ok);
  EXPECT_GT(A.norm(), 0.0);
  V(3) = kNaN;
  EXPECT_EQ(ctl.step(xy, Z, V, A), StepStatus::NotFinite);
  EXPECT_EQ(A, Twist::Zero());
  V.setZero();
  Z(2) = -0.1;
  A.setOnes();
  EXPECT_EQ(ctl.step(xy, Z, V, A), StepStatus::FeatureLost);
  EXPECT_EQ(A, Twist::Zero());
  Z.setConstant(0.5);
  Eigen::Matrix2Xd same = Eigen::Matrix2Xd::Constant(2, 4, 0.05);  // all points coincide
  A.setOnes();
  EXPECT_EQ(ctl.step(same, Z, V, A), StepStatus::Singular);
  EXPECT_EQ(A, Twist::Zero());
  // A wrong point count is a programming error, not a lost feature.
  EXPECT_EQ(ctl.step(Eigen::Matrix2Xd::Zero(2, 3), Z, V, A), StepStatus::InvalidInput);
}

TEST(Aibvs, BadSettingsThrowNamingTheField) {
  AibvsSettings s;
  s.kp = 0.0;
  try {
    PointAibvs c(s, 4);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("kp"), std::string::npos);
  }
  s.kp = 1.0;
  s.kv = -1.0;
  EXPECT_THROW(PointAibvs(s, 4), InvalidArgument);
  EXPECT_THROW(PointAibvs(AibvsSettings{}, 0), InvalidArgument);
  PointAibvs c(AibvsSettings{}, 4);
  EXPECT_THROW(c.setDesired(Eigen::Matrix2Xd::Zero(2, 3)), InvalidArgument);
}
