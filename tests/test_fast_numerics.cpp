// The numerics written out for speed (issue 16, docs/performance.md "Issue 16") against their
// straightforward Eigen references: the normal equations and their exact 1-norm condition, the
// leg direction of the both-rods reconstruction under noise against an SVD of the stacked
// normals, pixelLine and rotateUnit against the matrix forms, and the kinematic I4R's
// extrapolated forward-kinematics start against a cold start.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <numbers>
#include <random>

#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/control/least_squares.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/i4r_robot.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

Pose lookingDown() {
  Pose cMb = Pose::Identity();
  cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
  return cMb;
}
CameraIntrinsics notesCamera() { return {600, 600, 512, 384, 1024, 768}; }

template <int Cols>
double exactNormalCondition(const Eigen::Matrix<double, Eigen::Dynamic, Cols>& A) {
  const Eigen::Matrix<double, Cols, Cols> M = A.transpose() * A;
  const Eigen::Matrix<double, Cols, Cols> Minv = M.fullPivLu().inverse();
  const double n = M.cwiseAbs().colwise().sum().maxCoeff(), ni = Minv.cwiseAbs().colwise().sum().maxCoeff();
  return std::sqrt(n * ni);
}
}  // namespace

TEST(FastNumerics, NormalEquationsSolveAndExactConditionMatchTheReferences) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  int checked = 0;
  for (int rows : {6, 8, 16, 48}) {
    for (double spread : {1.0, 1e-2}) {  // well and moderately conditioned
      Eigen::Matrix<double, Eigen::Dynamic, 6> A(rows, 6);
      Eigen::VectorXd b(rows);
      for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
      A.col(5) = A.col(4) + spread * A.col(5);
      for (Eigen::Index i = 0; i < rows; ++i) b(i) = g(rng);
      LeastSquares<6> ls(rows, InverseSettings{});
      Vector6d x;
      const InverseReport& r = ls.solve(A, b, x);
      ASSERT_FALSE(r.used_svd) << rows << " rows, spread " << spread;
      const Vector6d ref = A.colPivHouseholderQr().solve(b);
      EXPECT_LT((x - ref).norm(), 1e-12 * r.condition * r.condition * ref.norm());
      EXPECT_NEAR(r.condition, exactNormalCondition<6>(A), 1e-9 * r.condition);
      // The 1-norm condition of A^T A bounds the 2-norm one: sqrt(cond_1) >= cond_2(A) / sqrt(6).
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
      const double cond2 = svd.singularValues()(0) / svd.singularValues()(5);
      EXPECT_GE(r.condition * std::sqrt(6.0), cond2);
      EXPECT_LE(r.condition, cond2 * std::sqrt(6.0));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);
}

TEST(FastNumerics, NormalEquationsRefuseANonPositiveDefiniteSystem) {
  Eigen::Matrix<double, Eigen::Dynamic, 4> A = Eigen::Matrix<double, Eigen::Dynamic, 4>::Zero(8, 4);
  for (int i = 0; i < 8; ++i) A.row(i) << 1.0 + i, 2.0 - i, 0.5 * i * i, 1.0 + i;  // column 3 = column 0: rank 3
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(8, -1.0, 1.0);
  LeastSquares<4> ls(8, InverseSettings{});
  Eigen::Vector4d x;
  const InverseReport& r = ls.solve(A, b, x);
  EXPECT_TRUE(r.used_svd);  // fell back to the SVD, which reports the rank deficiency
  EXPECT_EQ(r.rank, 3);
}

