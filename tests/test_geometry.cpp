#include <cmath>
#include <numbers>

#include "test_helpers.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;
using vservo::testing::randomPose;

TEST(Se3, ExpOfLogIsIdentityMapOnRandomPoses) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 200; ++k) {
    const Pose M = randomPose(rng, 2.0, 3.0);
    const Pose M2 = expSE3(logSE3(M));
    EXPECT_LT((M.matrix() - M2.matrix()).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(Se3, ExpMatchesMatrixExponentialSeries) {
  // exp of the 4x4 twist matrix by a long Taylor series (scaling and squaring).
  Vector6d xi;
  xi << 0.3, -0.2, 0.5, 0.7, -0.4, 1.1;
  Matrix4d X = Matrix4d::Zero();
  X.topLeftCorner<3, 3>() = skew(xi.tail<3>());
  X.topRightCorner<3, 1>() = xi.head<3>();
  const Matrix4d Xs = X / 1024.0;
  Matrix4d E = Matrix4d::Identity(), term = Matrix4d::Identity();
  for (int i = 1; i < 20; ++i) {
    term = term * Xs / i;
    E += term;
  }
  for (int i = 0; i < 10; ++i) E = E * E;
  EXPECT_LT((expSE3(xi).matrix() - E).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Se3, ExpNearZeroUsesAccurateSeries) {
  Vector6d xi;
  xi << 1e-3, 2e-3, -1e-3, 1e-7, -2e-7, 3e-7;
  const Pose M = expSE3(xi);
  EXPECT_LT((M.translation() - xi.head<3>()).norm(), 1e-9);
  EXPECT_LT((logSE3(M) - xi).norm(), 1e-15);
}

TEST(Se3, IntegrateBodyTwistMatchesHelixClosedForm) {
  // Constant body twist: rotation w about z and velocity v along z and x. Closed form: the
  // frame turns by w t about z while its origin follows a helix of radius |vx|/w.
  const double w = 0.8, vx = 0.3, vz = 0.1, dt = 0.37;
  Twist cV;
  cV << vx, 0.0, vz, 0.0, 0.0, w;
  const Pose M = integrateBodyTwist(Pose::Identity(), cV, dt);
  const double a = w * dt;
  const Vector3d expected_t(vx / w * std::sin(a), vx / w * (1.0 - std::cos(a)), vz * dt);
  EXPECT_LT((M.translation() - expected_t).norm(), 1e-14);
  EXPECT_NEAR(rotationAngle(M.linear()), a, 1e-14);
  // Integrating in many small steps gives the same pose (group property).
  Pose N = Pose::Identity();
  for (int i = 0; i < 1000; ++i) N = integrateBodyTwist(N, cV, dt / 1000.0);
  EXPECT_LT((N.matrix() - M.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Se3, TwistTransformMapsBodyTwistToOtherFrame) {
  // Velocity of a frame e rigidly attached to c: moving c by cV for dt equals moving e by
  // eV = eVc cV, with eVc = twistTransform(eMc).
  std::mt19937_64 rng(3);
  const Pose cMe = randomPose(rng, 0.5, 2.0);
  const Pose wMc = randomPose(rng, 1.0, 2.0);
  Twist cV;
  cV << 0.1, -0.2, 0.05, 0.3, 0.2, -0.4;
  const Twist eV = twistTransform(cMe.inverse()) * cV;
  const double dt = 1e-3;
  const Pose wMe_a = integrateBodyTwist(wMc, cV, dt) * cMe;
  const Pose wMe_b = integrateBodyTwist(wMc * cMe, eV, dt);
  EXPECT_LT((wMe_a.matrix() - wMe_b.matrix()).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Se3, RotationAngleAndRpy) {
  EXPECT_NEAR(rotationAngle(rotationFromRpy(0, 0, kPi)), kPi, 1e-12);
  EXPECT_NEAR(rotationAngle(rotationFromRpy(0.3, 0, 0)), 0.3, 1e-14);
  const Matrix3d R = rotationFromRpy(0.1, 0.2, 0.3);
  const Matrix3d expected = (Eigen::AngleAxisd(0.3, Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(0.2, Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.1, Vector3d::UnitX())).toRotationMatrix();
  EXPECT_LT((R - expected).norm(), 1e-15);
  EXPECT_LT((expSO3(logSO3(R)) - R).norm(), 1e-14);
}

TEST(Camera, PixelNormalisedRoundTrip) {
  CameraIntrinsics cam{800, 780, 320.5, 241.25, 640, 480};
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-50, 700);
  for (int k = 0; k < 100; ++k) {
    const Vector2d uv(u(rng), u(rng));
    EXPECT_LT((cam.toPixel(cam.toNormalized(uv)) - uv).norm(), 1e-12);
  }
  EXPECT_LT((cam.K() * cam.Kinv() - Matrix3d::Identity()).norm(), 1e-15);
}

TEST(Camera, FromMetricMatchesTableOne) {
  // Keshmiri & Xie, Table I: f = 0.004 m, 110000 px/m -> 440 px.
  const auto cam = CameraIntrinsics::fromMetric(0.004, 110000, 110000, 120, 187, 320, 240);
  EXPECT_DOUBLE_EQ(cam.fx, 440.0);
  EXPECT_DOUBLE_EQ(cam.fy, 440.0);
  EXPECT_TRUE(cam.validate().empty());
}

TEST(Camera, ValidateNamesTheBadParameter) {
  CameraIntrinsics cam{800, 800, 320, 240, 640, 480};
  cam.fx = -1;
  EXPECT_NE(cam.validate().find("fx"), std::string::npos);
  cam = {800, 800, 320, 240, 0, 480};
  EXPECT_NE(cam.validate().find("width"), std::string::npos);
  cam = {800, kNaN, 320, 240, 640, 480};
  EXPECT_NE(cam.validate().find("fy"), std::string::npos);
}

TEST(Camera, ProjectionReportsVisibility) {
  CameraIntrinsics cam{800, 800, 320, 240, 640, 480};
  const Projection in = project(cam, {0.1, -0.05, 1.0});
  EXPECT_EQ(in.visibility, Visibility::InView);
  EXPECT_NEAR(in.uv.x(), 400.0, 1e-12);
  EXPECT_NEAR(in.uv.y(), 200.0, 1e-12);
  EXPECT_NEAR(in.xy.x(), 0.1, 1e-15);
  EXPECT_EQ(project(cam, {1.0, 0.0, 1.0}).visibility, Visibility::OutsideImage);
  EXPECT_EQ(project(cam, {0.0, 0.0, -1.0}).visibility, Visibility::BehindCamera);
  EXPECT_EQ(project(cam, {0.0, 0.0, 0.0}).visibility, Visibility::BehindCamera);
  // Issue 25 P5: NaN in, NaN out - never a pixel of 0 for a point that was not projected.
  EXPECT_FALSE(project(cam, {0.0, 0.0, -1.0}).uv.allFinite());
  EXPECT_FALSE(project(cam, {0.0, 0.0, -1.0}).xy.allFinite());
  for (const Vector3d& bad : {Vector3d(kNaN, 0.0, 1.0), Vector3d(0.0, kInf, 1.0), Vector3d(0.0, 0.0, kNaN)}) {
    const Projection p = project(cam, bad);
    EXPECT_EQ(p.visibility, Visibility::NotFinite) << bad.transpose();
    EXPECT_TRUE(p.uv.array().isNaN().all() && p.xy.array().isNaN().all() && std::isnan(p.Z)) << bad.transpose();
  }
  EXPECT_EQ(toString(Visibility::NotFinite), "not_finite");
}

TEST(Se3Jacobians, LeftJacobianOfSo3MatchesFiniteDifferencesOfExpIncludingTheSeriesBranch) {
  // d/dh log(expSO3(phi + h e_j) expSO3(phi)^T) at h = 0 is column j of J_l(phi).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double scale : {1e-4, 0.03, 0.5, 2.0, 3.0}) {
    for (int k = 0; k < 5; ++k) {
      Vector3d phi(u(rng), u(rng), u(rng));
      phi *= scale / phi.norm();
      const Matrix3d R0t = expSO3(phi).transpose();
      Matrix3d Jfd;
      const double h = 1e-6;
      for (int j = 0; j < 3; ++j) {
        const Vector3d d = Vector3d::Unit(j) * h;
        Jfd.col(j) = (logSO3(expSO3(phi + d) * R0t) - logSO3(expSO3(phi - d) * R0t)) / (2.0 * h);
      }
      EXPECT_LT((leftJacobianSO3(phi) - Jfd).cwiseAbs().maxCoeff(), 1e-8) << "|phi| = " << scale;
    }
  }
}

TEST(Se3Jacobians, RightJacobianOfSe3MatchesFiniteDifferencesOfExpInTheSeriesAndClosedFormBranches) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector6d> xis;
  for (int k = 0; k < 30; ++k) {
    Vector6d xi;
    for (int j = 0; j < 6; ++j) xi(j) = u(rng);
    xi.tail<3>() *= (k % 3 == 0) ? 1e-3 : (k % 3 == 1 ? 0.03 : 2.0);  // small, series edge, large
    xis.push_back(xi);
  }
  xis.push_back((Vector6d() << 0.3, -0.2, 0.1, 0, 0, 0).finished());  // pure translation
  for (const Vector6d& xi : xis) {
    const Matrix6d Jr = rightJacobianSE3(xi);
    Matrix6d Jn;
    const Pose Minv = expSE3(xi).inverse();
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      Vector6d d = Vector6d::Zero();
      d(j) = h;
      Jn.col(j) = (logSE3(Minv * expSE3(xi + d)) - logSE3(Minv * expSE3(xi - d))) / (2 * h);
    }
    EXPECT_LT(vservo::testing::relativeError(Jr, Jn), 1e-6) << xi.transpose();
  }
}

