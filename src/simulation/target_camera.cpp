#include "vservo/simulation/target_camera.hpp"

#include "vservo/core/error.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo {

namespace {
// The renderer's resolution must be the camera model's: a RenderSettings of another size is a
// mistake of the caller, refused rather than ignored.
RenderSettings targetRenderSettings(const RenderSettings& r, const CameraIntrinsics& c, const char* who) {
  if (r.width != c.width || r.height != c.height)
    throw InvalidArgument(std::string(who) + ": render.width x height (" + std::to_string(r.width) + " x " +
                          std::to_string(r.height) + ") differs from the camera's " + std::to_string(c.width) +
                          " x " + std::to_string(c.height) + " (RenderSettings::atResolutionOf(camera))");
  return r;
}
}  // namespace

RenderedTargetCamera::RenderedTargetCamera(const CameraIntrinsics& camera, const PlanarSquareTarget& target,
                                           const RenderSettings& render, double fps, double rate_hz,
                                           std::function<Pose()> camera_pose)
    : camera_(camera),
      target_(target),
      bP_(target.pointsInBase()),
      renderer_(targetRenderSettings(render, camera, "RenderedTargetCamera"), camera),
      clock_(rate_hz, fps),
      pose_(std::move(camera_pose)) {
  if (const std::string why = camera.validate(); !why.empty()) throw InvalidArgument("RenderedTargetCamera: camera." + why);
  if (const std::string why = target.validate(); !why.empty()) throw InvalidArgument("RenderedTargetCamera: target." + why);
  if (!(fps > 0.0) || !(rate_hz >= fps)) throw InvalidArgument("RenderedTargetCamera: need 0 < fps <= rate_hz");
  if (!pose_) throw InvalidArgument("RenderedTargetCamera: no camera pose");
}

void RenderedTargetCamera::renderAt(const Pose& bMc, double time_s, Frame& frame) {
  const Pose cMo = bMc.inverse() * target_.bMo;
  fromMat(renderer_.renderPolygons(cornerTargetPolygons(camera_, cMo, target_.side_m)), frame.image);
  frame.has_image = true;
  frame.has_features = false;
  frame.index = -1;
  frame.capture_time_s = time_s;
  if (frame.features.pointCount() != 4) frame.features.resize(4, 0);
  const PointObservation truth = observePoints(camera_, bMc, bP_);
  frame.features.depth_m = truth.Z;
}

FrameStatus RenderedTargetCamera::grab(const FrameRequest& request, Frame& frame) {
  if (!clock_.due(request.cycle)) return FrameStatus::None;
  renderAt(pose_(), request.time_s, frame);
  frame.index = index_++;
  return FrameStatus::New;
}

}  // namespace vservo
