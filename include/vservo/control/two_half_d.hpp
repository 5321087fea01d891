// vservo/control/two_half_d.hpp - 2 1/2 D visual servoing (Malis, Chaumette & Boudet, IEEE T-RA
// 15(2), 1999): the image coordinates of one reference point, its depth ratio and the rotation
// to the goal, so that the image and 3D parts decouple:
//
//   s  = (x, y, log(Z / Z*), theta u of c*Rc)      s* = (x*, y*, 0, 0)
//   L  = [ L_xy(x, y, Z)      ]   = [ L_v  L_vw ]       (features/point.hpp, pose_features.hpp)
//        [ 0 0 -1/Z  -y x 0   ]     [ 0    L_w  ]
//        [ 0  L_w             ]
//   cV = -lambda(|L^+ e|_inf) L^+ e                  (with the interaction at the current
//                                                     features: w = -lambda theta u, and the
//                                                     point moves on a straight image line)
// Frames: c the current camera, c* the desired camera; cV = (v, w) in c, m/s and rad/s; x, y
// normalised; Z, Z* metres. Inputs per step: the point (x, y), its depth Z (m) and c*Rc. From a
// pose (cMo measured, cdMo the goal): Z the point's depth, c*Rc = cdRo cRo^T. From a homography
// of the target's points (no model): c*Rc and the ratio r = Z/Z* from its decomposition, Z = r Z*
// with Z* an estimate (its error only scales the translation gain: Malis 1999, Sec. V).
// ViSP: vpServo with vpFeaturePoint, vpFeatureDepth and vpFeatureThetaU(cdRc), in that order.
// stepFromHomography() takes the homography (geometry/homography.hpp) and the plane's normal in
// the desired frame.
#pragma once

#include "vservo/control/task.hpp"

namespace vservo {

/// Where a 2 1/2 D controller takes c*Rc and the depth ratio from (a scenario's
/// controller.rotation): the homography of the measured points (TwoHalfDController, no model of
/// the target) or a pose (TwoHalfDPoseController: control/pose_controllers.hpp).
enum class TwoHalfDSource { Homography, Pose };

constexpr std::string_view toString(TwoHalfDSource s) { return s == TwoHalfDSource::Homography ? "homography" : "pose"; }

struct TwoHalfDSettings {
  AdaptiveGain gain = AdaptiveGain::constant(0.5);
  InteractionAt interaction = InteractionAt::Current;
  InverseSettings inverse;
  std::string validate() const;
};

class TwoHalfD {
 public:
  /// Throws InvalidArgument on bad settings.
  explicit TwoHalfD(const TwoHalfDSettings& settings);
  /// The goal: the reference point's normalised coordinates and depth Z* (m). Throws
  /// InvalidArgument when not finite or Z* <= 0.
  void setDesired(const Vector2d& xy_star, double Z_star);
  bool hasDesired() const { return task_.hasDesired(); }
  /// One evaluation. Writes cV (camera frame). Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or cdRc is not a rotation (1e-6)
  ///   NotFinite     a NaN or Inf in xy, Z, cdRc or the result
  ///   FeatureLost   Z <= 0 (the point is behind the camera)
  ///   Singular      L too ill-conditioned
  /// and a zero cV whenever it is not Ok.
  StepStatus step(const Vector2d& xy, double Z, const Matrix3d& cdRc, Twist& cV);
  /// The same from the measured pose cMo, the goal cdMo and the reference point oP (target
  /// frame, m); setDesired() must have been called with that point seen from cdMo. Returns Ok,
  /// InvalidInput, NotFinite (also a NaN in the poses or oP), FeatureLost (also oP behind the
  /// camera) or Singular as step(), and a zero cV whenever it is not Ok.
  StepStatus stepFromPose(const Pose& cMo, const Pose& cdMo, const Vector3d& oP, Twist& cV);

  /// The same from the Euclidean homography H of the target's plane (x ~ H x*, scaled as
  /// HomographyEstimator gives it: geometry/homography.hpp), the plane's unit normal n* in the
  /// desired camera frame and the reference point's current image xy; the reference point must
  /// lie on the plane. c*Rc = (cRc*)^T from rotationFromHomography(), Z = (H x*)_z Z* (the depth
  /// ratio times the Z* of setDesired(), an estimate: its error scales the translation only).
  /// No model of the target. Returns Ok, InvalidInput, NotFinite (also a NaN in H or n*),
  /// FeatureLost (also a ratio (H x*)_z <= 0) or Singular (also an H that gives no rotation) as
  /// step(), and a zero cV whenever it is not Ok.
  StepStatus stepFromHomography(const Matrix3d& H, const Vector3d& n_star, const Vector2d& xy, Twist& cV);

  const TwoHalfDSettings& settings() const { return settings_; }
  StepStatus lastStatus() const { return status_; }
  const Eigen::VectorXd& error() const { return task_.error(); }  ///< (x - x*, y - y*, log(Z/Z*), theta u)
  const Task::StackedL& interactionMatrix() const { return task_.interactionMatrix(); }
  const InverseReport& inverseReport() const { return task_.inverseReport(); }
  double gainUsed() const { return task_.gainUsed(); }
  const Task& task() const { return task_; }

 private:
  TwoHalfDSettings settings_;
  Task task_;
  TaskFeatures current_;
  double Z_star_ = 1.0;
  Vector2d xy_star_ = Vector2d::Zero();
  StepStatus status_ = StepStatus::Ok;
};

}  // namespace vservo