TEST(FastNumerics, BothRodsLegDirectionUnderNoiseEqualsTheSvdOfTheStackedNormals) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  const Matrix3d K = cam.K();
  LegEdgeSettings s;
  s.rods = RodsUsed::Both;
  LegEdgeIbvs ctl({m, cam, cMb}, s);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1, 1);
  int checked = 0;
  for (int k = 0; k < 20; ++k) {
    const I4rPose p{Vector3d(0.2 * u(rng), 0.1 * u(rng), -0.975 + 0.125 * u(rng)), 45 * kRadPerDeg * u(rng)};
    JointVector4 q;
    ASSERT_EQ(inverseKinematics(m, p, q), IkStatus::Ok);
    LegEdgeMeasurement meas;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 2; ++j) {
        const RodImage img = imageRod(m, cam, cMb, i, j, q(i), p);
        for (int e = 0; e < 2; ++e) {
          // 0.2 deg of edge noise: the normals no longer share an exact common direction.
          const Vector3d n = rotateUnit(img.n[e], Vector3d(u(rng), u(rng), u(rng)).normalized() * 0.2 * kRadPerDeg);
          meas.pixel_lines[LegEdgeMeasurement::index(i, j, e)] = pixelLine(K, n);
          meas.valid[LegEdgeMeasurement::index(i, j, e)] = img.exists;
        }
      }
    ASSERT_EQ(ctl.reconstruct(meas), StepStatus::Ok);
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix<double, 4, 3> N;
      for (int j = 0; j < 2; ++j)
        for (int e = 0; e < 2; ++e) {
          const Vector3d& pl = meas.pixel_lines[LegEdgeMeasurement::index(i, j, e)];
          N.row(2 * j + e) = cameraNormal(K, pl / pl.norm()).transpose();
        }
      const Eigen::JacobiSVD<Eigen::Matrix<double, 4, 3>> svd(N, Eigen::ComputeFullV);
      Vector3d ref = svd.matrixV().col(2);
      if (ref.dot(N.row(0).transpose().cross(N.row(1).transpose())) < 0.0) ref = -ref;
      EXPECT_LT((ctl.reconstruction().u[i] - ref).norm(), 1e-12) << "pose " << k << " leg " << i;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 80);
}

TEST(FastNumerics, PixelLineAndRotateUnitEqualTheirMatrixForms) {
  const Matrix3d K = (Matrix3d() << 600, 0.3, 512, 0, 590, 384, 0, 0, 1).finished();
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 100; ++k) {
    const Vector3d n = Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Vector3d ref = (K.inverse().transpose() * n).normalized();
    // The reference's own rounding is about eps cond(K) (K has entries of 1 and 600).
    EXPECT_LT((pixelLine(K, n) - ref).norm(), 1e-13);
    for (double angle : {1e-6, 0.01, 1.0, 3.0}) {  // both branches of the coefficients
      const Vector3d phi = Vector3d(u(rng), u(rng), u(rng)).normalized() * angle;
      EXPECT_LT((rotateUnit(n, phi) - expSO3(phi) * n).norm(), 1e-14) << "angle " << angle;
    }
  }
}

TEST(FastNumerics, KinematicI4rWithExtrapolatedStartsTracksTheColdStartForwardKinematics) {
  const I4rModel m = I4rModel::defaultGeometry();
  const I4rPose start{Vector3d(0, 0, -0.95), 0.0};
  KinematicI4r robot(m, start, 1000.0);
  Command c = Command::zero(CommandKind::JointVelocity, 4);
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    // A command that changes every 10 cycles (a camera at 100 Hz), as in the servo loop.
    const double t = (k / 10) * 0.01;
    c.value << 0.2 * std::sin(t), -0.15 * std::cos(1.3 * t), 0.1, -0.12 * std::sin(0.7 * t);
    ASSERT_EQ(robot.send(c), StepStatus::Ok) << "cycle " << k;
    const FkResult cold = forwardKinematics(m, robot.q());  // from the working-mode guess
    ASSERT_TRUE(cold.working());
    worst = std::max({worst, (robot.pose().E - cold.pose.E).norm(), std::abs(robot.pose().theta - cold.pose.theta)});
  }
  EXPECT_LT(worst, 1e-11);  // the same closure solution, to the 1e-12 m residual tolerance
}
