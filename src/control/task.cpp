#include "vservo/control/task.hpp"

#include <algorithm>
#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/units.hpp"
#include "vservo/features/point.hpp"
#include "vservo/features/pose_features.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo {

namespace {

int totalRows(const std::vector<TaskFeatureKind>& kinds) {
  int rows = 0;
  for (TaskFeatureKind k : kinds) rows += featureRows(k);
  return rows;
}

bool linePassesThroughCentre(const double* plane) {
  const double n = std::sqrt(plane[0] * plane[0] + plane[1] * plane[1] + plane[2] * plane[2]);
  return !(std::abs(plane[3]) >= 1e-6 * n) || !(n > 0.0);
}

// ViSP's wrap of a theta error (vpFeatureLine::error).
double wrapAngleError(double err) {
  while (err < -kPi) err += kTwoPi;
  while (err > kPi) err -= kTwoPi;
  return err;
}

std::string featureName(int i, TaskFeatureKind k) {
  return "feature " + std::to_string(i) + " (" + std::string(toString(k)) + ")";
}

}  // namespace

std::string TaskSettings::validate() const {
  if (features.empty()) return "features: a task needs at least one feature";
  const int rows = totalRows(features);
  if (rows > kMaxTaskRows)
    return "features: " + std::to_string(rows) + " rows, more than the " + std::to_string(kMaxTaskRows) + " a task takes";
  if (std::string why = gain.validate(); !why.empty()) return "gain." + why;
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  return {};
}

// ---- TaskFeatures ----

TaskFeatures::TaskFeatures(const std::vector<TaskFeatureKind>& kinds)
    : kinds_(kinds), offset_(kinds.size()), set_(kinds.size(), 0) {
  int row = 0;
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    offset_[i] = row;
    row += featureRows(kinds[i]);
  }
  s_ = Eigen::VectorXd::Zero(std::max(row, 1));
  aux_ = Eigen::Matrix<double, 9, Eigen::Dynamic>::Zero(9, std::max<Eigen::Index>(1, static_cast<Eigen::Index>(kinds.size())));
}

void TaskFeatures::clear() { std::fill(set_.begin(), set_.end(), 0); }

StepStatus TaskFeatures::setPoint(int i, double x, double y, double Z) {
  if (!is(i, TaskFeatureKind::Point)) return StepStatus::InvalidInput;
  const int o = offset_[static_cast<std::size_t>(i)];
  s_(o) = x;
  s_(o + 1) = y;
  aux_(0, i) = Z;
  set_[static_cast<std::size_t>(i)] = 1;
  return StepStatus::Ok;
}

StepStatus TaskFeatures::setLine(int i, const LineFeature& line) {
  if (!is(i, TaskFeatureKind::Line)) return StepStatus::InvalidInput;
  const int o = offset_[static_cast<std::size_t>(i)];
  s_(o) = line.rho;
  s_(o + 1) = line.theta;
  aux_.col(i).head<4>() = line.plane;
  set_[static_cast<std::size_t>(i)] = 1;
  return StepStatus::Ok;
}

StepStatus TaskFeatures::setTranslationCdMc(int i, const Pose& cdMc) {
  if (!is(i, TaskFeatureKind::TranslationCdMc)) return StepStatus::InvalidInput;
  const int o = offset_[static_cast<std::size_t>(i)];
  s_.segment<3>(o) = cdMc.translation();
  Eigen::Map<Matrix3d>(aux_.col(i).data()) = cdMc.linear();  // column-major c*Rc
  set_[static_cast<std::size_t>(i)] = 1;
  return StepStatus::Ok;
}

StepStatus TaskFeatures::setTranslationCMo(int i, const Vector3d& cto) {
  if (!is(i, TaskFeatureKind::TranslationCMo)) return StepStatus::InvalidInput;
  s_.segment<3>(offset_[static_cast<std::size_t>(i)]) = cto;
  set_[static_cast<std::size_t>(i)] = 1;
  return StepStatus::Ok;
}

StepStatus TaskFeatures::setThetaUVector(int i, const Vector3d& tu) {
  if (!is(i, TaskFeatureKind::ThetaUCdRc) && !is(i, TaskFeatureKind::ThetaUCRcd)) return StepStatus::InvalidInput;
  s_.segment<3>(offset_[static_cast<std::size_t>(i)]) = tu;
  set_[static_cast<std::size_t>(i)] = 1;
  return StepStatus::Ok;
}

