// vservo/simulation/rod_cameras.hpp - simulated cameras fixed to the I4R's base, looking at its
// forearm rods: the closed-form rod edges with the paper's noise model (RodEdgeCamera), or
// rendered grey images of the rods (RenderedRodCamera) for the image trackers.
//
// Frames: base frame b (robots/i4r.hpp), camera frame c (cMb: the base in the camera frame, the
// TRUE camera pose), pixel frame p. Units: metres, radians, pixels. Both read the true state of a
// simulated KinematicI4r (simulation/i4r_robot.hpp) and take a frame every `cycles_per_frame` loop
// cycles (frame k at cycle k * cycles_per_frame, capture time k * cycles_per_frame * dt).
//
// RodEdgeCamera: for every rod, its two edges from the true geometry (robots/i4r_rod_image.hpp); an
// edge is NotFound when the camera is inside the rod, OutOfView when less than min_visible_px of
// the rod lies in the image (or none of it is in front of the camera). The edges of the rods the
// controller uses (the first `rods_with_noise` of each leg) are perturbed by the paper's noise:
// each camera-frame normal turned about a uniformly random axis by an angle uniform in
// [0, noise_max_rad] (std::mt19937_64 seeded by `seed`); then the pixel lines through the true
// intrinsics.
// RenderedRodCamera: the silhouettes of the eight rods rendered by vision/render.hpp (area-exact,
// blur, noise); the frame's image is grey (1 channel) at the camera's resolution.
#pragma once

#include <array>
#include <optional>
#include <random>

#include "vservo/features/cylinder_edge.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/i4r_robot.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

/// Silhouettes of the eight rods of `robot` at (q, pose) seen with (camera, cMb).
std::vector<RodSilhouette> rodSilhouettes(const I4rModel& robot, const CameraIntrinsics& camera,
                                          const Pose& cMb, const JointVector4& q, const I4rPose& pose);

struct RodCameraSettings {
  CameraIntrinsics camera;  ///< the true camera
  Pose cMb = Pose::Identity();  ///< the true camera pose
  long cycles_per_frame = 10;
  double min_visible_px = 20.0;  ///< RodEdgeCamera
  double noise_max_rad = 0.0;    ///< RodEdgeCamera
  int rods_with_noise = 2;       ///< RodEdgeCamera: rods 1..this of each leg get the noise
  unsigned long seed = 0;        ///< RodEdgeCamera
  std::string validate() const;
};

class RodEdgeCamera final : public CameraSource {
 public:
  /// Throws InvalidArgument on bad settings.
  RodEdgeCamera(const RodCameraSettings& settings, const KinematicI4r& robot);
  std::string_view name() const override { return "rod_edges"; }
  /// Returns New every cycles_per_frame cycles (the 16 edges in frame.features, as observe()),
  /// None in between; never Failed or Ended.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  /// The edges of the robot at (q, pose) with the given noise (e.g. 0 for the desired edges at
  /// the goal), into m (16 lines). Per edge: Ok, OutOfView (less than min_visible_px of the rod
  /// in the image) or NotFound (the camera inside the rod).
  void observe(const JointVector4& q, const I4rPose& pose, double noise_max_rad, Measurements& m);
  /// The rods' images at the last frame (index 2 leg + rod).
  const std::array<RodImage, 8>& rodImages() const { return imgs_; }

 private:
  RodCameraSettings s_;
  const KinematicI4r& robot_;
  std::mt19937_64 rng_;
  std::array<RodImage, 8> imgs_;
  long index_ = 0;
};

class RenderedRodCamera final : public CameraSource {
 public:
  /// Throws InvalidArgument on bad settings, or a render.width x height that is not the camera's
  /// (settings.camera; render.atResolutionOf(settings.camera) gives it).
  RenderedRodCamera(const RodCameraSettings& settings, const RenderSettings& render, const KinematicI4r& robot);
  std::string_view name() const override { return "rendered_rods"; }
  /// Returns New every cycles_per_frame cycles (the rendered image in frame.image), None in
  /// between; never Failed or Ended.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  /// Renders the robot at (q, pose) into `frame` (index -1, outside the clock: e.g. the goal image).
  void renderAt(const JointVector4& q, const I4rPose& pose, double time_s, Frame& frame);
  /// The rods' true images at the last frame (index 2 leg + rod).
  const std::array<RodImage, 8>& rodImages() const { return imgs_; }

 private:
  RodCameraSettings s_;
  const KinematicI4r& robot_;
  SceneRenderer renderer_;
  std::array<RodImage, 8> imgs_;
  long index_ = 0;
};

}  // namespace vservo
