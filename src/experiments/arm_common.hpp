// Private: what the arm experiments (arm_ibvs, planning, arm_predictive) share - the parts every run
// builds first, the camera parts for a setup, the
// trajectory.csv columns, the per-step statistics (joint-limit margins, camera travel, depths,
// visibility) and the common summary fields.
#pragma once

#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <vector>
#include <optional>
#include <string_view>

#include "vservo/control/stop_rule.hpp"
#include "vservo/experiments/arm.hpp"
#include "vservo/simulation/point_camera.hpp"
#include "vservo/simulation/target_camera.hpp"
#include "vservo/vision/corner_extractor.hpp"
#include "vservo/core/units.hpp"

namespace vservo::detail {

/// The camera of an arm setup: a PointCamera (geometric) or a RenderedTargetCamera with the
/// CornerExtractor (images), the desired pixels (extracted from a rendered image at the desired
/// pose in images mode: teach by showing), and the extraction's error against the truth.
class ArmCameraParts {
 public:
  ArmCameraParts(const ArmSetup& setup, const ArmPlant& sim, FrameSink* sink);
  CameraSource& camera();
  FeatureExtractor& extractor() { return checked_; }
  bool images() const { return setup_.vision == VisionMode::Images; }
  /// Desired pixels: extracted (images) or the exact projection.
  const Points4& desiredPixels() const { return uv_star_; }
  /// A frame now, outside the frame clock (index -1), measured like every other frame.
  void extraFrame(double time_s, Measurements& m);
  /// The exact projection at the arm's current pose (no noise).
  void truth(Measurements& m) const;
  /// The next measured frame re-initialises the tracker around these pixels (images mode).
  void reinitialise(const Points4& uv) { checked_.reinitialise(uv); }
  double maxCornerErrorPx() const { return checked_.max_error; }
  long lostCornerFrames() const { return corners_ ? corners_->lostFrames() : 0; }
  long initialisations() const { return corners_ ? corners_->initialisations() : 0; }
  /// Sends the last measured frame to the sink (images mode).
  void sendFrame(const Frame& frame);

 private:
  /// Measures the corners' error against the truth at every extracted frame (images mode).
  class Checked final : public FeatureExtractor {
   public:
    Checked(ArmCameraParts& parts) : parts_(parts) {}
    std::string_view name() const override { return "arm_camera"; }
    int pointCount() const override { return 4; }
    int lineCount() const override { return 0; }
    void extract(const Frame& frame, Measurements& out) override;
    void reinitialise(const Eigen::Matrix2Xd& uv) override;
    double max_error = 0.0;

   private:
    ArmCameraParts& parts_;
  };
  const ArmSetup& setup_;
  const ArmPlant& sim_;
  FrameSink* sink_;
  Points3x4 bP_;
  std::optional<PointCamera> points_;
  std::optional<RenderedTargetCamera> rendered_;
  std::optional<CornerExtractor> corners_;
  std::optional<PassThroughExtractor> pass_;
  Checked checked_{*this};
  Frame extra_;
  Points4 uv_star_ = Points4::Zero();
};

/// Everything one row of an arm run's trajectory.csv holds.
struct ArmRowData {
  double time = 0.0;
  int stage = 0;  ///< 0 classic IBVS; 1 depth estimate, 2 planning, 3 plan execution, 4 AIBVS
  long frame = -1;
  const Measurements* obs = nullptr;  ///< null: pixels not measured at this row
  Pose bMc = Pose::Identity();
  const JointVector* q = nullptr;
  const JointVector* q_dot = nullptr;
  Twist cV = Twist::Zero();  ///< commanded twist (camera frame)
  Twist cA = Twist::Constant(kNaN);  ///< commanded acceleration (NaN when not used)
  double speed_scale = 1.0;
  double condition = kNaN;  ///< of eJe (arm_condition)
  /// Of the interaction matrix at this frame, also when it was found singular (NaN: not computed).
  double interaction_condition = kNaN;
};

bool allInView(const Measurements& m);
/// The camera pose the robot reports (its model: forward kinematics of the measured joints and the
/// model's hand-eye transform), what every controller-side computation uses; sim.bMc() is the
/// plant's truth, for the camera and the reported errors only.
Pose reportedCameraPose(ArmPlant& sim);
/// Smallest distance of the measured points to the image border (px, negative outside; -inf for
/// a point behind the camera or not measured).
double imageMargin(const CameraIntrinsics& camera, const Measurements& m);
bool allInFront(const Measurements& m);

class ArmRecorder {
 public:
  /// extra_columns: appended after the shared ones (NaN unless the caller fills them through
  /// the pointer row() returns, at extraOffset() + i).
  ArmRecorder(const ArmSetup& setup, const SerialArm& arm, const std::vector<std::string>& extra_columns = {});

