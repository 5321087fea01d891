#include "vservo/simulation/rod_cameras.hpp"

#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo {

std::vector<RodSilhouette> rodSilhouettes(const I4rModel& robot, const CameraIntrinsics& camera,
                                          const Pose& cMb, const JointVector4& q, const I4rPose& pose) {
  std::vector<RodSilhouette> out;
  out.reserve(8);
  constexpr double z_near = 1e-3;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      const RodImage img = imageRod(robot, camera, cMb, i, j, q(i), pose);
      if (!img.exists) continue;
      const Rod r = rod(robot, i, j, q(i), pose);
      Vector3d A = cMb * r.A, B = cMb * r.B;
      if (A.z() < z_near && B.z() < z_near) continue;
      if (A.z() < z_near) A = A + (B - A) * ((z_near - A.z()) / (B.z() - A.z()));
      if (B.z() < z_near) B = B + (A - B) * ((z_near - B.z()) / (A.z() - B.z()));
      RodSilhouette s;
      s.line[0] = img.p[0];
      s.line[1] = img.p[1];
      s.a_px = camera.toPixel(A.head<2>() / A.z());
      s.b_px = camera.toPixel(B.head<2>() / B.z());
      s.depth = 0.5 * (A.z() + B.z());
      out.push_back(s);
    }
  return out;
}

std::string RodCameraSettings::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!cMb.matrix().allFinite()) return "camera_pose: must be finite";
  if (cycles_per_frame < 1) return "cycles_per_frame: must be >= 1";
  if (!(min_visible_px >= 0.0)) return "min_visible_px: must be >= 0";
  if (!(noise_max_rad >= 0.0) || !std::isfinite(noise_max_rad)) return "edge_noise: must be a finite number >= 0";
  if (rods_with_noise < 0 || rods_with_noise > 2) return "rods_with_noise: must be 0, 1 or 2";
  return {};
}

// ------------------------------------------------------------------ RodEdgeCamera

RodEdgeCamera::RodEdgeCamera(const RodCameraSettings& settings, const KinematicI4r& robot)
    : s_(settings), robot_(robot), rng_(settings.seed) {
  if (const std::string why = s_.validate(); !why.empty()) throw InvalidArgument("RodEdgeCamera: " + why);
}

void RodEdgeCamera::observe(const JointVector4& q, const I4rPose& pose, double noise, Measurements& m) {
  const Matrix3d K = s_.camera.K();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      RodImage& img = imgs_[2 * i + j];
      img = imageRod(robot_.model(), s_.camera, s_.cMb, i, j, q(i), pose);
      for (int e = 0; e < 2; ++e) {
        const int idx = (i * 2 + j) * 2 + e;
        m.line_status[static_cast<std::size_t>(idx)] = !img.exists                          ? FeatureStatus::NotFound
                                                       : img.visible_px >= s_.min_visible_px ? FeatureStatus::Ok
                                                                                             : FeatureStatus::OutOfView;
        if (!img.exists) continue;
        const Vector3d n = j < s_.rods_with_noise ? perturbEdgeNormal(img.n[e], noise, rng_) : img.n[e];
        m.lines.col(idx) = pixelLine(K, n);
      }
    }
}

FrameStatus RodEdgeCamera::grab(const FrameRequest& request, Frame& frame) {
  if (request.cycle % s_.cycles_per_frame != 0) return FrameStatus::None;
  if (frame.features.lineCount() != 16) frame.features.resize(0, 16);
  frame.has_image = false;
  frame.has_features = true;
  frame.index = request.cycle / s_.cycles_per_frame;
  frame.capture_time_s = static_cast<double>(frame.index) * (static_cast<double>(s_.cycles_per_frame) * robot_.dt());
  observe(robot_.q(), robot_.pose(), s_.noise_max_rad, frame.features);
  frame.features.frame = frame.index;
  frame.features.time_s = frame.capture_time_s;
  ++index_;
  return FrameStatus::New;
}

// ------------------------------------------------------------------ RenderedRodCamera

namespace {
// The renderer's resolution must be the camera model's: a RenderSettings of another size is a
// mistake of the caller, refused rather than ignored.
RenderSettings rodRenderSettings(const RenderSettings& r, const CameraIntrinsics& c, const char* who) {
  if (r.width != c.width || r.height != c.height)
    throw InvalidArgument(std::string(who) + ": render.width x height (" + std::to_string(r.width) + " x " +
                          std::to_string(r.height) + ") differs from the camera's " + std::to_string(c.width) +
                          " x " + std::to_string(c.height) + " (RenderSettings::atResolutionOf(camera))");
  return r;
}
}  // namespace

RenderedRodCamera::RenderedRodCamera(const RodCameraSettings& settings, const RenderSettings& render,
                                     const KinematicI4r& robot)
    : s_(settings), robot_(robot), renderer_(rodRenderSettings(render, settings.camera, "RenderedRodCamera"), settings.camera) {
  if (const std::string why = s_.validate(); !why.empty()) throw InvalidArgument("RenderedRodCamera: " + why);
}

void RenderedRodCamera::renderAt(const JointVector4& q, const I4rPose& pose, double time_s, Frame& frame) {
  const cv::Mat img = renderer_.renderRods(rodSilhouettes(robot_.model(), s_.camera, s_.cMb, q, pose));
  fromMat(img, frame.image);
  frame.has_image = true;
  frame.has_features = false;
  frame.index = -1;
  frame.capture_time_s = time_s;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) imgs_[2 * i + j] = imageRod(robot_.model(), s_.camera, s_.cMb, i, j, q(i), pose);
}

FrameStatus RenderedRodCamera::grab(const FrameRequest& request, Frame& frame) {
  if (request.cycle % s_.cycles_per_frame != 0) return FrameStatus::None;
  const long index = request.cycle / s_.cycles_per_frame;
  renderAt(robot_.q(), robot_.pose(),
           static_cast<double>(index) * (static_cast<double>(s_.cycles_per_frame) * robot_.dt()), frame);
  frame.index = index;
  ++index_;
  return FrameStatus::New;
}

}  // namespace vservo
