#include "vservo/control/aibvs.hpp"

#include <algorithm>
#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/features/point.hpp"

namespace vservo {

std::string AibvsSettings::validate() const {
  if (!std::isfinite(kp) || kp <= 0.0) return "kp: must be a finite number > 0 (1/s^2)";
  if (kv && (!std::isfinite(*kv) || *kv < 0.0)) return "kv: must be a finite number >= 0 (1/s)";
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  return {};
}

double AibvsSettings::dampingGain() const { return kv ? *kv : 2.0 * std::sqrt(kp); }

PointAibvs::PointAibvs(const AibvsSettings& settings, Eigen::Index n_points)
    : settings_(settings),
      kv_(settings.dampingGain()),
      n_(n_points),
      xy_star_(Eigen::Matrix2Xd::Zero(2, std::max<Eigen::Index>(n_points, 1))),
      L_(StackedL::Zero(2 * std::max<Eigen::Index>(n_points, 1), 6)),
      L_dot_(StackedL::Zero(2 * std::max<Eigen::Index>(n_points, 1), 6)),
      e_(Eigen::VectorXd::Zero(2 * std::max<Eigen::Index>(n_points, 1))),
      e_dot_(Eigen::VectorXd::Zero(2 * std::max<Eigen::Index>(n_points, 1))),
      rhs_(Eigen::VectorXd::Zero(2 * std::max<Eigen::Index>(n_points, 1))),
      solver_(2 * std::max<Eigen::Index>(n_points, 1), settings.inverse) {
  if (n_points < 1) throw InvalidArgument("PointAibvs: n_points must be >= 1");
  if (const std::string why = settings.validate(); !why.empty())
    throw InvalidArgument("PointAibvs settings: " + why);
  x_.setZero();
}

void PointAibvs::setDesired(const Eigen::Matrix2Xd& xy_star) {
  if (xy_star.cols() != n_)
    throw InvalidArgument("PointAibvs::setDesired: expected " + std::to_string(n_) +
                          " points, got " + std::to_string(xy_star.cols()));
  if (!xy_star.allFinite())
    throw InvalidArgument("PointAibvs::setDesired: desired features must be finite");
  xy_star_ = xy_star;
  has_desired_ = true;
}

StepStatus PointAibvs::step(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                                         const Twist& cV, Twist& cA) {
  status_ = stepImpl(xy, Z, cV, cA);
  return status_;
}

StepStatus PointAibvs::stepImpl(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                                         const Twist& cV, Twist& cA) {
  cA.setZero();
  if (!has_desired_) return StepStatus::InvalidInput;  // no goal: setDesired() was not called
  if (xy.cols() != n_ || Z.size() != n_) return StepStatus::InvalidInput;  // a programming error
  if (!xy.allFinite() || !Z.allFinite() || !cV.allFinite()) return StepStatus::NotFinite;
  if ((Z.array() <= 0.0).any()) return StepStatus::FeatureLost;  // behind the camera

  const double vz = cV(2), wx = cV(3), wy = cV(4);
  for (Eigen::Index i = 0; i < n_; ++i) {
    const double x = xy(0, i), y = xy(1, i), z = Z(i);
    e_(2 * i) = x - xy_star_(0, i);
    e_(2 * i + 1) = y - xy_star_(1, i);
    pointInteraction(x, y, z, L_.middleRows<2>(2 * i));
    const double xd = L_.row(2 * i).dot(cV);
    const double yd = L_.row(2 * i + 1).dot(cV);
    e_dot_(2 * i) = xd;
    e_dot_(2 * i + 1) = yd;
    const double zd = -vz + z * (x * wy - y * wx);
    pointInteractionRate(x, y, z, xd, yd, zd, L_dot_.middleRows<2>(2 * i));
  }
  rhs_.noalias() = -settings_.kp * e_ - kv_ * e_dot_;
  rhs_.noalias() -= L_dot_ * cV;

  const InverseReport& rep = solver_.solve(L_, rhs_, x_);
  if (settings_.inverse.method != InverseMethod::DampedLeastSquares) {
    const int full_rank = static_cast<int>(std::min<Eigen::Index>(2 * n_, 6));
    if (rep.rank < full_rank || !(rep.condition <= settings_.inverse.max_condition))
      return StepStatus::Singular;
  }
  cA = x_;
  if (!cA.allFinite()) {
    cA.setZero();
    return StepStatus::NotFinite;
  }
  return StepStatus::Ok;
}

}  // namespace vservo
