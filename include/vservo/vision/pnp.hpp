// vservo/vision/pnp.hpp - pose of a known planar or 3D target from its image points.
//
// oP: target points in the object frame o (metres, 3 x n, n >= 4). uv: their pixel coordinates
// (2 x n, same order). Returns cMo, the object pose in the camera frame.
#pragma once

#include <optional>

#include "vservo/core/types.hpp"
#include "vservo/geometry/camera.hpp"

namespace vservo {

struct PnpResult {
  Pose cMo = Pose::Identity();
  double rms_reprojection_px = 0.0;  ///< RMS reprojection error of the solution, pixels
};

/// Solves the perspective-n-point problem (OpenCV: IPPE for coplanar targets, SQPnP otherwise,
/// then Levenberg-Marquardt refinement). Returns nullopt when no solution puts every point in
/// front of the camera. Throws InvalidArgument naming the argument for a camera that does not
/// validate, fewer than 4 points, a pixel count that differs from the point count, or a NaN.
std::optional<PnpResult> solvePnp(const CameraIntrinsics& cam, const Eigen::Matrix3Xd& oP,
                                  const Eigen::Matrix2Xd& uv);

}  // namespace vservo
