// vservo/control/least_squares.hpp - the explicit pseudo-inverse used by every control law.
//
// Solves x = A^+ b for a tall matrix A (rows >= 1, Cols fixed at compile time: 6 for a camera
// twist, 4 for the I4R's reduced twist) and reports what it did: numerical rank, extreme singular
// values and condition number. Nothing is hidden: singular directions are dropped only below an
// explicit relative tolerance, and the caller sees the rank. All storage is allocated by the
// constructor; solve() allocates nothing.
//
// Methods
//   Svd                 x = V S^+ U^T b, singular values below rank_tolerance * sigma_max dropped.
//   DampedLeastSquares  x = V diag(s / (s^2 + mu^2)) U^T b  (Levenberg-Marquardt / DLS).
//   NormalEquations     (the default) x = (A^T A)^-1 A^T b by a fixed-size Cholesky factorisation
//                       A^T A = C C^T and the explicit inverse of the triangular factor C, with
//                       the exact 1-norm condition number of A^T A (||A^T A||_1 ||(A^T A)^-1||_1,
//                       from C^-1); the fast path for full-rank, well-conditioned problems. When
//                       that condition says the problem is ill-conditioned it falls back to the
//                       SVD, so the answer is never worse.
#pragma once

#include <limits>
#include <string>
#include <string_view>

#include <Eigen/SVD>

#include "vservo/core/types.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

enum class InverseMethod { Svd, DampedLeastSquares, NormalEquations };

constexpr std::string_view toString(InverseMethod v) {
  switch (v) {
    case InverseMethod::Svd: return "svd";
    case InverseMethod::DampedLeastSquares: return "dls";
    case InverseMethod::NormalEquations: return "normal_equations";
  }
  return "normal_equations";
}

struct InverseSettings {
  InverseMethod method = InverseMethod::NormalEquations;
  /// Singular values below rank_tolerance * sigma_max are treated as zero (Svd, NormalEquations).
  double rank_tolerance = 1e-9;
  /// Damping mu of DampedLeastSquares, in the units of A's singular values.
  double damping = 0.0;
  /// A problem whose condition number exceeds this is reported as Singular by the controllers.
  double max_condition = 1e8;

  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;
};

struct InverseReport {
  int rank = 0;
  double sigma_max = 0.0;
  double sigma_min = 0.0;  ///< smallest singular value (before truncation)
  /// sigma_max / sigma_min (infinite when sigma_min == 0). For NormalEquations without fallback
  /// this is the square root of the Cholesky condition estimate of A^T A.
  double condition = kInf;
  bool used_svd = false;  ///< true when the singular values were computed exactly
};

template <int Cols>
class LeastSquares {
 public:
  using MatrixA = Eigen::Matrix<double, Eigen::Dynamic, Cols>;
  using VectorX = Eigen::Matrix<double, Cols, 1>;

  /// Preallocates for A of size rows x Cols.
  LeastSquares(Eigen::Index rows, const InverseSettings& settings);

  /// Solves x = A^+ b (A must be rows x Cols, b of length rows). Returns the report. Other sizes
  /// are a programming error: x is NaN and the report says rank 0 (callers see Singular).
  const InverseReport& solve(const MatrixA& A, const Eigen::VectorXd& b, VectorX& x);

  const InverseReport& report() const { return report_; }
  const InverseSettings& settings() const { return settings_; }
  Eigen::Index rows() const { return rows_; }

 private:
  void solveSvd(const MatrixA& A, const Eigen::VectorXd& b, VectorX& x, double damping);

  InverseSettings settings_;
  Eigen::Index rows_;
  // Svd path: A = Q R (Householder), then the SVD of the small square R: A = (Q U) S V^T.
  MatrixA W_;
  Eigen::Matrix<double, Cols, Cols> R_;
  Eigen::VectorXd qtb_;
  VectorX c_;
  Eigen::JacobiSVD<Eigen::Matrix<double, Cols, Cols>> svd_;
  /// Normal-equations path: A^T A, A^T b, the Cholesky factor C (lower) and C^-1 (lower).
  /// Returns false when A^T A is not numerically positive definite.
  bool solveNormal(const MatrixA& A, const Eigen::VectorXd& b, VectorX& x, double& cond_estimate);
  Eigen::Matrix<double, Cols, Cols> AtA_;
  VectorX Atb_;
  VectorX tmp_;
  Eigen::Matrix<double, Cols, Cols> C_;
  Eigen::Matrix<double, Cols, Cols> Cinv_;
  InverseReport report_;
};

extern template class LeastSquares<4>;
extern template class LeastSquares<6>;

}  // namespace vservo
