#include "vservo/simulation/hexapod_images.hpp"

#include <algorithm>
#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo {

HexapodScene hexapodScene(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb, const Pose& bMp,
                          double platform_level) {
  HexapodScene scene;
  constexpr double z_near = 1e-3;
  const std::array<RodImage, 6> imgs = hexapodLegImages(robot, camera, cMb, bMp);
  for (std::size_t i = 0; i < 6; ++i) {
    const RodImage& img = imgs[i];
    if (!img.exists) continue;
    Vector3d A = cMb * robot.base_points[i], B = cMb * (bMp * robot.platform_points[i]);
    if (A.z() < z_near && B.z() < z_near) continue;
    if (A.z() < z_near) A = A + (B - A) * ((z_near - A.z()) / (B.z() - A.z()));
    if (B.z() < z_near) B = B + (A - B) * ((z_near - B.z()) / (A.z() - B.z()));
    RodSilhouette s;
    s.line[0] = img.p[0];
    s.line[1] = img.p[1];
    s.a_px = camera.toPixel(A.head<2>() / A.z());
    s.b_px = camera.toPixel(B.head<2>() / B.z());
    s.depth = 0.5 * (A.z() + B.z());
    scene.legs.push_back(s);
  }
  FlatPolygon plate;
  plate.level = platform_level;
  double depth = 0.0;
  std::vector<Vector2d> px;
  for (const Vector3d& p : robot.platform_points) {
    const Vector3d c = cMb * (bMp * p);
    if (!(c.z() > z_near)) return scene;
    px.push_back(camera.toPixel(c.head<2>() / c.z()));
    depth += c.z() / 6.0;
  }
  // The hexagon's vertices in angular order about their centroid (the projection of a convex
  // planar polygon seen from one side is convex).
  Vector2d centre = Vector2d::Zero();
  for (const Vector2d& v : px) centre += v / 6.0;
  std::sort(px.begin(), px.end(), [&](const Vector2d& a, const Vector2d& b) {
    return std::atan2(a.y() - centre.y(), a.x() - centre.x()) < std::atan2(b.y() - centre.y(), b.x() - centre.x());
  });
  plate.vertices = px;
  plate.depth = depth;
  scene.plate.push_back(plate);
  return scene;
}

namespace {
RenderSettings hexapodRenderSettings(const RenderSettings& r, const CameraIntrinsics& c) {
  if (r.width != c.width || r.height != c.height)
    throw InvalidArgument("RenderedHexapodCamera: render.width x height (" + std::to_string(r.width) + " x " +
                          std::to_string(r.height) + ") differs from the camera's " + std::to_string(c.width) + " x " +
                          std::to_string(c.height) + " (RenderSettings::atResolutionOf(camera))");
  return r;
}
}  // namespace

RenderedHexapodCamera::RenderedHexapodCamera(const HexapodCameraSettings& settings, const RenderSettings& render,
                                             const KinematicHexapod& robot)
    : s_(settings), robot_(robot), renderer_(hexapodRenderSettings(render, settings.camera), settings.camera) {
  if (const std::string why = s_.validate(); !why.empty()) throw InvalidArgument("RenderedHexapodCamera: " + why);
}

void RenderedHexapodCamera::renderAt(const Pose& bMp, double time_s, Frame& frame) {
  const HexapodScene scene = hexapodScene(robot_.model(), s_.camera, s_.cMb, bMp);
  fromMat(renderer_.renderScene(scene.plate, scene.legs), frame.image);
  frame.has_image = true;
  frame.has_features = false;
  frame.index = -1;
  frame.capture_time_s = time_s;
  imgs_ = hexapodLegImages(robot_.model(), s_.camera, s_.cMb, bMp);
}

FrameStatus RenderedHexapodCamera::grab(const FrameRequest& request, Frame& frame) {
  if (request.cycle % s_.cycles_per_frame != 0) return FrameStatus::None;
  const long index = request.cycle / s_.cycles_per_frame;
  renderAt(robot_.bMp(), static_cast<double>(index) * (static_cast<double>(s_.cycles_per_frame) * robot_.dt()), frame);
  frame.index = index;
  return FrameStatus::New;
}

}  // namespace vservo
