#include "test_helpers.hpp"
#include "vservo/features/point.hpp"
#include "vservo/geometry/se3.hpp"

using namespace vservo;
using vservo::testing::numericJacobian;
using vservo::testing::relativeError;

namespace {
// Normalised coordinates of the world point wP seen by a camera at wMc moved by the body
// displacement xi (twist * time): s(xi) = proj((wMc exp(xi))^-1 wP).
Eigen::VectorXd projectAfterMotion(const Pose& wMc, const Vector3d& wP, const Vector6d& xi) {
  const Vector3d cP = (wMc * expSE3(xi)).inverse() * wP;
  return Vector2d(cP.x() / cP.z(), cP.y() / cP.z());
}
}  // namespace

TEST(PointFeature, InteractionMatrixMatchesFiniteDifferencesOfMovingCamera) {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 50; ++k) {
    const Pose wMc = vservo::testing::randomPose(rng, 0.3, 0.5);
    std::uniform_real_distribution<double> u(-0.4, 0.4);
    const Vector3d cP(u(rng), u(rng), 0.5 + std::abs(u(rng)) * 3.0);
    const Vector3d wP = wMc * cP;
    const Eigen::MatrixXd J = numericJacobian(
        [&](const Vector6d& xi) { return projectAfterMotion(wMc, wP, xi); }, Vector6d::Zero().eval(), 1e-6);
    const Matrix26d L = pointInteractionMatrix(cP.x() / cP.z(), cP.y() / cP.z(), cP.z());
    EXPECT_LT(relativeError(L, J), 1e-6) << "L=\n" << L << "\nFD=\n" << J;
  }
}

TEST(PointFeature, WritesIntoRowsOfAStackedMatrix) {
  Eigen::Matrix<double, Eigen::Dynamic, 6> L = Eigen::Matrix<double, Eigen::Dynamic, 6>::Zero(6, 6);
  pointInteraction(0.1, 0.2, 2.0, L.middleRows<2>(2));
  EXPECT_TRUE(L.topRows<2>().isZero());
  EXPECT_TRUE(L.bottomRows<2>().isZero());
  EXPECT_LT((L.middleRows<2>(2) - pointInteractionMatrix(0.1, 0.2, 2.0)).norm(), 1e-16);
}

TEST(PointFeature, InteractionRateMatchesFiniteDifferenceAlongMotion) {
  // d/dt L(x(t), y(t), Z(t)) along a constant twist, against pointInteractionRate.
  const Pose wMc = Pose::Identity();
  const Vector3d wP(0.12, -0.08, 0.9);
  Twist cV;
  cV << 0.05, -0.02, 0.1, 0.2, -0.1, 0.3;
  auto state = [&](double t) {
    const Vector3d cP = integrateBodyTwist(wMc, cV, t).inverse() * wP;
    return Vector3d(cP.x() / cP.z(), cP.y() / cP.z(), cP.z());
  };
  const double h = 1e-6;
  const Vector3d s0 = state(0.0);
  const Vector3d sd = (state(h) - state(-h)) / (2 * h);
  const Matrix26d Lp = pointInteractionMatrix(state(h).x(), state(h).y(), state(h).z());
  const Matrix26d Lm = pointInteractionMatrix(state(-h).x(), state(-h).y(), state(-h).z());
  const Matrix26d Ld_fd = (Lp - Lm) / (2 * h);
  Matrix26d Ld;
  pointInteractionRate(s0.x(), s0.y(), s0.z(), sd.x(), sd.y(), sd.z(), Ld);
  EXPECT_LT(relativeError(Ld, Ld_fd), 1e-6);
  // Z_dot from the closed form used by AIBVS: Z_dot = -vz + Z (x wy - y wx)... in the camera
  // frame: Z_dot = -v_z - (w x P)_z = -vz - (wx Y - wy X).
  const double Zdot = -cV(2) - (cV(3) * s0.y() * s0.z() - cV(4) * s0.x() * s0.z());
  EXPECT_NEAR(sd.z(), Zdot, 1e-8);
}
