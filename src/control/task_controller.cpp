#include "vservo/control/task_controller.hpp"

#include <cmath>
#include <string>

#include "vservo/control/pbvs.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

TaskSettings withKinds(TaskSettings law, const std::vector<TaskControllerFeature>& features) {
  law.features.clear();
  for (const TaskControllerFeature& f : features) law.features.push_back(f.kind);
  return law;
}

/// Two planes (o frame) whose intersection is the 3D line through P1 and P2: any two planes of
/// the line give the same interaction matrix (control/task.hpp).
void linePlanes(const Vector3d& P1, const Vector3d& P2, Vector4d& plane1, Vector4d& plane2) {
  const Vector3d dir = (P2 - P1).normalized();
  // The axis least aligned with the line gives a well-conditioned first normal.
  Eigen::Index k = 0;
  dir.cwiseAbs().minCoeff(&k);
  const Vector3d n1 = dir.cross(Vector3d::Unit(k)).normalized();
  const Vector3d n2 = dir.cross(n1).normalized();
  plane1 << n1, -n1.dot(P1);
  plane2 << n2, -n2.dot(P1);
}

double wrapAngle(double a) {
  while (a < -kPi) a += kTwoPi;
  while (a > kPi) a -= kTwoPi;
  return a;
}

}  // namespace

TaskController::TaskController(const TaskSettings& law, const std::vector<TaskControllerFeature>& features,
                               const Eigen::Matrix3Xd& oP, const Pose& bMo, const VelocityLimits& saturation)
    : features_(features),
      oP_(oP),
      bMo_(bMo),
      saturation_(saturation),
      task_(withKinds(law, features)),
      current_(task_.makeFeatures()),
      Z_star_(Eigen::VectorXd::Ones(std::max<Eigen::Index>(1, oP.cols()))),
      lines_(features.size()) {
  if (const std::string why = saturation.validate(); !why.empty()) throw InvalidArgument("saturation." + why);
  if (!bMo.matrix().allFinite() || !isRotation(bMo.linear()))
    throw InvalidArgument("TaskController: bMo must be finite and its rotation a rotation (to 1e-6)");
  if (!oP.allFinite()) throw InvalidArgument("TaskController: the target's points must be finite");
  const int n = static_cast<int>(oP.cols());
  for (std::size_t k = 0; k < features.size(); ++k) {
    const TaskControllerFeature& f = features[k];
    const std::string name = "TaskController: feature " + std::to_string(k + 1) + " (" + std::string(toString(f.kind)) + ")";
    const bool reads_point = f.kind == TaskFeatureKind::Point || f.kind == TaskFeatureKind::LogDepth ||
                             f.kind == TaskFeatureKind::Line;
    if (reads_point && (f.point < 0 || f.point >= n))
      throw InvalidArgument(name + ": point " + std::to_string(f.point + 1) + " is not a point of the target (1 to " +
                            std::to_string(n) + ")");
    if (f.kind == TaskFeatureKind::Line) {
      if (f.point2 < 0 || f.point2 >= n)
        throw InvalidArgument(name + ": point " + std::to_string(f.point2 + 1) + " is not a point of the target (1 to " +
                              std::to_string(n) + ")");
      if ((oP.col(f.point) - oP.col(f.point2)).norm() < 1e-9)
        throw InvalidArgument(name + ": a line needs two distinct points");
    }
    if (f.kind != TaskFeatureKind::Point && f.kind != TaskFeatureKind::LogDepth) needs_pose_ = true;
  }
}

StepStatus TaskController::writePoseFeatures(const Pose& cMo, TaskFeatures& out) {
  TaskFeatures& dst = out;  // each setter returns Ok: the features are of the kinds they set
  for (std::size_t k = 0; k < features_.size(); ++k) {
    const int i = static_cast<int>(k);
    const TaskControllerFeature& feat = features_[k];
    switch (feat.kind) {
      case TaskFeatureKind::Line: {
        Vector4d p1, p2;
        linePlanes(oP_.col(feat.point), oP_.col(feat.point2), p1, p2);
        LineFeature& line = lines_[k];
        if (!projectLine(transformPlane(cMo, p1), transformPlane(cMo, p2), line)) return StepStatus::FeatureLost;
        dst.setLine(i, line);
        break;
      }
      case TaskFeatureKind::TranslationCdMc: dst.setTranslationCdMc(i, cdMo_ * cMo.inverse()); break;
      case TaskFeatureKind::TranslationCMo: dst.setTranslationCMo(i, cMo.translation()); break;
      case TaskFeatureKind::ThetaUCdRc: dst.setThetaU(i, cdMo_.linear() * cMo.linear().transpose()); break;
      case TaskFeatureKind::ThetaUCRcd: dst.setThetaU(i, cMo.linear() * cdMo_.linear().transpose()); break;
      case TaskFeatureKind::Point:
      case TaskFeatureKind::LogDepth: break;
    }
  }
  return StepStatus::Ok;
}

