#include "vservo/control/least_squares.hpp"

#include <algorithm>
#include <cmath>

#include "vservo/core/error.hpp"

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
      qr_(rows, Cols),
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
}

template <int Cols>
void LeastSquares<Cols>::solveSvd(const MatrixA& A, const Eigen::VectorXd& b, VectorX& x,
                                  double damping) {
  // A = Q R with Householder reflections; only R (upper trapezoidal) and Q^T b are needed.
  qr_.compute(A);
  const Eigen::Index k = std::min<Eigen::Index>(rows_, Cols);
  const auto& QR = qr_.matrixQR();
  R_.setZero();
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = i; j < Cols; ++j) R_(i, j) = QR(i, j);
  // Q^T b = H_{k-1} ... H_0 b with H_j = I - tau_j v_j v_j^T, v_j = [1; QR(j+1:, j)].
  qtb_ = b;
  const auto& tau = qr_.hCoeffs();
  for (Eigen::Index j = 0; j < k; ++j) {
    const Eigen::Index tail = rows_ - j - 1;
    double w = qtb_(j);
    if (tail > 0) w += QR.col(j).tail(tail).dot(qtb_.tail(tail));
    w *= tau(j);
    qtb_(j) -= w;
    if (tail > 0) qtb_.tail(tail) -= w * QR.col(j).tail(tail);
  }
  c_.setZero();
  c_.head(k) = qtb_.head(k);

  svd_.compute(R_);
  const auto& s = svd_.singularValues();
  report_.sigma_max = s(0);
  report_.sigma_min = s(Cols - 1);
  report_.condition = s(Cols - 1) > 0.0 ? s(0) / s(Cols - 1) : std::numeric_limits<double>::infinity();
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
const InverseReport& LeastSquares<Cols>::solve(const MatrixA& A, const Eigen::VectorXd& b,
                                               VectorX& x) {
  switch (settings_.method) {
    case InverseMethod::Svd:
      solveSvd(A, b, x, 0.0);
      break;
    case InverseMethod::DampedLeastSquares:
      solveSvd(A, b, x, settings_.damping);
      break;
    case InverseMethod::NormalEquations: {
      AtA_.noalias() = A.transpose() * A;
      Atb_.noalias() = A.transpose() * b;
      llt_.compute(AtA_);
      const double rcond = llt_.info() == Eigen::Success ? llt_.rcond() : 0.0;
      // cond(A)^2 = cond(A^T A). Trust the normal equations only far from singularity; they
      // lose half the digits, so the threshold is the square root of the user's bound.
      const double cond_estimate = rcond > 0.0 ? std::sqrt(1.0 / rcond) : std::numeric_limits<double>::infinity();
      if (rcond > 0.0 && cond_estimate < std::sqrt(settings_.max_condition) &&
          cond_estimate * settings_.rank_tolerance < 1.0) {
        x = llt_.solve(Atb_);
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
