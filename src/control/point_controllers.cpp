#include "vservo/control/point_controllers.hpp"

#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

std::string PointDepthSettings::validate(Eigen::Index n) const {
  if (source == DepthSource::Constant && !(constant_m > 0.0 && std::isfinite(constant_m)))
    return "depth_m: must be a finite number > 0";
  if (source == DepthSource::BasePoints) {
    if (bP.cols() != n) return "points: expected " + std::to_string(n) + " points in the base frame";
    if (!bP.allFinite()) return "points: must be finite";
  }
  return {};
}

StandardPointDepth::StandardPointDepth(const PointDepthSettings& settings, Eigen::Index n)
    : s_(settings), Z_star_(Eigen::VectorXd::Ones(n)) {
  if (const std::string why = settings.validate(n); !why.empty()) throw InvalidArgument("depth: " + why);
}

bool StandardPointDepth::depths(const ControlInput& in, const Measurements& m, Eigen::VectorXd& Z) {
  switch (s_.source) {
    case DepthSource::Measured:
      Z = m.depth_m;
      return true;
    case DepthSource::Desired:
      Z = Z_star_;
      return true;
    case DepthSource::Constant:
      Z.setConstant(s_.constant_m);
      return true;
    case DepthSource::BasePoints: {
      if (!in.robot || !in.robot->has_camera_pose) return false;
      const Pose cMb = in.robot->bMc.inverse();
      for (Eigen::Index p = 0; p < Z.size(); ++p) Z(p) = (cMb * Vector3d(s_.bP.col(p))).z();
      return true;
    }
  }
  return false;
}

namespace {
/// FeatureLost if a point is not Ok; NotFinite if its normalised coordinates are not finite.
StepStatus readPoints(const Measurements& m, Eigen::Index n, Eigen::Matrix2Xd& xy) {
  if (m.xy.cols() != n || static_cast<Eigen::Index>(m.point_status.size()) != n) return StepStatus::InvalidInput;
  for (Eigen::Index i = 0; i < n; ++i)
    if (m.point_status[static_cast<std::size_t>(i)] != FeatureStatus::Ok) return StepStatus::FeatureLost;
  xy = m.xy;
  return StepStatus::Ok;
}

double pointErrorNorm(const Eigen::Matrix2Xd& xy, const Eigen::Matrix2Xd& xy_star) {
  double sq = 0.0;
  for (Eigen::Index i = 0; i < xy.cols(); ++i) {
    const Vector2d d = xy.col(i) - xy_star.col(i);
    sq += d.squaredNorm();
  }
  return std::sqrt(sq);
}
}  // namespace

// ------------------------------------------------------------------ PointIbvsController

PointIbvsController::PointIbvsController(const PointIbvsSettings& law, Eigen::Index n_points,
                                         const PointDepthSettings& depth, const VelocityLimits& saturation)
    : law_(law, n_points),
      saturation_(saturation),
      standard_depth_(depth, n_points),
      depth_(&standard_depth_),
      xy_(Eigen::Matrix2Xd::Zero(2, n_points)),
      Z_(Eigen::VectorXd::Ones(n_points)) {
  if (const std::string why = saturation.validate(); !why.empty()) throw InvalidArgument("saturation." + why);
}

void PointIbvsController::setDesired(const Eigen::Matrix2Xd& xy_star, const Eigen::VectorXd& Z_star) {
  law_.setDesired(xy_star, Z_star);
  standard_depth_.setDesired(Z_star);
}

void PointIbvsController::start(const ControlInput&) {
  cV_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
  smooth_state_.reset();
}

StepStatus PointIbvsController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  if (!in.measurements) {  // zero-order hold between frames
    command.value = cV_;
    return held_;
  }
  const Measurements& m = *in.measurements;
  const Eigen::Index n = law_.size();
  saturation_scale_ = 1.0;
  StepStatus st = law_.hasDesired() ? readPoints(m, n, xy_) : StepStatus::InvalidInput;
  if (st == StepStatus::Ok) {
    error_norm_ = pointErrorNorm(xy_, law_.desired());
    if (!depth_->depths(in, m, Z_)) st = StepStatus::NotFinite;
  } else {
    error_norm_ = kNaN;
  }
  if (st == StepStatus::Ok) st = law_.step(xy_, Z_, cV_);
  if (st == StepStatus::Ok) {
    smooth_state_.apply(smooth_, law_.gainUsed(), in.time_s, cV_);
    saturation_scale_ = saturateTwist(cV_, saturation_);
  } else {
    cV_.setZero();
  }
  held_ = st;
  command.value = cV_;
  return st;
}

// ------------------------------------------------------------------ AibvsController

AibvsController::AibvsController(const AibvsSettings& law, Eigen::Index n_points, const PointDepthSettings& depth)
    : law_(law, n_points),
      standard_depth_(depth, n_points),
      depth_(&standard_depth_),
      xy_(Eigen::Matrix2Xd::Zero(2, n_points)),
      Z_(Eigen::VectorXd::Ones(n_points)) {}

void AibvsController::setDesired(const Eigen::Matrix2Xd& xy_star) { law_.setDesired(xy_star); }

void AibvsController::start(const ControlInput&) {
  cA_.setZero();
  error_norm_ = kNaN;
}

StepStatus AibvsController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraAcceleration;
  if (!in.measurements) {
    command.value = cA_;
    return StepStatus::Ok;
  }
  const Measurements& m = *in.measurements;
  StepStatus st = law_.hasDesired() ? readPoints(m, law_.size(), xy_) : StepStatus::InvalidInput;
  error_norm_ = st == StepStatus::Ok ? pointErrorNorm(xy_, law_.desired()) : kNaN;
  if (st == StepStatus::Ok) {
    if (in.robot && in.robot->has_camera_twist) cV_ = in.robot->cV;
    else st = StepStatus::NotFinite;
  }
  if (st == StepStatus::Ok && !depth_->depths(in, m, Z_)) st = StepStatus::NotFinite;
  if (st == StepStatus::Ok) st = law_.step(xy_, Z_, cV_, cA_);
  if (st != StepStatus::Ok) cA_.setZero();
  command.value = cA_;
  return st;
}

}  // namespace vservo