StepStatus TaskFeatures::setThetaU(int i, const Matrix3d& R) {
  if (!is(i, TaskFeatureKind::ThetaUCdRc) && !is(i, TaskFeatureKind::ThetaUCRcd)) return StepStatus::InvalidInput;
  if (!R.allFinite()) {  // keep the NaN for step() to report
    s_.segment<3>(offset_[static_cast<std::size_t>(i)]).setConstant(kNaN);
    set_[static_cast<std::size_t>(i)] = 1;
    return StepStatus::Ok;
  }
  return setThetaUVector(i, logSO3(R));
}

StepStatus TaskFeatures::setLogDepth(int i, double x, double y, double Z, double Z_over_Zstar) {
  if (!is(i, TaskFeatureKind::LogDepth)) return StepStatus::InvalidInput;
  // log of a ratio <= 0 is NaN or -inf: keep the ratio for the checks
  s_(offset_[static_cast<std::size_t>(i)]) = Z_over_Zstar > 0.0 ? std::log(Z_over_Zstar) : 0.0;
  aux_(0, i) = x;
  aux_(1, i) = y;
  aux_(2, i) = Z;
  aux_(3, i) = Z_over_Zstar;
  set_[static_cast<std::size_t>(i)] = 1;
  return StepStatus::Ok;
}

// ---- Task ----

Task::Task(const TaskSettings& settings)
    : settings_(settings),
      rows_(std::max(1, totalRows(settings.features))),
      desired_(settings.features),
      L_(StackedL::Zero(rows_, 6)),
      L_star_(StackedL::Zero(rows_, 6)),
      e_(Eigen::VectorXd::Zero(rows_)),
      solver_(rows_, settings.inverse) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("Task settings: " + why);
  x_.setZero();
}

void Task::interactionAt(const TaskFeatures& f, StackedL& L) const {
  for (int i = 0; i < f.count(); ++i) {
    const int o = f.offset_[static_cast<std::size_t>(i)];
    const auto a = f.aux_.col(i);
    switch (f.kinds_[static_cast<std::size_t>(i)]) {
      case TaskFeatureKind::Point:
        pointInteraction(f.s_(o), f.s_(o + 1), a(0), L.middleRows<2>(o));
        break;
      case TaskFeatureKind::Line:
        lineInteraction(f.s_(o), f.s_(o + 1), Vector4d(a.head<4>()), L.middleRows<2>(o));
        break;
      case TaskFeatureKind::TranslationCdMc:
        translationCdMcInteraction(Eigen::Map<const Matrix3d>(a.data()), L.middleRows<3>(o));
        break;
      case TaskFeatureKind::TranslationCMo:
        translationCMoInteraction(Vector3d(f.s_.segment<3>(o)), L.middleRows<3>(o));
        break;
      case TaskFeatureKind::ThetaUCdRc:
        thetaUInteraction(Vector3d(f.s_.segment<3>(o)), true, L.middleRows<3>(o));
        break;
      case TaskFeatureKind::ThetaUCRcd:
        thetaUInteraction(Vector3d(f.s_.segment<3>(o)), false, L.middleRows<3>(o));
        break;
      case TaskFeatureKind::LogDepth:
        logDepthInteraction(a(0), a(1), a(2), L.middleRows<1>(o));
        break;
    }
  }
}

StepStatus Task::checkValues(const TaskFeatures& f) const {
  if (f.kinds_ != settings_.features) return StepStatus::InvalidInput;
  for (std::size_t i = 0; i < f.set_.size(); ++i)
    if (!f.set_[i]) return StepStatus::InvalidInput;
  if (!f.s_.allFinite() || !f.aux_.allFinite()) return StepStatus::NotFinite;
  for (int i = 0; i < f.count(); ++i) {
    const auto a = f.aux_.col(i);
    switch (f.kinds_[static_cast<std::size_t>(i)]) {
      case TaskFeatureKind::Point:
        if (!(a(0) > 0.0)) return StepStatus::FeatureLost;
        break;
      case TaskFeatureKind::LogDepth:
        if (!(a(2) > 0.0) || !(a(3) > 0.0)) return StepStatus::FeatureLost;
        break;
      case TaskFeatureKind::Line:
        if (linePassesThroughCentre(a.data())) return StepStatus::FeatureLost;
        break;
      default:
        break;
    }
  }
  return StepStatus::Ok;
}