  /// Call after every joint step (and once at the start) with the current state.
  void track(const ArmPlant& sim);
  /// Call at every camera frame with its observation (updates errors and visibility).
  void trackFrame(double time, const Measurements& obs, double frame_period);
  /// Appends a row; returns its values (the extra columns at extraOffset()).
  double* row(std::string_view status, const ArmRowData& r);
  /// A row of the arm's current state, with observation `obs` (or none).
  double* stateRow(std::string_view status, const ArmPlant& sim, int stage, long frame, const Measurements* obs,
                   const Twist& cV, const Twist* cA, double interaction_condition);
  /// Index of the first extra column.
  std::size_t extraOffset() const { return extra_offset_; }

  /// Per-point pixel distances to the desired pixels (NaN for a point behind the camera).
  Vector4d pixelErrors(const Measurements& obs) const;
  /// Norm of the normalised error s - s* (the controller's normalisation).
  double featureError(const Measurements& obs) const;

  /// The fields every arm run shares.
  void summarize(RunSummary& s, ArmRunDetails& d, const ArmPlant& sim, const Measurements& final_obs) const;

  TrajectoryLog& log() { return log_; }
  const Points4& desiredPixels() const { return uv_star_; }
  const Points4& desiredPoints() const { return xy_star_; }
  const Vector4d& desiredDepths() const { return Z_star_; }
  const Points3x4& targetInBase() const { return bP_; }
  /// Replaces the desired pixels (e.g. by those extracted from an image of the desired view).
  void setDesiredPixels(const Points4& uv);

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
  double min_workspace_margin_ = kInf;
  double min_depth_ = kInf;
  double max_depth_ = 0.0;
  double initial_mean_depth_ = kNaN;
  double max_mean_depth_ = 0.0;
  long steps_ = 0;
  long speed_limited_steps_ = 0;
  double max_arm_condition_ = 0.0;
  double out_of_view_time_ = 0.0;
  double first_out_of_view_ = kNaN;
  double initial_error_ = kNaN;
  double min_image_margin_ = kInf;
  std::size_t extra_offset_ = 0;
  bool first_frame_ = true;
};

/// What every arm run builds first, in this order: the arm, its plant at q0, the recorder
/// (trajectory.csv's shared columns plus `extra_columns`, the log reserved for the run's frames),
/// and the camera parts, whose desired pixels the recorder takes (extracted from an image of the
/// desired view in images mode).
struct ArmRun {
  ArmRun(const ArmSetup& setup, double max_time_s, FrameSink* frames, const std::vector<std::string>& extra_columns = {});
  SerialArm arm;
  std::unique_ptr<ArmPlant> plant;
  ArmPlant& sim;
  ArmRecorder rec;
  ArmCameraParts parts;
};

/// A stage's stop rule with the time left of the run's budget (budget_cycles from the start,
/// `cycle` done, at least one cycle) as its max_time_s.
inline StopRule withBudgetLeft(StopRule rule, long budget_cycles, long cycle, double period_s) {
  rule.max_time_s = static_cast<double>(std::max(1L, budget_cycles - cycle)) * period_s;
  return rule;
}

/// The joint vector in degrees.
JointVector degrees(const JointVector& q);

}  // namespace vservo::detail
