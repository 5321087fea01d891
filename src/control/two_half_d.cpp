#include "vservo/control/two_half_d.hpp"

#include <cmath>

#include "vservo/control/pbvs.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/geometry/homography.hpp"

namespace vservo {

namespace {
TaskSettings twoHalfDTask(const TwoHalfDSettings& s) {
  TaskSettings t;
  t.features = {TaskFeatureKind::Point, TaskFeatureKind::LogDepth, TaskFeatureKind::ThetaUCdRc};
  t.gain = s.gain;
  t.interaction = s.interaction;
  t.inverse = s.inverse;
  return t;
}
}  // namespace

std::string TwoHalfDSettings::validate() const {
  if (std::string why = gain.validate(); !why.empty()) return "gain." + why;
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  return {};
}

TwoHalfD::TwoHalfD(const TwoHalfDSettings& settings)
    : settings_(settings), task_(twoHalfDTask(settings)), current_(task_.makeFeatures()) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("TwoHalfD settings: " + why);
}

void TwoHalfD::setDesired(const Vector2d& xy_star, double Z_star) {
  if (!xy_star.allFinite() || !std::isfinite(Z_star))
    throw InvalidArgument("TwoHalfD::setDesired: the desired point and depth must be finite");
  if (!(Z_star > 0.0))
    throw InvalidArgument("TwoHalfD::setDesired: the desired depth Z* = " + formatNumber(Z_star) + " m must be > 0");
  TaskFeatures d = task_.makeFeatures();
  d.setPoint(0, xy_star.x(), xy_star.y(), Z_star);
  d.setLogDepth(1, xy_star.x(), xy_star.y(), Z_star, 1.0);
  task_.setDesired(d);
  Z_star_ = Z_star;
  xy_star_ = xy_star;
}

StepStatus TwoHalfD::step(const Vector2d& xy, double Z, const Matrix3d& cdRc, Twist& cV) {
  cV.setZero();
  if (!task_.hasDesired()) return status_ = StepStatus::InvalidInput;
  if (!xy.allFinite() || !std::isfinite(Z) || !cdRc.allFinite()) return status_ = StepStatus::NotFinite;
  if (!(Z > 0.0)) return status_ = StepStatus::FeatureLost;
  if (!isRotation(cdRc)) return status_ = StepStatus::InvalidInput;
  current_.setPoint(0, xy.x(), xy.y(), Z);
  current_.setLogDepth(1, xy.x(), xy.y(), Z, Z / Z_star_);
  current_.setThetaU(2, cdRc);
  return status_ = task_.step(current_, cV);
}

StepStatus TwoHalfD::stepFromPose(const Pose& cMo, const Pose& cdMo, const Vector3d& oP, Twist& cV) {
  cV.setZero();
  if (!cMo.matrix().allFinite() || !cdMo.matrix().allFinite() || !oP.allFinite())
    return status_ = StepStatus::NotFinite;
  const Vector3d cP = cMo * oP;
  if (!(cP.z() > 0.0)) return status_ = StepStatus::FeatureLost;
  const Vector2d xy = cP.head<2>() / cP.z();
  return step(xy, cP.z(), cdMo.linear() * cMo.linear().transpose(), cV);
}

StepStatus TwoHalfD::stepFromHomography(const Matrix3d& H, const Vector3d& n_star, const Vector2d& xy, Twist& cV) {
  cV.setZero();
  if (!task_.hasDesired()) return status_ = StepStatus::InvalidInput;
  if (!H.allFinite() || !n_star.allFinite() || !xy.allFinite()) return status_ = StepStatus::NotFinite;
  const double ratio = (H * Vector3d(xy_star_.x(), xy_star_.y(), 1.0)).z();  // Z / Z*
  if (!(ratio > 0.0)) return status_ = StepStatus::FeatureLost;
  Matrix3d cRcd;
  if (!rotationFromHomography(H, n_star, cRcd)) return status_ = StepStatus::Singular;
  return step(xy, ratio * Z_star_, cRcd.transpose(), cV);
}

}  // namespace vservo
