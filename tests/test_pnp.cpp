// PnP (vision/pnp.hpp): the pose of a planar target from its projected points.
#include <gtest/gtest.h>

#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/vision/pnp.hpp"

using namespace vservo;

TEST(Pnp, RecoversThePoseOfASquare) {
  CameraIntrinsics cam{800, 800, 320, 240, 640, 480};
  Eigen::Matrix3Xd oP(3, 4);
  oP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  Pose cMo = poseFromTranslationRotationVector({0.05, -0.02, 0.8}, {0.2, -0.3, 0.5});
  Eigen::Matrix2Xd uv(2, 4);
  for (int i = 0; i < 4; ++i) uv.col(i) = project(cam, cMo * Vector3d(oP.col(i))).uv;
  const auto res = solvePnp(cam, oP, uv);
  ASSERT_TRUE(res.has_value());
  EXPECT_LT((res->cMo.matrix() - cMo.matrix()).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT(res->rms_reprojection_px, 1e-6);
}
