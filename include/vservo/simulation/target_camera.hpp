// vservo/simulation/target_camera.hpp - rendered grey images of the planning target (a square
// with corner marks, vision/corner_tracker.hpp) seen by the arm's camera, for the corner tracker.
//
// Frames: base b; the target pose bMo is fixed, the camera pose bMc comes from the simulated robot
// (a callable). Pixel frame as geometry/camera.hpp. Each frame carries the image and, as a
// simulated RGB-D reading, the true depth of the four corners (Frame::features.depth_m). Timing
// as PointCamera (simulation/point_camera.hpp): FrameClock at `fps` beside a loop at `rate_hz`.
#pragma once

#include <functional>

#include "vservo/simulation/arm_sim.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

class RenderedTargetCamera final : public CameraSource {
 public:
  /// render: the image settings, at the camera's resolution (render.atResolutionOf(camera)).
  /// Throws InvalidArgument on bad settings, or a render.width x height that is not the camera's.
  RenderedTargetCamera(const CameraIntrinsics& camera, const PlanarSquareTarget& target, const RenderSettings& render,
                       double fps, double rate_hz, std::function<Pose()> camera_pose);
  std::string_view name() const override { return "rendered_target"; }
  /// Returns New when a frame is due (the image and the true depths), None between frames;
  /// never Failed or Ended.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  /// Renders at camera pose bMc now (index -1, outside the clock), with the same renderer (its
  /// noise sequence goes on).
  void renderAt(const Pose& bMc, double time_s, Frame& frame);

 private:
  CameraIntrinsics camera_;
  PlanarSquareTarget target_;
  Points3x4 bP_;
  SceneRenderer renderer_;
  FrameClock clock_;
  std::function<Pose()> pose_;
  long index_ = 0;
};

}  // namespace vservo