void TaskController::setDesired(const Pose& cdMo) {
  if (!cdMo.matrix().allFinite() || !isRotation(cdMo.linear()))
    throw InvalidArgument("TaskController::setDesired: cdMo must be finite and its rotation a rotation (to 1e-6)");
  cdMo_ = cdMo;
  TaskFeatures d = task_.makeFeatures();
  for (Eigen::Index p = 0; p < oP_.cols(); ++p) Z_star_(p) = (cdMo * Vector3d(oP_.col(p))).z();
  for (std::size_t k = 0; k < features_.size(); ++k) {
    const int i = static_cast<int>(k);
    const TaskControllerFeature& f = features_[k];
    const std::string name = "feature " + std::to_string(k + 1) + " (" + std::string(toString(f.kind)) + ")";
    if (f.kind == TaskFeatureKind::Point || f.kind == TaskFeatureKind::LogDepth) {
      const Vector3d P = cdMo * Vector3d(oP_.col(f.point));
      if (!(P.z() > 0.0))
        throw InvalidArgument("TaskController::setDesired: " + name + ": point " + std::to_string(f.point + 1) +
                              " is behind the desired camera (Z* = " + formatNumber(P.z()) + " m)");
      if (f.kind == TaskFeatureKind::Point) d.setPoint(i, P.x() / P.z(), P.y() / P.z(), P.z());
      else d.setLogDepth(i, P.x() / P.z(), P.y() / P.z(), P.z(), 1.0);
    }
  }
  if (writePoseFeatures(cdMo, d) != StepStatus::Ok)
    throw InvalidArgument("TaskController::setDesired: a line passes through the desired camera's centre");
  task_.setDesired(d);  // throws naming the feature
  has_desired_ = true;
}

void TaskController::start(const ControlInput&) {
  cV_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
  smooth_state_.reset();
}

StepStatus TaskController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  if (!in.measurements) {  // zero-order hold between frames
    command.value = cV_;
    return held_;
  }
  const Measurements& m = *in.measurements;
  const Eigen::Index n = oP_.cols();
  StepStatus st = StepStatus::Ok;
  if (!has_desired_ || m.xy.cols() != n || static_cast<Eigen::Index>(m.point_status.size()) != n ||
      m.depth_m.size() != n)
    st = StepStatus::InvalidInput;
  Pose cMo = Pose::Identity();
  if (st == StepStatus::Ok && needs_pose_) {
    if (!in.robot || !in.robot->has_camera_pose || !in.robot->bMc.matrix().allFinite()) {
      st = StepStatus::NotFinite;
    } else {
      cMo = in.robot->bMc.inverse() * bMo_;
      if (!isRotation(cMo.linear())) st = StepStatus::InvalidInput;
    }
  }
  if (st == StepStatus::Ok && needs_pose_) st = writePoseFeatures(cMo, current_);
  for (std::size_t k = 0; k < features_.size() && st == StepStatus::Ok; ++k) {
    const int i = static_cast<int>(k);
    const TaskControllerFeature& f = features_[k];
    if (f.kind != TaskFeatureKind::Point && f.kind != TaskFeatureKind::LogDepth && f.kind != TaskFeatureKind::Line)
      continue;
    const auto a = static_cast<std::size_t>(f.point);
    if (m.point_status[a] != FeatureStatus::Ok) {
      st = StepStatus::FeatureLost;
      break;
    }
    const Vector2d xy = m.xy.col(f.point);
    if (f.kind == TaskFeatureKind::Point) {
      current_.setPoint(i, xy.x(), xy.y(), m.depth_m(f.point));
    } else if (f.kind == TaskFeatureKind::LogDepth) {
      const double Z = m.depth_m(f.point);
      current_.setLogDepth(i, xy.x(), xy.y(), Z, Z / Z_star_(f.point));
    } else {
      if (m.point_status[static_cast<std::size_t>(f.point2)] != FeatureStatus::Ok) {
        st = StepStatus::FeatureLost;
        break;
      }
      // The measured image line through the two points, with the sign of the one projected
      // from the pose (written by writePoseFeatures: its plane is kept).
      const Vector2d dxy = m.xy.col(f.point2) - xy;
      if (!(dxy.norm() > 1e-12)) {
        st = dxy.allFinite() ? StepStatus::FeatureLost : StepStatus::NotFinite;
        break;
      }
      const Vector2d nrm = Vector2d(-dxy.y(), dxy.x()) / dxy.norm();
      LineFeature line;
      line.rho = nrm.dot(xy);
      line.theta = std::atan2(nrm.y(), nrm.x());
      if (std::cos(line.theta - lines_[k].theta) < 0.0) {
        line.rho = -line.rho;
        line.theta = wrapAngle(line.theta + kPi);
      }
      line.plane = lines_[k].plane;
      current_.setLine(i, line);
    }
  }
  if (st == StepStatus::Ok) st = task_.step(current_, cV_);
  if (st == StepStatus::Ok) {
    error_norm_ = task_.error().norm();
    smooth_state_.apply(smooth_, task_.gainUsed(), in.time_s, cV_);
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
