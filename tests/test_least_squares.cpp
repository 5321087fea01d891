#include <Eigen/SVD>

#include "test_helpers.hpp"
#include "vservo/control/least_squares.hpp"

using namespace vservo;
using MatrixX6 = Eigen::Matrix<double, Eigen::Dynamic, 6>;

namespace {
Eigen::VectorXd referencePinvSolve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double tol) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  Eigen::VectorXd s = svd.singularValues();
  Eigen::VectorXd sinv = Eigen::VectorXd::Zero(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > tol * s(0)) sinv(i) = 1.0 / s(i);
  return svd.matrixV() * sinv.asDiagonal() * svd.matrixU().transpose() * b;
}
}  // namespace

TEST(LeastSquares, SvdMatchesReferencePseudoInverseOnRandomTallMatrices) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  for (int rows : {6, 8, 16, 64}) {
    MatrixX6 A(rows, 6);
    Eigen::VectorXd b(rows);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
    for (Eigen::Index i = 0; i < rows; ++i) b(i) = g(rng);
    InverseSettings svd_settings;
    svd_settings.method = InverseMethod::Svd;
    LeastSquares<6> ls(rows, svd_settings);
    Vector6d x;
    const InverseReport& r = ls.solve(A, b, x);
    EXPECT_TRUE(r.used_svd);
    EXPECT_LT((x - referencePinvSolve(A, b, 1e-9)).norm(), 1e-11 * x.norm());
    EXPECT_EQ(r.rank, 6);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
    EXPECT_NEAR(r.sigma_max, svd.singularValues()(0), 1e-12 * r.sigma_max);
    EXPECT_NEAR(r.sigma_min, svd.singularValues()(5), 1e-10 * r.sigma_max);
    EXPECT_NEAR(r.condition, svd.singularValues()(0) / svd.singularValues()(5), 1e-8 * r.condition);
  }
}

TEST(LeastSquares, DefaultMethodIsNormalEquationsWithSvdFallback) {
  EXPECT_EQ(InverseSettings{}.method, InverseMethod::NormalEquations);
}

TEST(LeastSquares, ReportsRankOfDeficientMatrixAndDropsNullDirection) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g;
  MatrixX6 A(8, 6);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
  A.col(5) = A.col(0) - 2.0 * A.col(3);  // rank 5
  Eigen::VectorXd b = Eigen::VectorXd::Constant(8, 1.0);
  LeastSquares<6> ls(8, {});
  Vector6d x;
  const InverseReport& r = ls.solve(A, b, x);
  EXPECT_EQ(r.rank, 5);
  EXPECT_LT(r.sigma_min, 1e-12);
  EXPECT_GT(r.condition, 1e12);
  EXPECT_LT((x - referencePinvSolve(A, b, 1e-9)).norm(), 1e-10);
  // The minimum-norm solution has no component along the null vector.
  Vector6d null;
  null << 1, 0, 0, -2, 0, -1;
  EXPECT_NEAR(x.dot(null.normalized()), 0.0, 1e-10);
}

TEST(LeastSquares, DampedLeastSquaresMatchesClosedForm) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g;
  MatrixX6 A(10, 6);
  Eigen::VectorXd b(10);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
  for (Eigen::Index i = 0; i < 10; ++i) b(i) = g(rng);
  InverseSettings s;
  s.method = InverseMethod::DampedLeastSquares;
  s.damping = 0.3;
  LeastSquares<6> ls(10, s);
  Vector6d x;
  ls.solve(A, b, x);
  const Matrix6d M = A.transpose() * A + 0.09 * Matrix6d::Identity();
  const Vector6d expected = M.ldlt().solve(A.transpose() * b);
  EXPECT_LT((x - expected).norm(), 1e-12 * expected.norm());
}

TEST(LeastSquares, NormalEquationsEqualsSvdOnWellConditionedProblems) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g;
  MatrixX6 A(8, 6);
  Eigen::VectorXd b(8);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
  for (Eigen::Index i = 0; i < 8; ++i) b(i) = g(rng);
  InverseSettings s;
  s.method = InverseMethod::NormalEquations;
  InverseSettings svd_settings;
  svd_settings.method = InverseMethod::Svd;
  LeastSquares<6> fast(8, s), svd(8, svd_settings);
  Vector6d x1, x2;
  const InverseReport& r = fast.solve(A, b, x1);
  svd.solve(A, b, x2);
  EXPECT_FALSE(r.used_svd);
  EXPECT_EQ(r.rank, 6);
  EXPECT_LT((x1 - x2).norm(), 1e-12 * x2.norm());
  // The 1-norm estimate is within a small factor of the true condition number.
  EXPECT_GT(r.condition, svd.report().condition / 10.0);
  EXPECT_LT(r.condition, svd.report().condition * 10.0);
}

TEST(LeastSquares, NormalEquationsFallsBackToSvdWhenSingular) {
  MatrixX6 A = MatrixX6::Zero(8, 6);
  for (int i = 0; i < 5; ++i) A(i, i) = 1.0;  // column 5 is zero
  Eigen::VectorXd b = Eigen::VectorXd::Ones(8);
  InverseSettings s;
  s.method = InverseMethod::NormalEquations;
  LeastSquares<6> ls(8, s);
  Vector6d x;
  const InverseReport& r = ls.solve(A, b, x);
  EXPECT_TRUE(r.used_svd);
  EXPECT_EQ(r.rank, 5);
  EXPECT_DOUBLE_EQ(x(5), 0.0);
  EXPECT_TRUE(x.allFinite());
}

TEST(LeastSquares, RejectsBadSettings) {
  InverseSettings s;
  s.method = InverseMethod::DampedLeastSquares;
  EXPECT_THROW(LeastSquares<6>(8, s), std::invalid_argument);
  s = {};
  s.rank_tolerance = -1;
  EXPECT_NE(s.validate().find("rank_tolerance"), std::string::npos);
}
