#include "vservo/simulation/hexapod_robot.hpp"

#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo {

KinematicHexapod::KinematicHexapod(const HexapodModel& robot, const Pose& start_bMp, double joint_rate_hz)
    : robot_(robot), dt_(1.0 / joint_rate_hz), bMp_(start_bMp), prev_bMp_(start_bMp) {
  if (const std::string why = robot.validate(); !why.empty()) throw InvalidArgument("KinematicHexapod: robot." + why);
  if (!(joint_rate_hz > 0.0) || !std::isfinite(joint_rate_hz))
    throw InvalidArgument("KinematicHexapod: joint_rate_hz must be a finite number > 0");
  std::string why;
  if (hexapodReach(robot_, start_bMp, nullptr, &why) != HexapodReach::Ok)
    throw InvalidArgument("KinematicHexapod: start: " + why);
  q_ = hexapodLegs(robot_, start_bMp).q;
}

StepStatus KinematicHexapod::send(const Command& command) {
  auto refuse = [&](StepStatus st, std::string why) {
    q_dot_.setZero();
    has_prev_ = false;
    refusal_ = std::move(why);
    return st;
  };
  if (command.kind != CommandKind::JointVelocity || command.value.size() != 6)
    return refuse(StepStatus::InvalidInput, "not 6 leg velocities");
  if (!command.allFinite()) return refuse(StepStatus::NotFinite, "a leg velocity is not finite");
  const LegVector q_dot = command.value.head<6>();
  for (int i = 0; i < 6; ++i)
    if (std::abs(q_dot(i)) > robot_.qdot_max * (1.0 + 1e-9))
      return refuse(StepStatus::JointSpeedLimit, "leg " + std::to_string(i + 1) + " commanded at " +
                                                     formatNumber(q_dot(i) * 1e3) + " mm/s, above its " +
                                                     formatNumber(robot_.qdot_max * 1e3) + " mm/s");
  const LegVector q_next = q_ + q_dot * dt_;
  for (int i = 0; i < 6; ++i)
    if (q_next(i) < robot_.q_min || q_next(i) > robot_.q_max)
      return refuse(StepStatus::JointLimit, "leg " + std::to_string(i + 1) + " would be " + formatNumber(q_next(i) * 1e3) +
                                                " mm long, outside its stroke [" + formatNumber(robot_.q_min * 1e3) +
                                                ", " + formatNumber(robot_.q_max * 1e3) + "] mm");
  // Newton from the extrapolated pose (one step closer than the current one).
  Pose guess = bMp_;
  if (has_prev_) {
    guess = expSE3(logSE3(bMp_ * prev_bMp_.inverse())) * bMp_;
  }
  const HexapodFkResult fk = hexapodForwardKinematics(robot_, q_next, guess);
  if (fk.status != HexapodFkStatus::Converged || fk.assembly_mode_changed)
    return refuse(StepStatus::KinematicsFailed,
                  fk.status != HexapodFkStatus::Converged
                      ? "the forward kinematics " + std::string(toString(fk.status))
                      : "the forward kinematics landed in another assembly mode (a parallel singularity was crossed)");
  std::string why;
  if (hexapodReach(robot_, fk.bMp, nullptr, &why) != HexapodReach::Ok) return refuse(StepStatus::WorkspaceLimit, why);
  q_ = q_next;
  q_dot_ = q_dot;
  prev_bMp_ = bMp_;
  has_prev_ = true;
  bMp_ = fk.bMp;
  ++steps_;
  refusal_.clear();
  return StepStatus::Ok;
}

StepStatus KinematicHexapod::state(RobotState& s) {
  s.time_s = static_cast<double>(steps_) * dt_;
  s.q = q_;
  s.q_dot = q_dot_;
  s.has_camera_pose = false;
  s.has_camera_twist = false;
  return StepStatus::Ok;
}

RobotLimits KinematicHexapod::limits() const {
  RobotLimits l;
  l.q_min = JointVector::Constant(6, robot_.q_min);
  l.q_max = JointVector::Constant(6, robot_.q_max);
  l.qdot_max = JointVector::Constant(6, robot_.qdot_max);
  return l;
}

std::string HexapodCameraSettings::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!cMb.matrix().allFinite()) return "camera_pose: must be finite";
  if (cycles_per_frame < 1) return "cycles_per_frame: must be >= 1";
  if (!(min_visible_px >= 0.0) || !std::isfinite(min_visible_px)) return "min_visible_px: must be a finite number >= 0";
  if (!(noise_max_rad >= 0.0) || !std::isfinite(noise_max_rad)) return "edge_noise: must be a finite number >= 0";
  return {};
}

HexapodEdgeCamera::HexapodEdgeCamera(const HexapodCameraSettings& settings, const KinematicHexapod& robot)
    : s_(settings), robot_(robot), rng_(settings.seed) {
  if (const std::string why = s_.validate(); !why.empty()) throw InvalidArgument("HexapodEdgeCamera: " + why);
}

void HexapodEdgeCamera::observe(const Pose& bMp, double noise, Measurements& m) {
  const Matrix3d K = s_.camera.K();
  imgs_ = hexapodLegImages(robot_.model(), s_.camera, s_.cMb, bMp);
  for (std::size_t i = 0; i < 6; ++i) {
    const RodImage& img = imgs_[i];
    for (std::size_t k = 0; k < 2; ++k) {
      const auto idx = 2 * i + k;
      m.line_status[idx] = !img.exists                          ? FeatureStatus::NotFound
                           : img.visible_px >= s_.min_visible_px ? FeatureStatus::Ok
                                                                 : FeatureStatus::OutOfView;
      if (!img.exists) {
        m.lines.col(static_cast<Eigen::Index>(idx)).setConstant(kNaN);
        continue;
      }
      m.lines.col(static_cast<Eigen::Index>(idx)) = pixelLine(K, perturbEdgeNormal(img.n[k], noise, rng_));
      m.line_sigma_rad(static_cast<Eigen::Index>(idx)) = noise > 0.0 ? noise / std::sqrt(3.0) : kNaN;
    }
  }
}

FrameStatus HexapodEdgeCamera::grab(const FrameRequest& request, Frame& frame) {
  if (request.cycle % s_.cycles_per_frame != 0) return FrameStatus::None;
  if (frame.features.lineCount() != 12 || frame.features.pointCount() != 0) frame.features.resize(0, 12);
  frame.has_image = false;
  frame.has_features = true;
  frame.index = request.cycle / s_.cycles_per_frame;
  frame.capture_time_s = static_cast<double>(frame.index) * (static_cast<double>(s_.cycles_per_frame) * robot_.dt());
  observe(robot_.bMp(), s_.noise_max_rad, frame.features);
  frame.features.frame = frame.index;
  frame.features.time_s = frame.capture_time_s;
  return FrameStatus::New;
}

}  // namespace vservo
