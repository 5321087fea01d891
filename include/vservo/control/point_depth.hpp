// vservo/control/point_depth.hpp - the depths Z_i a point-feature law uses (their interaction
// matrices need them; a camera measures none).
//
//   Measured     Measurements::depth_m: a sensor's depth (an RGB-D camera, or the simulated true
//                depth of the scenario kinds' `depth: true`)
//   Desired      Z*_i, the depths at the desired pose (given with the desired features)
//   Constant     one depth for every point (m)
//   BasePoints   the target's points known in the robot base frame b (bP, 3 x n, metres: from a
//                depth estimate or a model of the scene), moved into the current camera frame with
//                the robot's camera pose bMc (RobotState, from its forward kinematics):
//                Z_i = (bMc^-1 bP_i)_z
// A user can supply any other rule by implementing PointDepth. Depths are metres; the frame is the
// current camera frame c.
#pragma once

#include <string>
#include <string_view>

#include "vservo/control/controller.hpp"

namespace vservo {

enum class DepthSource { Measured, Desired, Constant, BasePoints };

constexpr std::string_view toString(DepthSource s) {
  switch (s) {
    case DepthSource::Measured: return "measured";
    case DepthSource::Desired: return "desired";
    case DepthSource::Constant: return "constant";
    case DepthSource::BasePoints: return "base_points";
  }
  return "measured";
}

class PointDepth {
 public:
  virtual ~PointDepth() = default;
  /// Writes the n depths (m) at this frame. Returns false when they cannot be had (the law then
  /// reports NotFinite); never allocates or throws.
  virtual bool depths(const ControlInput& in, const Measurements& m, Eigen::VectorXd& Z) = 0;
};

struct PointDepthSettings {
  DepthSource source = DepthSource::Measured;
  double constant_m = 1.0;  ///< Constant (> 0)
  Eigen::Matrix3Xd bP;      ///< BasePoints: 3 x n, base frame, metres
  /// Empty when valid, otherwise "field: reason"; n is the number of points.
  std::string validate(Eigen::Index n) const;
};

/// The four rules above.
class StandardPointDepth final : public PointDepth {
 public:
  /// Throws InvalidArgument on bad settings.
  StandardPointDepth(const PointDepthSettings& settings, Eigen::Index n);
  /// The desired depths Z* (used by Desired).
  void setDesired(const Eigen::VectorXd& Z_star) { Z_star_ = Z_star; }
  bool depths(const ControlInput& in, const Measurements& m, Eigen::VectorXd& Z) override;
  const PointDepthSettings& settings() const { return s_; }

 private:
  PointDepthSettings s_;
  Eigen::VectorXd Z_star_;
};

}  // namespace vservo
