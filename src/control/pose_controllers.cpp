#include "vservo/control/pose_controllers.hpp"

#include <string>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"

namespace vservo {

PbvsController::PbvsController(const PbvsSettings& law, const Pose& bMo, const VelocityLimits& saturation)
    : law_(law), bMo_(bMo), saturation_(saturation) {
  if (const std::string why = saturation.validate(); !why.empty()) throw InvalidArgument("saturation." + why);
  if (!bMo.matrix().allFinite() || !isRotation(bMo.linear()))
    throw InvalidArgument("PbvsController: bMo must be finite and its rotation a rotation (to 1e-6)");
}

void PbvsController::start(const ControlInput&) {
  cV_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
  smooth_state_.reset();
}

StepStatus PbvsController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  if (!in.measurements) {  // zero-order hold between frames
    command.value = cV_;
    return held_;
  }
  StepStatus st = StepStatus::Ok;
  if (!in.robot || !in.robot->has_camera_pose) {
    st = StepStatus::NotFinite;  // an input the law needs is missing
  } else {
    cMo_ = in.robot->bMc.inverse() * bMo_;
    st = law_.step(cMo_, cV_);
  }
  if (st == StepStatus::Ok) {
    error_norm_ = law_.error().norm();
    smooth_state_.apply(smooth_, law_.gainUsed(), in.time_s, cV_);
    saturateTwist(cV_, saturation_);
  } else {
    error_norm_ = kNaN;
    cV_.setZero();
  }
  held_ = st;
  command.value = cV_;
  return st;
}

// ------------------------------------------------------------------ TwoHalfDPoseController

TwoHalfDPoseController::TwoHalfDPoseController(const TwoHalfDSettings& law, const Pose& bMo, const Pose& cdMo,
                                               const Vector3d& oP, const VelocityLimits& saturation)
    : law_(law), bMo_(bMo), cdMo_(cdMo), oP_(oP), saturation_(saturation) {
  if (const std::string why = saturation.validate(); !why.empty()) throw InvalidArgument("saturation." + why);
  if (!bMo.matrix().allFinite() || !isRotation(bMo.linear()))
    throw InvalidArgument("TwoHalfDPoseController: bMo must be finite and its rotation a rotation (to 1e-6)");
  if (!cdMo.matrix().allFinite() || !isRotation(cdMo.linear()))
    throw InvalidArgument("TwoHalfDPoseController: cdMo must be finite and its rotation a rotation (to 1e-6)");
  if (!oP.allFinite()) throw InvalidArgument("TwoHalfDPoseController: the reference point must be finite");
  const Vector3d cdP = cdMo * oP;
  if (!(cdP.z() > 0.0))
    throw InvalidArgument("TwoHalfDPoseController: the reference point is not in front of the desired camera (Z* = " +
                          formatNumber(cdP.z()) + " m)");
  law_.setDesired(cdP.head<2>() / cdP.z(), cdP.z());
}

void TwoHalfDPoseController::start(const ControlInput&) {
  cV_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
  smooth_state_.reset();
}

StepStatus TwoHalfDPoseController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  if (!in.measurements) {  // zero-order hold between frames
    command.value = cV_;
    return held_;
  }
  StepStatus st = StepStatus::Ok;
  if (!in.robot || !in.robot->has_camera_pose) {
    st = StepStatus::NotFinite;  // an input the law needs is missing
  } else {
    cMo_ = in.robot->bMc.inverse() * bMo_;
    st = law_.stepFromPose(cMo_, cdMo_, oP_, cV_);
  }
  if (st == StepStatus::Ok) {
    error_norm_ = law_.error().norm();
    smooth_state_.apply(smooth_, law_.gainUsed(), in.time_s, cV_);
    saturateTwist(cV_, saturation_);
  } else {
    error_norm_ = kNaN;
    cV_.setZero();
  }
  held_ = st;
  command.value = cV_;
  return st;
}

// ------------------------------------------------------------------ TwoHalfDController

TwoHalfDController::TwoHalfDController(const TwoHalfDSettings& law, Eigen::Index n_points, int reference,
                                       const Vector3d& n_star, const VelocityLimits& saturation)
    : law_(law),
      estimator_(n_points),
      reference_(reference),
      n_star_(n_star),
      saturation_(saturation),
      xy_star_(Eigen::Matrix2Xd::Zero(2, n_points)) {
  if (const std::string why = saturation.validate(); !why.empty()) throw InvalidArgument("saturation." + why);
  if (reference < 0 || reference >= n_points)
    throw InvalidArgument("TwoHalfDController: reference = " + std::to_string(reference) + " is not in 0.." +
                          std::to_string(n_points - 1));
  if (!n_star.allFinite() || !(n_star.norm() > 0.0))
    throw InvalidArgument("TwoHalfDController: the plane's normal n* must be finite and non-zero");
}

void TwoHalfDController::setDesired(const Eigen::Matrix2Xd& xy_star, double Z_star) {
  if (xy_star.cols() != estimator_.size())
    throw InvalidArgument("TwoHalfDController::setDesired: expected " + std::to_string(estimator_.size()) +
                          " points, got " + std::to_string(xy_star.cols()));
  if (!xy_star.allFinite()) throw InvalidArgument("TwoHalfDController::setDesired: the desired points must be finite");
  Matrix3d H;
  if (!estimator_.estimate(xy_star, xy_star, H))
    throw InvalidArgument("TwoHalfDController::setDesired: the desired points give no homography (three collinear?)");
  law_.setDesired(xy_star.col(reference_), Z_star);  // throws on Z* <= 0
  xy_star_ = xy_star;
  has_desired_ = true;
}

void TwoHalfDController::start(const ControlInput&) {
  cV_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
  smooth_state_.reset();
}

StepStatus TwoHalfDController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  if (!in.measurements) {  // zero-order hold between frames
    command.value = cV_;
    return held_;
  }
  const Measurements& m = *in.measurements;
  const Eigen::Index n = estimator_.size();
  StepStatus st = StepStatus::Ok;
  if (!has_desired_ || m.xy.cols() != n || static_cast<Eigen::Index>(m.point_status.size()) != n) {
    st = StepStatus::InvalidInput;
  } else {
    for (Eigen::Index i = 0; i < n && st == StepStatus::Ok; ++i)
      if (m.point_status[static_cast<std::size_t>(i)] != FeatureStatus::Ok) st = StepStatus::FeatureLost;
    if (st == StepStatus::Ok && !m.xy.allFinite()) st = StepStatus::NotFinite;
    if (st == StepStatus::Ok && !estimator_.estimate(xy_star_, m.xy, H_)) st = StepStatus::Singular;
    if (st == StepStatus::Ok) st = law_.stepFromHomography(H_, n_star_, m.xy.col(reference_), cV_);
  }
  if (st == StepStatus::Ok) {
    error_norm_ = law_.error().norm();
    smooth_state_.apply(smooth_, law_.gainUsed(), in.time_s, cV_);
    saturateTwist(cV_, saturation_);
  } else {
    error_norm_ = kNaN;
    cV_.setZero();
  }
  held_ = st;
  command.value = cV_;
  return st;
}

}  // namespace vservo
