// vservo/control/hexapod_leg_ibvs.hpp - the Gough-Stewart hexapod servoed from the image edges of
// its legs (Andreff, Marchadier, Martinet 2005; Andreff, Dallej, Martinet 2007): the law
// (HexapodLegIbvs) and the same law behind the Controller interface (HexapodController).
//
// Inputs: the two image edges of every leg (pixel-frame lines, Measurements::lines column
// hexapodEdgeIndex(leg, edge), convention of features/cylinder_edge.hpp with A = b_i, B = p_i),
// the leg lengths the actuators report (m), and the controller's model (HexapodLawModel): the base
// joint centres b_i, the leg radius, the camera intrinsics and its pose cMb. The platform's joint
// positions are NOT part of the model: the law never uses them (docs/hexapod.md).
// Output: the platform twist tau = (V, W) in the camera frame at the camera origin (m/s, rad/s)
// and the leg velocities q_dot = J tau (m/s), J the inverse differential model.
//
// Frames: camera frame c (every vector below), base frame b (only through cMb), pixel frame p.
// Indexing: legs i = 0..5, edges k = 0..1 of a leg.
//
// The law, per observed leg (settings.legs; 3 to 6 legs):
//   leg_direction  u_i from the two edges (robots/hexapod.hpp legLineFromEdges),
//                  e_i = u_i x u_i*, N_i = -[u_i*]x M_i, M_i = legDirectionInteraction(b_i, u_i, q_i)
//   edge_normal    per used edge (one or both of each observed leg) the camera-frame normal n_ik,
//                  e_ik = n_ik x n_ik*, N_ik = -[n_ik*]x Rm(n_ik, u_i, b_i) M_i (IJRR 2007's
//                  variant: the edges themselves)
// stacked: tau = -lambda N^+ e, q_dot = J(u, b) tau. Each leg adds rank 2 at most, so 3 legs are the
// fewest for the 6 DOF. J needs the direction of every leg: all 12 edges must be measured, also
// those of legs the error does not use.
//
// The hidden robot (Briot, Martinet, Rosenzveig 2015): N loses rank where a platform twist moves
// every observed p_i along its own leg. The smallest singular value sigma_min of N and its
// condition are computed at every step (exactly: the eigenvalues of N^T N); below
// settings.min_sigma the step is refused as Singular (the run stops near the singularity rather
// than in it).
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "vservo/control/controller.hpp"
#include "vservo/control/least_squares.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/measurement.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/robots/hexapod.hpp"

namespace vservo {

/// Column of edge `edge` (0..1) of leg `leg` (0..5) in the 12 lines: 2 leg + edge. Throws IndexError.
inline int hexapodEdgeIndex(int leg, int edge) {
  if (leg < 0 || leg > 5) throwIndexError("hexapodEdgeIndex", "leg", leg, 6);
  if (edge < 0 || edge > 1) throwIndexError("hexapodEdgeIndex", "edge", edge, 2);
  return 2 * leg + edge;
}
constexpr int kHexapodEdges = 12;

enum class HexapodFeature { LegDirection, EdgeNormal };
constexpr std::string_view toString(HexapodFeature f) {
  return f == HexapodFeature::LegDirection ? "leg_direction" : "edge_normal";
}

/// What the law knows of the robot and camera (possibly miscalibrated). No platform geometry.
struct HexapodLawModel {
  std::array<Vector3d, 6> base_points;  ///< b_i, base frame (m)
  double leg_radius = 0.025;            ///< m
  CameraIntrinsics camera;
  Pose cMb = Pose::Identity();          ///< the base frame in the camera frame
  /// The base-side part of a hexapod model.
  static HexapodLawModel from(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb);
  std::string validate() const;
};

struct HexapodLawSettings {
  double lambda = 1.0;  ///< gain, 1/s
  HexapodFeature feature = HexapodFeature::LegDirection;
  std::array<bool, 6> legs{true, true, true, true, true, true};  ///< the legs whose error is used
  int edges_per_leg = 2;  ///< edge_normal: 1 (edge 1 of each observed leg) or 2
  InverseSettings inverse;
  /// Refuse a step (Singular) whose stacked matrix has sigma_min below this (1/s per m/s, the
  /// units of N with tau in SI); 0 disables.
  double min_sigma = 0.0;
  double min_edge_separation = 1e-6;  ///< |n1 x n2| below which a leg's direction is lost
  std::string validate() const;
  int legsUsed() const;
  /// Rows of N: 3 per observed leg (leg_direction) or 3 per used edge (edge_normal).
  int rows() const;
};

class HexapodLegIbvs {
 public:
  using MatrixN = Eigen::Matrix<double, Eigen::Dynamic, 6>;

