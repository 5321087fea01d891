// vservo/simulation/i4r_vision.hpp - the I4R measured through rendered images: render the
// rods, track their edges, hand the lines to the leg-edge controller.
//
// Frames: as i4r_sim.hpp. The trackers are initialised by OpenCV's LSD detector near a coarse
// prediction made with the CONTROLLER's model (kinematic parameters, intrinsics, camera pose) at
// a pose the operator knows (the start pose after homing, the goal pose for the desired image);
// afterwards each edge is tracked from frame to frame, and re-detected near its last position
// after a loss. An edge that cannot be found is reported missing (never replaced by a guess).
#pragma once

#include <array>

#include <opencv2/core.hpp>

#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

struct I4rTask;

/// Silhouettes of the eight rods of `robot` at (q, pose) seen with (camera, cMb).
std::vector<RodSilhouette> rodSilhouettes(const I4rModel& robot, const CameraIntrinsics& camera,
                                          const Pose& cMb, const JointVector4& q, const I4rPose& pose);

class I4rImageMeasurer {
 public:
  I4rImageMeasurer(const I4rTask& task, const LegEdgeModel& model);

  /// Renders the true robot at (q, pose) and tracks the edges into `m`. `coarse_pose` (when
  /// given) re-initialises every edge from the model's prediction at that pose (first frame).
  void measure(const JointVector4& q, const I4rPose& pose, LegEdgeMeasurement& m,
               const I4rPose* coarse_pose = nullptr);

  const cv::Mat& image() const { return image_; }
  cv::Mat overlay() const;  ///< colour image with the tracked edges drawn
  int lostEdges() const { return lost_; }
  int reinitialisations() const { return reinit_; }
  /// Angle (rad) between the measured and the true camera-frame normal of edge `idx` at the last
  /// measurement (NaN when missing), and its 1-sigma uncertainty from the fit.
  double normalError(int idx) const { return normal_error_[idx]; }

 private:
  const I4rTask& task_;
  LegEdgeModel model_;
  SceneRenderer renderer_;
  MovingEdgeSettings settings_;
  std::array<TrackedEdge, 16> edges_;
  std::array<bool, 16> tracking_{};
  std::array<double, 16> normal_error_{};
  cv::Mat image_;
  int lost_ = 0;
  int reinit_ = 0;
};

}  // namespace vservo
