#include "vservo/control/ibvs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vservo/core/error.hpp"
#include "vservo/features/point.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

std::string PointIbvsSettings::validate() const {
  if (!std::isfinite(lambda) || lambda <= 0.0) return "lambda: must be a finite number > 0 (1/s)";
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  if (adaptive)
    if (std::string why = adaptive->validate(); !why.empty()) return "adaptive." + why;
  return {};
}

void stackPointInteraction(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                           Eigen::Matrix<double, Eigen::Dynamic, 6>& L) {
  if (Z.size() != xy.cols() || L.rows() != 2 * xy.cols()) {  // a programming error
    L.setConstant(kNaN);
    return;
  }
  for (Eigen::Index i = 0; i < xy.cols(); ++i)
    pointInteraction(xy(0, i), xy(1, i), Z(i), L.middleRows<2>(2 * i));
}

PointIbvs::PointIbvs(const PointIbvsSettings& settings, Eigen::Index n_points)
    : settings_(settings),
      n_(n_points),
      xy_star_(Eigen::Matrix2Xd::Zero(2, n_points > 0 ? n_points : 1)),
      Z_star_(Eigen::VectorXd::Ones(n_points > 0 ? n_points : 1)),
      L_(StackedL::Zero(2 * std::max<Eigen::Index>(n_points, 1), 6)),
      L_star_(StackedL::Zero(2 * std::max<Eigen::Index>(n_points, 1), 6)),
      e_(Eigen::VectorXd::Zero(2 * std::max<Eigen::Index>(n_points, 1))),
      rhs_(Eigen::VectorXd::Zero(2 * std::max<Eigen::Index>(n_points, 1))),
      solver_(2 * std::max<Eigen::Index>(n_points, 1), settings.inverse) {
  if (n_points < 1) throw InvalidArgument("PointIbvs: n_points must be >= 1");
  if (const std::string why = settings.validate(); !why.empty())
    throw InvalidArgument("PointIbvs settings: " + why);
  x_.setZero();
}

void PointIbvs::setDesired(const Eigen::Matrix2Xd& xy_star, const Eigen::VectorXd& Z_star) {
  if (xy_star.cols() != n_ || Z_star.size() != n_)
    throw InvalidArgument("PointIbvs::setDesired: expected " + std::to_string(n_) + " points, got " +
                          std::to_string(xy_star.cols()) + " points and " +
                          std::to_string(Z_star.size()) + " depths");
  if (!xy_star.allFinite() || !Z_star.allFinite())
    throw InvalidArgument("PointIbvs::setDesired: desired features must be finite");
  if ((Z_star.array() <= 0.0).any())
    throw InvalidArgument("PointIbvs::setDesired: desired depths must be > 0");
  xy_star_ = xy_star;
  Z_star_ = Z_star;
  has_desired_ = true;
  stackPointInteraction(xy_star_, Z_star_, L_star_);
}

StepStatus PointIbvs::step(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                                        Twist& cV) {
  status_ = stepImpl(xy, Z, cV);
  return status_;
}

StepStatus PointIbvs::stepImpl(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                                        Twist& cV) {
  cV.setZero();
  lambda_ = kNaN;
  if (!has_desired_) return StepStatus::InvalidInput;  // no goal: setDesired() was not called
  if (xy.cols() != n_ || Z.size() != n_) return StepStatus::InvalidInput;  // a programming error
  if (!xy.allFinite() || !Z.allFinite()) return StepStatus::NotFinite;
  if ((Z.array() <= 0.0).any()) return StepStatus::FeatureLost;  // behind the camera

  for (Eigen::Index i = 0; i < n_; ++i) {
    e_(2 * i) = xy(0, i) - xy_star_(0, i);
    e_(2 * i + 1) = xy(1, i) - xy_star_(1, i);
  }
  switch (settings_.interaction) {
    case InteractionAt::Current:
      stackPointInteraction(xy, Z, L_);
      break;
    case InteractionAt::Desired:
      L_ = L_star_;
      break;
    case InteractionAt::Mean:
      stackPointInteraction(xy, Z, L_);
      L_ = 0.5 * (L_ + L_star_);
      break;
  }
  const InverseReport& rep = solver_.solve(L_, e_, x_);
  if (settings_.inverse.method != InverseMethod::DampedLeastSquares) {
    const int full_rank = static_cast<int>(std::min<Eigen::Index>(2 * n_, 6));
    if (rep.rank < full_rank || !(rep.condition <= settings_.inverse.max_condition))
      return StepStatus::Singular;
  }
  lambda_ = settings_.adaptive ? (*settings_.adaptive)(x_.cwiseAbs().maxCoeff()) : settings_.lambda;
  cV = -lambda_ * x_;
  if (!cV.allFinite()) {
    cV.setZero();
    return StepStatus::NotFinite;
  }
  return StepStatus::Ok;
}

}  // namespace vservo