  /// Validates the model and settings (throws InvalidArgument) and preallocates.
  HexapodLegIbvs(const HexapodLawModel& model, const HexapodLawSettings& settings);

  /// Desired edges (12 pixel lines with statuses, e.g. those of an image taken at the goal).
  /// Throws InvalidArgument when an edge of an observed leg is not Ok or not finite, or its leg's
  /// direction cannot be rebuilt.
  void setDesired(const Measurements& desired);

  /// One control step from 12 measured lines and the 6 reported leg lengths (m). Returns
  ///   Ok
  ///   InvalidInput  not 12 lines, or setDesired() never called (a programming error)
  ///   FeatureLost   an edge of any leg is not Ok (J needs every leg's direction)
  ///   NotFinite     a NaN or Inf in an edge, a leg length that is not a finite number > 0, or a
  ///                 non-finite N, e or result
  ///   Singular      a leg's two edges coincide, N of rank < 6 or too ill-conditioned
  ///                 (inverse.max_condition), or sigma_min < min_sigma (near a singularity of the
  ///                 hidden robot)
  /// and zero tau and q_dot whenever it is not Ok. Never allocates.
  StepStatus step(const Measurements& m, const LegVector& q_legs, Twist& tau, LegVector& q_dot);

  const HexapodLawModel& model() const { return model_; }
  const HexapodLawSettings& settings() const { return settings_; }
  const Eigen::VectorXd& error() const { return e_; }     ///< stacked e (3 per row block)
  const MatrixN& interactionMatrix() const { return N_; }  ///< stacked N
  /// The leg directions rebuilt at the last step (camera frame).
  const std::array<LegLine, 6>& lines() const { return lines_; }
  /// Smallest singular value and condition of N at the last step that got that far (NaN before).
  double sigmaMin() const { return sigma_min_; }
  double condition() const { return condition_; }
  const Matrix6d& inverseDifferential() const { return J_; }
  const InverseReport& inverseReport() const { return solver_.report(); }
  StepStatus lastStatus() const { return status_; }  ///< of the last step() (see step())
  /// The leg (0..5) of row block k of e and N, and its edge (0..1; -1 for leg_direction).
  /// Throws IndexError for k outside 0 .. rows()/3 - 1.
  int blockLeg(int k) const { return block_leg_[static_cast<std::size_t>(checkedIndex("HexapodLegIbvs::blockLeg", "k", k, n_blocks_))]; }
  int blockEdge(int k) const { return block_edge_[static_cast<std::size_t>(checkedIndex("HexapodLegIbvs::blockEdge", "k", k, n_blocks_))]; }
  int blocks() const { return n_blocks_; }

