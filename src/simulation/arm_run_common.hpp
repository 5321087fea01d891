// Private: what the arm experiments (arm_ibvs, planning) share - the trajectory.csv columns, the
// per-step statistics (joint-limit margins, camera travel, depths, visibility) and the common
// summary.json fields.
#pragma once

#include <limits>
#include <optional>
#include <random>
#include <string_view>

#include <nlohmann/json.hpp>

#include "vservo/io/trajectory_log.hpp"
#include "vservo/simulation/arm_tasks.hpp"

namespace vservo::detail {

/// Everything one row of an arm run's trajectory.csv holds.
struct ArmRowData {
  double time = 0.0;
  int stage = 0;  ///< 0 classic IBVS; 1 depth estimate, 2 planning, 3 plan execution, 4 AIBVS
  long frame = -1;
  const PointObservation* obs = nullptr;  ///< null: pixels not measured at this row
  Pose bMc = Pose::Identity();
  const JointVector* q = nullptr;
  const JointVector* q_dot = nullptr;
  Twist cV = Twist::Zero();  ///< commanded twist (camera frame)
  Twist cA = Twist::Zero();  ///< commanded acceleration (camera frame; NaN when not used)
  double speed_scale = 1.0;
  double condition = std::numeric_limits<double>::quiet_NaN();  ///< of eJe (arm_condition)
  /// Of the interaction matrix at this frame, also when it was found singular (NaN: not computed).
  double interaction_condition = std::numeric_limits<double>::quiet_NaN();
};

/// The stop a camera frame decides before any control law, in this order: a point out of the
/// image (feature_lost), a NaN in the measurement (failed / not_finite), every point within the
/// pixel tolerance (converged), a point beyond stop.max_depth_m (diverged). Sets `stop` (and
/// `last` for a fault) and returns true when the run stops at this frame.
bool frameStops(const PointObservation& obs, const Vector4d& pixel_errors, const ArmStopRule& rule,
                std::optional<RunStatus>& stop, StepStatus& last);

class ArmRun {
 public:
  ArmRun(const ArmSetup& setup, const SerialArm& arm);

  /// Call after every joint step (and once at the start) with the current state.
  void track(const EyeInHandArm& sim);
  /// Call at every camera frame with its observation (updates errors and visibility).
  void trackFrame(double time, const PointObservation& obs, double frame_period);
  /// Appends a row.
  void row(std::string_view status, const ArmRowData& r);

  /// Per-point pixel distances to the desired pixels (NaN for a point behind the camera).
  Vector4d pixelErrors(const PointObservation& obs) const;
  /// Norm of the normalised error s - s* (NaN if a point is behind the camera).
  double featureError(const PointObservation& obs) const;

  /// Writes the fields every arm run shares into summary (see docs/cli.md and
  /// docs/planning.md). final_obs is the last frame's observation.
  void summarize(nlohmann::json& summary, const EyeInHandArm& sim, const PointObservation& final_obs) const;

  TrajectoryLog& log() { return log_; }
  const Points4& desiredPixels() const { return uv_star_; }
  const Points4& desiredPoints() const { return xy_star_; }
  const Vector4d& desiredDepths() const { return Z_star_; }
  const Points3x4& targetInBase() const { return bP_; }
  /// Replaces the desired pixels (e.g. by those extracted from an image of the desired view).
  void setDesiredPixels(const Points4& uv);
  double initialFeatureError() const { return initial_error_; }

 private:
  const ArmSetup& setup_;
  const SerialArm& arm_;
  Points3x4 bP_;
  Points4 uv_star_, xy_star_;
  Vector4d Z_star_;
  Vector6d sn_star_ = Vector6d::Zero();
  TrajectoryLog log_;
  // statistics
  JointVector min_margin_;
  Vector3d start_position_;
  Vector3d last_position_;
  double path_length_ = 0.0;
  double max_distance_ = 0.0;
  double min_workspace_margin_ = std::numeric_limits<double>::infinity();
  double min_depth_ = std::numeric_limits<double>::infinity();
  double max_depth_ = 0.0;
  double initial_mean_depth_ = std::numeric_limits<double>::quiet_NaN();
  double max_mean_depth_ = 0.0;
  long steps_ = 0;
  long speed_limited_steps_ = 0;
  double max_arm_condition_ = 0.0;
  double out_of_view_time_ = 0.0;
  double first_out_of_view_ = std::numeric_limits<double>::quiet_NaN();
  double initial_error_ = std::numeric_limits<double>::quiet_NaN();
  bool first_frame_ = true;
};

/// What the controller's camera sees of the target: the exact projection (vision: geometric)
/// or, with vision: images, a rendered image and the corner tracker's pixels. In images mode
/// a corner the tracker lost has NaN pixels and the observation is not all_in_image: the
/// controller never receives the true projection in its place. Z is always the simulated depth
/// (for logging and the optional true-depth controllers; a camera measures no depth).
class ArmCamera {
 public:
  ArmCamera(const ArmSetup& setup, const Points3x4& bP, FrameSink* sink);
  /// One camera frame at bMc (index >= 0; -1 for an extra frame outside the clock).
  PointObservation frame(const Pose& bMc, long index, double time);
  /// The next frame re-initialises the tracker around these pixels (images mode).
  void reinitialise(const Points4& uv);
  bool images() const { return setup_.vision == VisionMode::Images; }
  /// Desired pixels: extracted from a rendered image at the desired pose (images mode), else the
  /// exact projection.
  const Points4& desiredPixels() const { return uv_star_; }
  /// Statistics of the extraction against the truth (images mode).
  double maxCornerErrorPx() const { return max_error_; }
  long lostCornerFrames() const { return lost_frames_; }
  long reinitialisations() const { return reinitialisations_; }

 private:
  cv::Mat render(const Pose& bMc);
  const ArmSetup& setup_;
  CameraIntrinsics model_;  ///< the controller's intrinsics
  Points3x4 bP_;
  FrameSink* sink_;
  std::mt19937_64 rng_;     ///< pixel noise (geometric mode)
  std::normal_distribution<double> noise_{0.0, 1.0};
  std::optional<SceneRenderer> renderer_;
  std::optional<CornerTracker> tracker_;
  bool initialise_next_ = true;
  Points4 init_uv_ = Points4::Zero();
  Points4 uv_star_ = Points4::Zero();
  double max_error_ = 0.0;
  long lost_frames_ = 0;
  long reinitialisations_ = 0;
};

/// Degrees of a joint vector as a JSON array.
nlohmann::json degrees(const JointVector& q);
/// A 2x4 matrix of pixels as [[u, v], ...].
nlohmann::json pixelsJson(const Points4& uv);

}  // namespace vservo::detail
