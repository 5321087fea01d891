// vservo/simulation/hexapod_images.hpp - rendered grey images of the hexapod seen by the camera
// fixed to its base (RenderedHexapodCamera), for the image trackers
// (vision/hexapod_edge_extractor.hpp).
//
// Frames: base frame b, platform frame p (robots/hexapod.hpp), camera frame c (cMb: the TRUE
// camera pose), pixel frame p. Units: metres, radians, pixels. The scene: the six legs as shaded
// cylinders (vision/render.hpp, area-exact silhouettes, blur, noise) and the platform as a flat
// plate, the convex hexagon of its joints (grey level platform_level); every shape drawn far to
// near, so a leg in front of the plate hides it. The base (below the camera for the shipped
// placement) is not drawn. A frame every `cycles_per_frame` loop cycles, its image grey (1
// channel) at the camera's resolution.
#pragma once

#include <array>
#include <vector>

#include "vservo/simulation/hexapod_robot.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

/// The scene of `robot` at bMp seen with (camera, cMb): the legs' silhouettes and the plate.
struct HexapodScene {
  std::vector<RodSilhouette> legs;
  std::vector<FlatPolygon> plate;  ///< empty when a platform joint is behind the camera
};
HexapodScene hexapodScene(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb, const Pose& bMp,
                          double platform_level = 150.0);

class RenderedHexapodCamera final : public CameraSource {
 public:
  /// Throws InvalidArgument on bad settings, or a render size that is not the camera's.
  RenderedHexapodCamera(const HexapodCameraSettings& settings, const RenderSettings& render,
                        const KinematicHexapod& robot);
  std::string_view name() const override { return "rendered_hexapod"; }
  /// Returns New every cycles_per_frame cycles (the rendered image in frame.image), None in between.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  /// Renders the robot at bMp into `frame` (index -1, outside the clock: e.g. the goal image).
  void renderAt(const Pose& bMp, double time_s, Frame& frame);
  /// The legs' true images at the last frame.
  const std::array<RodImage, 6>& legImages() const { return imgs_; }

 private:
  HexapodCameraSettings s_;
  const KinematicHexapod& robot_;
  SceneRenderer renderer_;
  std::array<RodImage, 6> imgs_;
};

}  // namespace vservo
