#include "vservo/simulation/point_camera.hpp"

#include <cmath>
#include <limits>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
bool sameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.fx == b.fx && a.fy == b.fy && a.u0 == b.u0 && a.v0 == b.v0;
}
}  // namespace

std::string PointCameraSettings::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (model.fx != 0.0)
    if (std::string why = model.validate(); !why.empty()) return "model." + why;
  if (!(pixel_noise_px >= 0.0) || !std::isfinite(pixel_noise_px)) return "pixel_noise_px: must be a finite number >= 0";
  if (!(fps >= 0.0) || !std::isfinite(fps)) return "fps: must be a finite number >= 0";
  if (fps > 0.0 && !(rate_hz >= fps)) return "rate_hz: must be at least fps";
  return {};
}

PointCamera::PointCamera(const PointCameraSettings& settings, const Eigen::Matrix3Xd& bP,
                         std::function<Pose()> camera_pose)
    : s_(settings),
      bP_(bP),
      pose_(std::move(camera_pose)),
      clock_(settings.fps > 0.0 ? settings.rate_hz : 1.0, settings.fps > 0.0 ? settings.fps : 1.0),
      rng_(settings.seed) {
  if (const std::string why = s_.validate(); !why.empty()) throw InvalidArgument("PointCamera: " + why);
  if (bP_.cols() < 1 || !bP_.allFinite()) throw InvalidArgument("PointCamera: the target needs finite points");
  if (!pose_) throw InvalidArgument("PointCamera: no camera pose");
  if (s_.model.fx == 0.0) s_.model = s_.camera;
  ideal_ = s_.exact_normalised && s_.pixel_noise_px == 0.0 && sameIntrinsics(s_.model, s_.camera);
}

void PointCamera::observeExact(const Pose& bMc, Measurements& m) const {
  const Pose cMb = bMc.inverse();
  for (Eigen::Index i = 0; i < bP_.cols(); ++i) {
    const Projection p = project(s_.camera, cMb * Vector3d(bP_.col(i)));
    auto& st = m.point_status[static_cast<std::size_t>(i)];
    m.depth_m(i) = p.Z;
    if (p.visibility == Visibility::BehindCamera || p.visibility == Visibility::NotFinite) {
      st = p.visibility == Visibility::BehindCamera ? FeatureStatus::BehindCamera : FeatureStatus::NotFound;
      m.uv.col(i).setConstant(kNaN);
      m.xy.col(i).setConstant(kNaN);
      continue;
    }
    st = p.visibility == Visibility::InView ? FeatureStatus::Ok : FeatureStatus::OutOfView;
    m.uv.col(i) = p.uv;
    m.xy.col(i) = p.xy;
  }
}

void PointCamera::observe(Measurements& m) {
  observeExact(pose_(), m);
  if (ideal_) return;
  for (Eigen::Index i = 0; i < bP_.cols(); ++i) {
    if (s_.pixel_noise_px > 0.0) {
      const double du = noise_(rng_), dv = noise_(rng_);
      m.uv.col(i) += s_.pixel_noise_px * Vector2d(du, dv);
    }
    m.xy.col(i) = s_.model.normalizedFromImage(m.uv.col(i));
    auto& st = m.point_status[static_cast<std::size_t>(i)];
    if (st == FeatureStatus::Ok && !s_.camera.contains(m.uv.col(i))) st = FeatureStatus::OutOfView;  // a real camera loses it
  }
}

void PointCamera::capture(double time_s, Frame& frame) {
  if (frame.features.pointCount() != bP_.cols()) frame.features.resize(static_cast<int>(bP_.cols()), 0);
  frame.has_image = false;
  frame.has_features = true;
  frame.index = -1;
  frame.capture_time_s = time_s;
  observe(frame.features);
  frame.features.frame = -1;
  frame.features.time_s = time_s;
}

FrameStatus PointCamera::grab(const FrameRequest& request, Frame& frame) {
  if (s_.fps > 0.0 && !clock_.due(request.cycle)) return FrameStatus::None;
  capture(request.time_s, frame);
  frame.index = index_++;
  frame.features.frame = frame.index;
  return FrameStatus::New;
}

}  // namespace vservo
