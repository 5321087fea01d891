#include "vservo/control/least_squares.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

std::string InverseSettings::validate() const {
  if (!std::isfinite(rank_tolerance) || rank_tolerance < 0.0 || rank_tolerance >= 1.0)
    return "rank_tolerance: must be in [0, 1)";
  if (!std::isfinite(damping) || damping < 0.0) return "damping: must be a finite number >= 0";
  if (method == InverseMethod::DampedLeastSquares && damping == 0.0)
    return "damping: must be > 0 for damped least squares";
  if (!std::isfinite(max_condition) || max_condition <= 1.0) return "max_condition: must be > 1";
  return {};
}

template <int Cols>
LeastSquares<Cols>::LeastSquares(Eigen::Index rows, const InverseSettings& settings)
    : settings_(settings),
      rows_(rows),
      W_(rows, Cols),
      qtb_(rows),
      svd_(Cols, Cols, Eigen::ComputeFullU | Eigen::ComputeFullV) {
  if (rows < 1) throw InvalidArgument("LeastSquares: rows must be >= 1");
  if (const std::string why = settings.validate(); !why.empty())
    throw InvalidArgument("inverse settings: " + why);
  R_.setZero();
  AtA_.setZero();
  Atb_.setZero();
  tmp_.setZero();
  c_.setZero();
  C_.setZero();
  Cinv_.setZero();
}

template <int Cols>
void LeastSquares<Cols>::solveSvd(const MatrixA& A, const Eigen::VectorXd& b, VectorX& x,
                                  double damping) {
  // A = Q R by Householder reflections applied in place to W = A and to b, so that only the
  // upper-trapezoidal R and Q^T b remain (written here rather than with Eigen::HouseholderQR,
  // which allocates once per column).
  W_ = A;
  qtb_ = b;
  const Eigen::Index k = std::min<Eigen::Index>(rows_, Cols);
  for (Eigen::Index j = 0; j < k; ++j) {
    const Eigen::Index m = rows_ - j;  // length of the reflected segment
    const double x0 = W_(j, j);
    const double tail2 = m > 1 ? W_.col(j).tail(m - 1).squaredNorm() : 0.0;
    if (tail2 == 0.0) continue;  // already upper triangular in this column: H = I
    const double norm = std::sqrt(x0 * x0 + tail2);
    const double beta = x0 >= 0.0 ? -norm : norm;
    const double tau = (beta - x0) / beta;
    W_.col(j).tail(m - 1) /= (x0 - beta);  // essential part of v (v_0 = 1)
    W_(j, j) = beta;
    const auto v = W_.col(j).tail(m - 1);
    for (Eigen::Index c = j + 1; c < Cols; ++c) {
      const double w = tau * (W_(j, c) + v.dot(W_.col(c).tail(m - 1)));
      W_(j, c) -= w;
      W_.col(c).tail(m - 1) -= w * v;
    }
    const double w = tau * (qtb_(j) + v.dot(qtb_.tail(m - 1)));
    qtb_(j) -= w;
    qtb_.tail(m - 1) -= w * v;
  }
  R_.setZero();
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = i; j < Cols; ++j) R_(i, j) = W_(i, j);
  c_.setZero();
  c_.head(k) = qtb_.head(k);

  svd_.compute(R_);
  const auto& s = svd_.singularValues();
  report_.sigma_max = s(0);
  report_.sigma_min = s(Cols - 1);
  report_.condition = s(Cols - 1) > 0.0 ? s(0) / s(Cols - 1) : kInf;
  report_.used_svd = true;
  const double cutoff = settings_.rank_tolerance * s(0);
  int rank = 0;
  tmp_.noalias() = svd_.matrixU().transpose() * c_;
  for (int i = 0; i < Cols; ++i) {
    if (s(i) > cutoff && s(i) > 0.0) ++rank;
    if (damping > 0.0) {
      tmp_(i) *= s(i) / (s(i) * s(i) + damping * damping);
    } else {
      tmp_(i) = (s(i) > cutoff && s(i) > 0.0) ? tmp_(i) / s(i) : 0.0;
    }
  }
  report_.rank = rank;
  x.noalias() = svd_.matrixV() * tmp_;
}

