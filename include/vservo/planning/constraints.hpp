// vservo/planning/constraints.hpp - constraints a planned camera trajectory must satisfy at
// every sample, supplied by the robot (joint limits through inverse kinematics, workspace).
//
// Frames: base frame b of the robot, camera frame c. A planned trajectory is a sequence of camera
// poses bMc(t_k); the planner evaluates each constraint at every sample and keeps
//   lower <= g(bMc(t_k)) <= upper   for every k.
// Units: whatever the constraint states (radians for joint angles, metres / radians for the
// workspace's polar coordinates).
#pragma once

#include <string>

#include "vservo/core/types.hpp"

namespace vservo {

class TrajectoryConstraint {
 public:
  virtual ~TrajectoryConstraint() = default;

  /// Number of constraint values per sample.
  virtual int size() const = 0;

  /// Human-readable name of value i (e.g. "q3", "workspace_radius"), for reports.
  virtual std::string name(int i) const = 0;

  /// Bounds of the values (same for every sample).
  virtual void bounds(Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const = 0;

  /// Resets any state carried along a trajectory (e.g. the IK branch followed) before the first
  /// sample of a new candidate trajectory.
  virtual void reset() {}

  /// Values at the camera pose bMc (samples are visited in time order after reset()). Returns
  /// false when the pose cannot be evaluated (e.g. out of reach): the planner then treats the
  /// sample as violating every bound. Must not throw and must not allocate.
  virtual bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) = 0;

  /// Optional: the derivative of the values at the pose of the last successful evaluate() with
  /// respect to a body twist of the camera there, dg = D xi with xi = (v, w) expressed in that
  /// camera frame (size() x 6). Returns false when not provided or not defined at that pose
  /// (e.g. a kinematic singularity); the planner then uses finite differences. Must not throw
  /// and must not allocate.
  virtual bool derivative(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 6>> D) {
    (void)D;
    return false;
  }
};

}  // namespace vservo
