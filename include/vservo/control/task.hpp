// vservo/control/task.hpp - a visual-servoing task of stacked features (ViSP's vpServo with its
// vpFeature* on the eye-in-hand camera) for any mix of
//   point        s = (x, y)           normalised coordinates, with the depth Z (m)  features/point.hpp
//   line         s = (rho, theta)     x cos(theta) + y sin(theta) = rho, with a plane of its 3D
//                                     line (vpFeatureLine)                          features/line.hpp
//   translation  s = c*t_c (of cdMc) or c t_o (of cMo), m (vpFeatureTranslation)    features/pose_features.hpp
//   theta-u      s = theta u of c*Rc or of cRc*, rad (vpFeatureThetaU)              features/pose_features.hpp
//   log depth    s = log(Z / Z*) of a point, with its (x, y, Z) (vpFeatureDepth)    features/pose_features.hpp
// and the law of vpServo::computeControlLaw:
//   e = s - s*                    (the error of a line's theta wrapped to [-pi, pi])
//   x = L^+ e                     (L the stacked interaction matrix: at the current features, at
//                                  the desired ones, or their mean (L + L*)/2)
//   cV = -lambda(|x|_inf) x       (control/gain.hpp: constant or vpAdaptiveGain)
// cV is the camera twist (v, w) in the current camera frame c, m/s and rad/s.
//
// Model/data split: TaskSettings is the immutable description (the features, in order, the gain,
// the interaction choice, the pseudo-inverse), validated once by the constructor; Task owns the
// preallocated workspace and TaskFeatures (made by the task, for its features) holds one set of
// feature values. step() allocates nothing and never throws. On points alone it computes what
// PointIbvs does (control/ibvs.hpp, the fast path), to rounding.
//
// Departures from ViSP, on purpose: the theta-u and cdMc-translation features have s* = 0 and
// TaskFeatures for the desired side need not set them (ViSP throws when s* != 0; vservo refuses
// it in setDesired()); a rank-deficient L gives Singular and a zero twist where ViSP returns a
// pseudo-inverse solution (as PointIbvs: a task that cannot constrain its six velocities is a
// setup error in vservo); the pseudo-inverse is InverseSettings' (normal equations by default,
// ViSP's SVD with InverseMethod::Svd), the same twist to 1e-12 on well-conditioned tasks.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "vservo/control/gain.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/least_squares.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"
#include "vservo/features/line.hpp"

namespace vservo {

enum class TaskFeatureKind {
  Point,            ///< (x, y) with Z                       2 rows
  Line,             ///< (rho, theta) with a plane           2 rows
  TranslationCdMc,  ///< c*t_c, s* = 0                       3 rows
  TranslationCMo,   ///< c t_o, s* = c*t_o                   3 rows
  ThetaUCdRc,       ///< theta u of c*Rc, s* = 0             3 rows
  ThetaUCRcd,       ///< theta u of cRc*, s* = 0             3 rows
  LogDepth,         ///< log(Z / Z*) with (x, y, Z)          1 row
};

constexpr std::string_view toString(TaskFeatureKind k) {
  switch (k) {
    case TaskFeatureKind::Point: return "point";
    case TaskFeatureKind::Line: return "line";
    case TaskFeatureKind::TranslationCdMc: return "translation_cdMc";
    case TaskFeatureKind::TranslationCMo: return "translation_cMo";
    case TaskFeatureKind::ThetaUCdRc: return "theta_u_cdRc";
    case TaskFeatureKind::ThetaUCRcd: return "theta_u_cRcd";
    case TaskFeatureKind::LogDepth: return "log_depth";
  }
  return "point";
}

/// Rows of a feature kind in the stacked error and interaction matrix.
constexpr int featureRows(TaskFeatureKind k) {
  switch (k) {
    case TaskFeatureKind::Point:
    case TaskFeatureKind::Line: return 2;
    case TaskFeatureKind::LogDepth: return 1;
    default: return 3;
  }
}

/// The immutable description of a task.
struct TaskSettings {
  std::vector<TaskFeatureKind> features;  ///< in stacking order, at least one
  AdaptiveGain gain = AdaptiveGain::constant(0.5);
  InteractionAt interaction = InteractionAt::Current;
  InverseSettings inverse;
  /// Empty when valid, otherwise "field: reason" (no features; more than kMaxTaskRows rows; a bad
  /// gain or inverse).
  std::string validate() const;
};

/// Largest number of stacked rows (a 512-point task).
inline constexpr int kMaxTaskRows = 1024;

/// One set of feature values of a task (the current or the desired features), preallocated by
/// Task::makeFeatures(). Each setter writes feature i (0-based, in TaskSettings::features order)
/// and returns Ok, or InvalidInput (nothing written) when i is not a feature of that kind. Values
/// are checked by Task::step() (current) and Task::setDesired() (desired), not here.
class TaskFeatures {
 public:
  /// A point (x, y) at depth Z (m; for the desired side, Z*).
  /// Returns Ok, or InvalidInput when i is not a feature of that kind.
  StepStatus setPoint(int i, double x, double y, double Z);
  /// A line (rho, theta) with a plane of its 3D line in the camera frame (features/line.hpp).
  /// Returns Ok, or InvalidInput when i is not a feature of that kind.
  StepStatus setLine(int i, const LineFeature& line);
  /// Translation feature c*t_c of cdMc (kind TranslationCdMc; its rotation c*Rc is kept for L).
  /// Returns Ok, or InvalidInput when i is not a feature of that kind.
  StepStatus setTranslationCdMc(int i, const Pose& cdMc);
  /// Translation feature c t_o of cMo (m; kind TranslationCMo; desired side: c*t_o).
  /// Returns Ok, or InvalidInput when i is not a feature of that kind.
  StepStatus setTranslationCMo(int i, const Vector3d& cto);
  /// Theta-u feature from its rotation (c*Rc for ThetaUCdRc, cRc* for ThetaUCRcd).
  /// Returns Ok, or InvalidInput when i is not a feature of that kind.
  StepStatus setThetaU(int i, const Matrix3d& R);
  /// Theta-u feature from theta u itself (rad).
  /// Returns Ok, or InvalidInput when i is not a feature of that kind.
  StepStatus setThetaUVector(int i, const Vector3d& tu);
  /// log(Z / Z*) of a point (x, y) at depth Z (m), Z_over_Zstar = Z / Z* (> 0; from a pose or a
  /// homography's depth ratio). The desired side: (x*, y*, Z*) and 1. Returns Ok, or InvalidInput
  /// when i is not a feature of that kind.
  StepStatus setLogDepth(int i, double x, double y, double Z, double Z_over_Zstar);
  /// Marks every feature unset.
  void clear();