template <int Cols>
bool LeastSquares<Cols>::solveNormal(const MatrixA& A, const Eigen::VectorXd& b, VectorX& x,
                                     double& cond_estimate) {
  // A^T A (upper triangle, mirrored) and A^T b, one pass over the rows of A. Written out rather
  // than as Eigen products: for a few rows Eigen's general matrix product spends more time
  // packing and blocking than multiplying.
  AtA_.setZero();
  Atb_.setZero();
  const Eigen::Index rows = A.rows();
  for (Eigen::Index r = 0; r < rows; ++r) {
    const double br = b(r);
    for (int i = 0; i < Cols; ++i) {
      const double ai = A(r, i);
      Atb_(i) += ai * br;
      for (int j = i; j < Cols; ++j) AtA_(i, j) += ai * A(r, j);
    }
  }
  for (int i = 0; i < Cols; ++i)
    for (int j = 0; j < i; ++j) AtA_(i, j) = AtA_(j, i);
  // Cholesky A^T A = C C^T (C lower triangular), then C^-1 column by column.
  VectorX inv_diag;
  for (int j = 0; j < Cols; ++j) {
    double d = AtA_(j, j);
    for (int k = 0; k < j; ++k) d -= C_(j, k) * C_(j, k);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double cjj = std::sqrt(d);
    C_(j, j) = cjj;
    inv_diag(j) = 1.0 / cjj;
    for (int i = j + 1; i < Cols; ++i) {
      double v = AtA_(i, j);
      for (int k = 0; k < j; ++k) v -= C_(i, k) * C_(j, k);
      C_(i, j) = v * inv_diag(j);
    }
  }
  Cinv_.setZero();
  for (int j = 0; j < Cols; ++j) {
    Cinv_(j, j) = inv_diag(j);
    for (int i = j + 1; i < Cols; ++i) {
      double v = 0.0;
      for (int k = j; k < i; ++k) v += C_(i, k) * Cinv_(k, j);
      Cinv_(i, j) = -v * inv_diag(i);
    }
  }
  // x = C^-T (C^-1 A^T b).
  VectorX y;
  for (int i = 0; i < Cols; ++i) {
    double v = 0.0;
    for (int k = 0; k <= i; ++k) v += Cinv_(i, k) * Atb_(k);
    y(i) = v;
  }
  for (int i = 0; i < Cols; ++i) {
    double v = 0.0;
    for (int k = i; k < Cols; ++k) v += Cinv_(k, i) * y(k);
    x(i) = v;
  }
  // Exact 1-norm condition of A^T A: ||A^T A||_1 ||(A^T A)^-1||_1 with (A^T A)^-1 = C^-T C^-1,
  // whose entry (i, j) is sum over k >= max(i, j) of C^-1(k, i) C^-1(k, j).
  double norm_a = 0.0, norm_inv = 0.0;
  for (int j = 0; j < Cols; ++j) {
    double col_a = 0.0, col_inv = 0.0;
    for (int i = 0; i < Cols; ++i) {
      col_a += std::abs(AtA_(i, j));
      double v = 0.0;
      for (int k = std::max(i, j); k < Cols; ++k) v += Cinv_(k, i) * Cinv_(k, j);
      col_inv += std::abs(v);
    }
    norm_a = std::max(norm_a, col_a);
    norm_inv = std::max(norm_inv, col_inv);
  }
  const double cond = norm_a * norm_inv;  // the 1-norm condition of A^T A
  if (!std::isfinite(cond) || !x.allFinite()) return false;
  cond_estimate = std::sqrt(cond);
  return true;
}

template <int Cols>
const InverseReport& LeastSquares<Cols>::solve(const MatrixA& A, const Eigen::VectorXd& b,
                                               VectorX& x) {
  if (A.rows() != rows_ || b.size() != rows_) {  // a programming error: nothing is solved
    x.setConstant(kNaN);
    report_ = InverseReport{};
    return report_;
  }
  switch (settings_.method) {
    case InverseMethod::Svd:
      solveSvd(A, b, x, 0.0);
      break;
    case InverseMethod::DampedLeastSquares:
      solveSvd(A, b, x, settings_.damping);
      break;
    case InverseMethod::NormalEquations: {
      double cond_estimate = kInf;
      // cond(A)^2 = cond(A^T A). Trust the normal equations only far from singularity; they
      // lose half the digits, so the threshold is the square root of the user's bound.
      if (solveNormal(A, b, tmp_, cond_estimate) && cond_estimate < std::sqrt(settings_.max_condition) &&
          cond_estimate * settings_.rank_tolerance < 1.0) {
        x = tmp_;
        report_.rank = Cols;
        report_.condition = cond_estimate;
        const double trace = AtA_.trace();
        report_.sigma_max = std::sqrt(trace);  // upper bound; exact values need the SVD
        report_.sigma_min = report_.sigma_max / cond_estimate;
        report_.used_svd = false;
      } else {
        solveSvd(A, b, x, 0.0);
      }
      break;
    }
  }
  return report_;
}

template class LeastSquares<4>;
template class LeastSquares<6>;

}  // namespace vservo
