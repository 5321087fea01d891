// vservo/simulation/hexapod_robot.hpp - the kinematic hexapod as a Robot (robots/robot.hpp), and a
// simulated camera fixed to its base that sees the legs' edges (HexapodEdgeCamera).
//
// Frames and units: base frame b, platform frame p (robots/hexapod.hpp), camera frame c (cMb: the
// base in the camera frame, the TRUE camera pose), pixel frame p. Metres, radians, seconds.
//
// KinematicHexapod: leg velocities q_dot (m/s, 6 values) in; one send() is one actuator period
// dt = 1 / joint_rate_hz with q_dot held: q' = q + q_dot dt, then the platform pose from the
// forward kinematics (Newton, warm started from the extrapolation of the last two poses). A step
// is refused, the robot staying where it is at rest, when a leg would leave its stroke or a leg
// speed exceeds qdot_max (JointLimit, JointSpeedLimit), when the forward kinematics fails or lands
// in another assembly mode (KinematicsFailed), or when the new pose puts a passive joint beyond
// its limit or two legs in collision (WorkspaceLimit). state() reports the leg lengths the
// actuators measure (q) and the last q_dot; no camera pose (the camera is fixed to the base).
//
// HexapodEdgeCamera: every `cycles_per_frame` cycles the 12 leg edges (line 2 i + k: edge k of
// leg i) from the true geometry (robots/i4r_rod_image.hpp imageCylinder of each leg's segment
// [b_i, p_i]); an edge is NotFound when the camera is inside the leg, OutOfView when less than
// min_visible_px of the leg's axis lies in the image. Legs do not occlude each other (not
// modelled). With noise_max_rad > 0 each camera-frame normal is turned by the noise model of
// features/cylinder_edge.hpp (std::mt19937_64 seeded by `seed`), then converted to a pixel line
// with the true intrinsics.
#pragma once

#include <array>
#include <random>
#include <string>

#include "vservo/robots/hexapod.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/robots/robot.hpp"
#include "vservo/vision/camera_source.hpp"

namespace vservo {

class KinematicHexapod final : public Robot {
 public:
  /// Throws InvalidArgument if the model does not validate, joint_rate_hz is not a finite number
  /// > 0, or the start pose is not reachable (the message says why).
  KinematicHexapod(const HexapodModel& robot, const Pose& start_bMp, double joint_rate_hz);

  std::string_view name() const override { return "kinematic_hexapod"; }
  CommandKinds accepts() const override { return {CommandKind::JointVelocity}; }
  double period_s() const override { return dt_; }
  /// One actuator period (see the header comment). Returns Ok, InvalidInput (not 6 leg
  /// velocities), NotFinite, JointSpeedLimit, JointLimit (stroke), KinematicsFailed,
  /// WorkspaceLimit (a passive joint limit or a leg collision); whenever it is not Ok the robot
  /// stays where it is with q_dot = 0.
  StepStatus send(const Command& command) override;
  /// Returns Ok (a simulation always knows its state).
  StepStatus state(RobotState& state) override;
  RobotLimits limits() const override;
  void stop() override { q_dot_.setZero(); }

  const HexapodModel& model() const { return robot_; }
  const LegVector& q() const { return q_; }
  const Pose& bMp() const { return bMp_; }
  double dt() const { return dt_; }
  long steps() const { return steps_; }
  /// Why the last refused send() was refused ("" after an Ok), e.g. "leg 3 would be 1152 mm long...".
  const std::string& lastRefusal() const { return refusal_; }

 private:
  HexapodModel robot_;
  double dt_;
  LegVector q_;
  LegVector q_dot_ = LegVector::Zero();
  Pose bMp_, prev_bMp_;
  bool has_prev_ = false;
  long steps_ = 0;
  std::string refusal_;
};

struct HexapodCameraSettings {
  CameraIntrinsics camera;       ///< the true camera
  Pose cMb = Pose::Identity();   ///< the true camera pose
  long cycles_per_frame = 10;
  double min_visible_px = 20.0;
  double noise_max_rad = 0.0;
  unsigned long seed = 0;
  std::string validate() const;
};

class HexapodEdgeCamera final : public CameraSource {
 public:
  /// Throws InvalidArgument on bad settings.
  HexapodEdgeCamera(const HexapodCameraSettings& settings, const KinematicHexapod& robot);
  std::string_view name() const override { return "hexapod_leg_edges"; }
  /// Returns New every cycles_per_frame cycles (the 12 edges in frame.features), None in between.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  /// The edges of the robot at bMp with the given noise (0 for the desired edges), into m (12
  /// lines; m must have been sized with resize(0, 12)). Per edge: Ok, OutOfView (less than
  /// min_visible_px of the leg in the image) or NotFound (the camera inside the leg: NaN line).
  void observe(const Pose& bMp, double noise_max_rad, Measurements& m);
  /// The legs' true images at the last frame.
  const std::array<RodImage, 6>& legImages() const { return imgs_; }

 private:
  HexapodCameraSettings s_;
  const KinematicHexapod& robot_;
  std::mt19937_64 rng_;
  std::array<RodImage, 6> imgs_;
};

}  // namespace vservo
