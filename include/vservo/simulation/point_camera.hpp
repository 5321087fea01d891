// vservo/simulation/point_camera.hpp - a simulated camera that sees the points of a target
// directly (no image): the exact projection through the true intrinsics, optionally with Gaussian
// pixel noise, and the true depth of each point (a simulated RGB-D reading, for the laws that use
// measured depths).
//
// Frames: the target points are fixed in a world / base frame b (3 x n, metres); the camera pose
// bMc comes from the simulated robot (a callable: the free camera's bMc, the arm's fk(q) eMc).
// Pixel frame and normalised coordinates as geometry/camera.hpp.
//
// Per point and frame: behind the camera (Z <= 1e-6 m) BehindCamera with NaN pixels; else the
// pixel u = K (X/Z, Y/Z) plus noise ~ N(0, pixel_noise_px^2) per coordinate (u drawn before v, from
// the camera's own std::mt19937_64 seeded with `seed`), OutOfView when the noisy pixel leaves the
// image. The normalised coordinates the controller receives are the pixels through the
// controller's intrinsics `model` (the true ones unless a calibration error is simulated), or,
// with exact_normalised and neither noise nor a model error, the projection X/Z, Y/Z itself (an
// ideal sensor with an ideal model).
//
// Timing: a frame at every loop cycle (fps = 0) or at `fps` beside a robot at `rate_hz`
// (FrameClock of simulation/arm_sim.hpp: frame k at the first cycle whose time is >= k / fps);
// its capture time is the loop's clock.
#pragma once

#include <cstdint>
#include <functional>
#include <random>

#include "vservo/geometry/camera.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/vision/camera_source.hpp"

namespace vservo {

struct PointCameraSettings {
  CameraIntrinsics camera;  ///< the true camera (projection, image bounds)
  CameraIntrinsics model;   ///< the controller's intrinsics (normalisation); unset (fx = 0): the true ones
  double pixel_noise_px = 0.0;
  std::uint64_t seed = 0;
  bool exact_normalised = false;
  double fps = 0.0;      ///< 0: a frame at every cycle
  double rate_hz = 0.0;  ///< the loop's rate (needed with fps > 0)
  std::string validate() const;
};

class PointCamera final : public CameraSource {
 public:
  /// bP: the target points (3 x n, base frame). camera_pose: returns the camera's true bMc.
  /// Throws InvalidArgument on bad settings.
  PointCamera(const PointCameraSettings& settings, const Eigen::Matrix3Xd& bP, std::function<Pose()> camera_pose);

  std::string_view name() const override { return "point_camera"; }
  /// Returns New when a frame is due (the features in frame.features, statuses as in the header
  /// comment), None between frames; never Failed or Ended.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;

  /// Observes now, outside the frame clock (an extra frame at `time_s`; index -1). Draws noise
  /// like any frame.
  void capture(double time_s, Frame& frame);
  /// The exact projection at a camera pose (no noise). Per point: Ok inside the image, OutOfView
  /// outside it, BehindCamera (NaN pixels) at Z <= 1e-6 m, NotFound (NaN pixels and depth) for a
  /// non-finite camera pose or point.
  void observeExact(const Pose& bMc, Measurements& m) const;
  const PointCameraSettings& settings() const { return s_; }
  int points() const { return static_cast<int>(bP_.cols()); }

 private:
  void observe(Measurements& m);
  PointCameraSettings s_;
  Eigen::Matrix3Xd bP_;
  std::function<Pose()> pose_;
  FrameClock clock_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  bool ideal_;
  long index_ = 0;
};

}  // namespace vservo
