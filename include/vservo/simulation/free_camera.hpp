// vservo/simulation/free_camera.hpp - a velocity-controlled, free-flying camera.
//
// State: wMc, the camera pose in the world frame w. Command: cV, the camera twist in its own
// frame (m/s, rad/s), held constant over each step of dt seconds and integrated exactly
// (wMc <- wMc exp(cV dt)).
#pragma once

#include "vservo/core/types.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo {

class FreeFlyingCamera {
 public:
  explicit FreeFlyingCamera(const Pose& wMc) : wMc_(wMc) {}
  const Pose& wMc() const { return wMc_; }
  void step(const Twist& cV, double dt) { wMc_ = integrateBodyTwist(wMc_, cV, dt); }

 private:
  Pose wMc_;
};

}  // namespace vservo