  int count() const { return static_cast<int>(kinds_.size()); }
  TaskFeatureKind kind(int i) const { return kinds_[static_cast<std::size_t>(i)]; }
  bool isSet(int i) const { return set_[static_cast<std::size_t>(i)] != 0; }
  /// The stacked feature values s (TaskSettings order; rows as featureRows()).
  const Eigen::VectorXd& values() const { return s_; }

 private:
  friend class Task;
  explicit TaskFeatures(const std::vector<TaskFeatureKind>& kinds);
  bool is(int i, TaskFeatureKind k) const {
    return i >= 0 && i < count() && kinds_[static_cast<std::size_t>(i)] == k;
  }
  std::vector<TaskFeatureKind> kinds_;
  std::vector<int> offset_;   // first row of each feature
  std::vector<char> set_;
  Eigen::VectorXd s_;
  Eigen::Matrix<double, 9, Eigen::Dynamic> aux_;  // per feature: Z; the plane; c*Rc; (x, y, Z)
};

class Task {
 public:
  using StackedL = Eigen::Matrix<double, Eigen::Dynamic, 6>;

  /// Validates the settings (throws InvalidArgument naming the field) and preallocates.
  explicit Task(const TaskSettings& settings);

  /// Empty feature values for this task (all unset).
  TaskFeatures makeFeatures() const { return TaskFeatures(settings_.features); }

  /// The desired features s*. Theta-u and cdMc-translation features may be left unset (s* = 0);
  /// when set they must be zero. Throws InvalidArgument, naming the feature, on features of
  /// another task, an unset feature, a non-finite value, a depth <= 0, a depth ratio <= 0, a line
  /// plane through the camera centre (|D| < 1e-6 |(A, B, C)|) or a non-zero theta-u / c*t_c.
  void setDesired(const TaskFeatures& desired);
  bool hasDesired() const { return has_desired_; }

  /// One evaluation of the law at the current features. Writes cV (camera frame). Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, `current` was made for another task, or a
  ///                 feature is unset (a programming error)
  ///   NotFinite     a NaN or Inf in a feature value or its data, or in the result
  ///   FeatureLost   a point or log-depth feature with Z <= 0 or Z / Z* <= 0 (behind the
  ///                 camera), or a line whose 3D line passes through the camera centre
  ///                 (|D| < 1e-6 |(A, B, C)|: its image is a point)
  ///   Singular      L has rank < min(rows, 6), or a condition number above inverse.max_condition
  ///                 (not with DampedLeastSquares)
  /// and a zero cV whenever it is not Ok.
  StepStatus step(const TaskFeatures& current, Twist& cV);

  const TaskSettings& settings() const { return settings_; }
  Eigen::Index rows() const { return rows_; }
  StepStatus lastStatus() const { return status_; }
  const Eigen::VectorXd& error() const { return e_; }          ///< e = s - s* of the last step
  const StackedL& interactionMatrix() const { return L_; }    ///< L used at the last step
  const InverseReport& inverseReport() const { return solver_.report(); }
  /// lambda(|L^+ e|_inf) of the last step (1/s; NaN when it failed before the gain).
  double gainUsed() const { return lambda_; }
  const TaskFeatures& desired() const { return desired_; }

  /// Fills L (rows() x 6) with the stacked interaction matrices at the features f (no checks).
  void interactionAt(const TaskFeatures& f, StackedL& L) const;

 private:
  StepStatus stepImpl(const TaskFeatures& f, Twist& cV);
  /// Ok, or the status the values of f give (see step()).
  StepStatus checkValues(const TaskFeatures& f) const;
  TaskSettings settings_;
  Eigen::Index rows_;
  TaskFeatures desired_;
  bool has_desired_ = false;
  StepStatus status_ = StepStatus::Ok;
  StackedL L_;
  StackedL L_star_;
  Eigen::VectorXd e_;
  LeastSquares<6> solver_;
  Vector6d x_;
  double lambda_ = kNaN;
};

}  // namespace vservo
