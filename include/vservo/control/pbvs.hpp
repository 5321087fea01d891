// vservo/control/pbvs.hpp - position-based visual servoing from a measured pose of the target
// (the simulator's, PnP on the target's points, an AprilTag), with the two usual error choices
// (Chaumette & Hutchinson, IEEE RAM 2006, Sec. IV):
//
// Frames: c the current camera, c* (cd) the desired camera, o the target; aMb maps b to a.
// Inputs: cMo measured at each step, cdMo (the goal) set once; metres and radians.
// Output: cV = (v, w), the camera twist in the current camera frame, m/s and rad/s.
//
//   PbvsError::CdMc   s = (c*t_c, theta u of c*Rc), cdMc = cdMo cMo^-1, s* = 0,
//                     L = [ c*Rc 0 ; 0 L_w ]  ->  v = -lambda c*Rc^T c*t_c, w = -lambda theta u
//                     (with the interaction at the current features): the camera's centre moves
//                     on the straight line to its goal; the target may leave the image.
//   PbvsError::CMo    s = (c t_o, theta u of c*Rc), s* = (c*t_o, 0),
//                     L = [ -I [c t_o]x ; 0 L_w ]  ->  v = -lambda ((c*t_o - c t_o) + [c t_o]x theta u),
//                     w = -lambda theta u: the target's origin moves on the straight line to its
//                     goal in the camera frame (it stays in view when both ends are); the camera
//                     does not move on a straight line.
// with L_w as in features/pose_features.hpp, lambda = lambda(|L^+ e|_inf) (control/gain.hpp),
// and L^+ e computed by the pseudo-inverse of InverseSettings like every law (ViSP's vpServo
// with vpFeatureTranslation(cdMc or cMo) and vpFeatureThetaU(cdRc)). A stacked Task underneath
// (control/task.hpp): the interaction may be taken at the desired features or the mean too.
#pragma once

#include "vservo/control/task.hpp"

namespace vservo {

enum class PbvsError { CdMc, CMo };

constexpr std::string_view toString(PbvsError e) { return e == PbvsError::CdMc ? "cdMc" : "cMo"; }

struct PbvsSettings {
  PbvsError error = PbvsError::CdMc;
  AdaptiveGain gain = AdaptiveGain::constant(0.5);
  InteractionAt interaction = InteractionAt::Current;
  InverseSettings inverse;
  std::string validate() const;
};

class Pbvs {
 public:
  /// Throws InvalidArgument on bad settings.
  explicit Pbvs(const PbvsSettings& settings);
  /// The goal: the target's pose in the desired camera frame. Throws InvalidArgument when it is
  /// not finite or its rotation is not a rotation (|R^T R - I| > 1e-6 or det R < 0).
  void setDesired(const Pose& cdMo);
  bool hasDesired() const { return task_.hasDesired(); }
  /// One evaluation from the measured pose cMo. Writes cV (camera frame). Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or cMo's rotation is not a rotation
  ///                 (|R^T R - I| > 1e-6 or det R < 0)
  ///   NotFinite     a NaN or Inf in cMo or in the result
  ///   Singular      L too ill-conditioned (theta near 2 pi cannot occur: theta <= pi)
  ///   FeatureLost   never (the task has no image features; Task::step could return it)
  /// and a zero cV whenever it is not Ok.
  StepStatus step(const Pose& cMo, Twist& cV);

  const PbvsSettings& settings() const { return settings_; }
  StepStatus lastStatus() const { return status_; }
  const Eigen::VectorXd& error() const { return task_.error(); }  ///< e (6): translation, theta u
  const Task::StackedL& interactionMatrix() const { return task_.interactionMatrix(); }
  const InverseReport& inverseReport() const { return task_.inverseReport(); }
  double gainUsed() const { return task_.gainUsed(); }
  const Task& task() const { return task_; }

 private:
  PbvsSettings settings_;
  Task task_;
  TaskFeatures current_;
  Pose cdMo_ = Pose::Identity();
  StepStatus status_ = StepStatus::Ok;
};

/// Whether R is a rotation to 1e-6 (|R^T R - I|_max <= 1e-6 and det R > 0) and finite.
bool isRotation(const Matrix3d& R);

}  // namespace vservo