void Task::setDesired(const TaskFeatures& desired) {
  if (desired.kinds_ != settings_.features)
    throw InvalidArgument("Task::setDesired: the features were not made for this task (Task::makeFeatures())");
  TaskFeatures d = desired;
  for (int i = 0; i < d.count(); ++i) {
    const TaskFeatureKind k = d.kind(i);
    const bool zero_goal = k == TaskFeatureKind::ThetaUCdRc || k == TaskFeatureKind::ThetaUCRcd ||
                           k == TaskFeatureKind::TranslationCdMc;
    if (zero_goal && !d.isSet(i)) {  // s* = 0: the identity
      if (k == TaskFeatureKind::TranslationCdMc)
        d.setTranslationCdMc(i, Pose::Identity());
      else
        d.setThetaUVector(i, Vector3d::Zero());
      continue;
    }
    if (!d.isSet(i)) throw InvalidArgument("Task::setDesired: " + featureName(i, k) + " is not set");
    const int o = d.offset_[static_cast<std::size_t>(i)];
    const int r = featureRows(k);
    if (!d.s_.segment(o, r).allFinite() || !d.aux_.col(i).allFinite())
      throw InvalidArgument("Task::setDesired: " + featureName(i, k) + " is not finite");
    if (zero_goal && d.s_.segment(o, r).norm() > 1e-12)
      throw InvalidArgument("Task::setDesired: " + featureName(i, k) + " must be zero (its norm is " +
                            formatNumber(d.s_.segment(o, r).norm()) +
                            "): the feature is the relative pose to the goal, s* = 0 (as ViSP)");
    if (k == TaskFeatureKind::Point && !(d.aux_(0, i) > 0.0))
      throw InvalidArgument("Task::setDesired: " + featureName(i, k) + ": depth Z* = " + formatNumber(d.aux_(0, i)) +
                            " m must be > 0");
    if (k == TaskFeatureKind::LogDepth && (!(d.aux_(2, i) > 0.0) || !(d.aux_(3, i) > 0.0)))
      throw InvalidArgument("Task::setDesired: " + featureName(i, k) + ": depth Z* = " + formatNumber(d.aux_(2, i)) +
                            " m and ratio " + formatNumber(d.aux_(3, i)) + " must be > 0");
    if (k == TaskFeatureKind::Line && linePassesThroughCentre(d.aux_.col(i).data()))
      throw InvalidArgument("Task::setDesired: " + featureName(i, k) + ": the plane's D = " + formatNumber(d.aux_(3, i)) +
                            " m: the plane passes through the camera centre (D must not be 0)");
  }
  desired_ = d;
  interactionAt(desired_, L_star_);
  has_desired_ = true;
}

StepStatus Task::step(const TaskFeatures& current, Twist& cV) {
  status_ = stepImpl(current, cV);
  return status_;
}

StepStatus Task::stepImpl(const TaskFeatures& f, Twist& cV) {
  cV.setZero();
  lambda_ = kNaN;
  if (!has_desired_) return StepStatus::InvalidInput;
  if (const StepStatus st = checkValues(f); st != StepStatus::Ok) return st;

  e_ = f.s_ - desired_.s_;
  for (int i = 0; i < f.count(); ++i)
    if (f.kinds_[static_cast<std::size_t>(i)] == TaskFeatureKind::Line) {
      const int o = f.offset_[static_cast<std::size_t>(i)] + 1;
      e_(o) = wrapAngleError(e_(o));
    }
  switch (settings_.interaction) {
    case InteractionAt::Current:
      interactionAt(f, L_);
      break;
    case InteractionAt::Desired:
      L_ = L_star_;
      break;
    case InteractionAt::Mean:
      interactionAt(f, L_);
      L_ = 0.5 * (L_ + L_star_);
      break;
  }
  const InverseReport& rep = solver_.solve(L_, e_, x_);
  if (settings_.inverse.method != InverseMethod::DampedLeastSquares) {
    const int full_rank = static_cast<int>(std::min<Eigen::Index>(rows_, 6));
    if (rep.rank < full_rank || !(rep.condition <= settings_.inverse.max_condition)) return StepStatus::Singular;
  }
  lambda_ = settings_.gain(x_.cwiseAbs().maxCoeff());
  cV = -lambda_ * x_;
  if (!cV.allFinite()) {
    cV.setZero();
    return StepStatus::NotFinite;
  }
  return StepStatus::Ok;
}

}  // namespace vservo
