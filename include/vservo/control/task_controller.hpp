// vservo/control/task_controller.hpp - the stacked task (control/task.hpp) behind the Controller
// interface (control/controller.hpp), each feature read from what a real system has: the
// measured points, the camera pose the robot reports and the target's model.
//
// Frames: b the robot's base (the world), c the current camera, c* (cd) the desired camera, o the
// target; aMb maps b to a. The target's model: its points oP (o frame, m) and its pose bMo (m).
// Output cV = (v, w), the camera twist in c, m/s and rad/s, held between frames (zero-order
// hold), saturated after the law when limits are set (control/saturation.hpp), with the
// optional continuous variant of the gain (control/gain.hpp) before the saturation.
//
// Where each feature's current value comes from, at each frame:
//   Point i        (x, y) of the measured point i (Measurements::xy, normalised) and its measured
//                  depth Measurements::depth_m(i) (m), as classic IBVS with depth: true
//   LogDepth i     log(Z / Z*) with Z the measured depth of point i, (x, y) measured
//   Line (i, j)    (rho, theta) of the image line through the measured points i and j (x cos theta
//                  + y sin theta = rho), its plane (for L) from the pose: the 3D line through the
//                  model points i and j moved by cMo; the sign of (rho, theta) that of the line
//                  projected from the pose (vpFeatureLine's convention)
//   TranslationCdMc, ThetaUCdRc, ThetaUCRcd, TranslationCMo
//                  from cMo = bMc^-1 bMo (RobotState::bMc) and the goal cdMo
// The desired features are those of the model seen from cdMo (setDesired).
#pragma once

#include <string>
#include <vector>

#include "vservo/control/controller.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/task.hpp"

namespace vservo {

/// One feature of a TaskController: its kind and the model points it reads (0-based).
struct TaskControllerFeature {
  TaskFeatureKind kind = TaskFeatureKind::Point;
  int point = 0;   ///< Point, LogDepth: the point; Line: its first point
  int point2 = 1;  ///< Line: its second point (not `point`)
};

class TaskController final : public Controller {
 public:
  /// The task's gain, interaction and inverse from `law` (its `features` are replaced by the
  /// kinds of `features`), the target's points oP (3 x n, o frame, m) and pose bMo. Throws
  /// InvalidArgument on bad settings or saturation, no feature, a point index not in 0..n-1, a
  /// line of one point twice, a bMo that is not finite or whose rotation is not one.
  TaskController(const TaskSettings& law, const std::vector<TaskControllerFeature>& features,
                 const Eigen::Matrix3Xd& oP, const Pose& bMo, const VelocityLimits& saturation = {});
  /// The goal: the target's pose in the desired camera frame; the desired features are the
  /// model's seen from it. Throws InvalidArgument (a point behind the desired camera, a line
  /// through its centre, a rotation that is not one).
  void setDesired(const Pose& cdMo);
  /// The continuous variant of the gain (control/gain.hpp). Throws InvalidArgument for a bad mu.
  void setSmoothStart(const SmoothStart& s) {
    if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("smooth start: " + why);
    smooth_ = s;
  }
  /// Whether a feature needs the robot's camera pose (a line, a translation, a theta-u).
  bool needsPose() const { return needs_pose_; }

  std::string_view name() const override { return "task"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  int pointCount() const override { return static_cast<int>(oP_.cols()); }
  void start(const ControlInput& in) override;
  /// At a frame, the camera twist cV. Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or measurements without the n points (a
  ///                 programming error), or a pose whose rotation is not one
  ///   FeatureLost   a point a feature reads is not Ok, a depth <= 0, a line whose two
  ///                 points coincide in the image or whose 3D line passes through the camera
  ///                 centre (Task::step)
  ///   NotFinite     a NaN or Inf in the points, the depths, the pose or the result, or no
  ///                 camera pose when a feature needs one
  ///   Singular      the stacked L rank deficient or too ill-conditioned (Task::step)
  /// and a zero twist whenever it is not Ok. Between frames: the last frame's twist and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &task_.inverseReport(); }

  const Task& task() const { return task_; }
  const Twist& twist() const { return cV_; }

 private:
  /// Writes the features of `out` that come from the pose cMo (translations, theta-u, the lines'
  /// planes and signs). Returns Ok, or FeatureLost when a line passes through the camera centre.
  StepStatus writePoseFeatures(const Pose& cMo, TaskFeatures& out);

  std::vector<TaskControllerFeature> features_;
  Eigen::Matrix3Xd oP_;
  Pose bMo_;
  VelocityLimits saturation_;
  Task task_;
  TaskFeatures current_;
  Eigen::VectorXd Z_star_;
  std::vector<LineFeature> lines_;  ///< per feature: a line projected from the last pose
  Pose cdMo_ = Pose::Identity();
  bool has_desired_ = false;
  bool needs_pose_ = false;
  Twist cV_ = Twist::Zero();
  StepStatus held_ = StepStatus::Ok;
  double error_norm_ = kNaN;
  SmoothStart smooth_;
  SmoothStartState smooth_state_;
};

}  // namespace vservo