 private:
  StepStatus stepImpl(const Measurements& m, const LegVector& q_legs, Twist& tau, LegVector& q_dot);
  StepStatus readLines(const Measurements& m);
  HexapodLawModel model_;
  HexapodLawSettings settings_;
  Matrix3d K_;
  std::array<Vector3d, 6> c_b_;
  std::array<Vector3d, kHexapodEdges> c_n_, c_star_;
  std::array<Vector3d, 6> u_star_;
  std::array<LegLine, 6> lines_;
  std::array<int, kHexapodEdges> block_leg_{}, block_edge_{};
  int n_blocks_ = 0;
  bool has_desired_ = false;
  MatrixN N_;
  Eigen::VectorXd e_;
  Matrix6d J_ = Matrix6d::Zero();
  LeastSquares<6> solver_;
  Twist x_ = Twist::Zero();
  double sigma_min_ = kNaN, condition_ = kNaN;
  StepStatus status_ = StepStatus::Ok;
};

/// The law behind the Controller interface: measurements (12 lines) and the robot's reported leg
/// lengths (RobotState::q, 6 values) in, leg velocities (JointVelocity, 6 values, m/s) out. With
/// max_leg_speed > 0 a q_dot above it is scaled by one factor (Scale) or refused (Stop:
/// JointSpeedLimit). Between frames the last q_dot is held. errorNorm() is |e|.
class HexapodController final : public Controller {
 public:
  /// Throws InvalidArgument on a bad model or settings, or a max_leg_speed < 0.
  HexapodController(const HexapodLawModel& model, const HexapodLawSettings& settings, double max_leg_speed = 0.0,
                    SpeedLimitAction speed_limit = SpeedLimitAction::Scale);
  void setDesired(const Measurements& desired) { law_.setDesired(desired); }

  std::string_view name() const override { return "hexapod_leg_ibvs"; }
  CommandKinds produces() const override { return {CommandKind::JointVelocity}; }
  int lineCount() const override { return kHexapodEdges; }
  void start(const ControlInput& in) override;
  /// At a frame, q_dot. Returns HexapodLegIbvs::step's statuses (Ok, InvalidInput, FeatureLost,
  /// NotFinite, Singular), NotFinite also when the robot reports no leg lengths (input.robot null
  /// or q not of size 6), and JointSpeedLimit (Stop). A zero q_dot whenever it is not Ok. Between
  /// frames: the last frame's q_dot and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const HexapodLegIbvs& law() const { return law_; }
  const Twist& twist() const { return tau_; }       ///< tau of the last frame (zero when refused)
  const LegVector& legVelocity() const { return q_dot_; }
  bool lawOk() const { return law_ok_; }
  /// True when the last frame's command was scaled down by the speed limit.
  bool speedLimited() const { return speed_limited_; }

 private:
  HexapodLegIbvs law_;
  double max_leg_speed_;
  SpeedLimitAction speed_limit_;
  Twist tau_ = Twist::Zero();
  LegVector q_dot_ = LegVector::Zero();
  LegVector q_ = LegVector::Zero();
  StepStatus held_ = StepStatus::Ok;
  bool law_ok_ = false, speed_limited_ = false;
  double error_norm_ = kNaN;
};

}  // namespace vservo

namespace vservo {

/// The joint-space baseline: servoes the reported leg lengths to desired ones, q_dot = -lambda
/// (q - q*), q* typically from a (possibly miscalibrated) model's inverse kinematics at the goal
/// pose. Reads no image (lineCount() = -1). With max_leg_speed > 0 the q_dot is scaled (Scale) or
/// refused (Stop). errorNorm() is |q - q*| (m).
class HexapodJointController final : public Controller {
 public:
  /// Throws InvalidArgument: lambda not > 0, a q* not finite and > 0, max_leg_speed < 0.
  HexapodJointController(const LegVector& q_desired, double lambda, double max_leg_speed = 0.0,
                         SpeedLimitAction speed_limit = SpeedLimitAction::Scale);
  std::string_view name() const override { return "hexapod_joint_space"; }
  CommandKinds produces() const override { return {CommandKind::JointVelocity}; }
  void start(const ControlInput& in) override;
  /// At a frame (the loop's rate of feedback), q_dot. Returns Ok, NotFinite (no 6 leg lengths
  /// reported, or a non-finite one), JointSpeedLimit (Stop); a zero q_dot when not Ok.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const LegVector& legVelocity() const { return q_dot_; }
  const LegVector& desired() const { return q_star_; }

 private:
  LegVector q_star_;
  double lambda_, max_leg_speed_;
  SpeedLimitAction speed_limit_;
  LegVector q_dot_ = LegVector::Zero();
  StepStatus held_ = StepStatus::Ok;
  double error_norm_ = kNaN;
};

}  // namespace vservo
