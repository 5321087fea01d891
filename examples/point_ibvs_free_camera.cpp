// Classic point IBVS of a free-flying camera, the loop written out (docs/tutorial.md, step 2).
//
// Frames: o the object (the world here), c the camera. cMo is the object in the camera frame, the
// camera's pose in the world is oMc = cMo^-1. Twists cV = (v, w) in the camera frame, m/s and
// rad/s; points in metres; image points in normalised coordinates x = X/Z, y = Y/Z.
#include <cstdio>

#include <vservo/control/ibvs.hpp>
#include <vservo/geometry/camera.hpp>
#include <vservo/geometry/se3.hpp>

using namespace vservo;

int main() {
  const CameraIntrinsics camera{800, 800, 320, 240, 640, 480};  // fx, fy, u0, v0 (px), width, height
  Eigen::Matrix3Xd oP(3, 4);                                     // a 20 cm square, object frame
  oP << -0.1, 0.1, 0.1, -0.1,
        -0.1, -0.1, 0.1, 0.1,
         0.0, 0.0, 0.0, 0.0;
  const Pose cdMo = poseFromTranslationRotationVector({0, 0, 0.6}, {0, 0, 0});           // desired
  Pose oMc = poseFromTranslationRotationVector({0.05, -0.03, 0.85}, {0.1, -0.15, 0.4}).inverse();

  // The desired features s* and their depths Z*.
  Eigen::Matrix2Xd s_star(2, 4), s(2, 4);
  Eigen::VectorXd Z_star(4), Z(4);
  for (int i = 0; i < 4; ++i) {
    const Projection p = project(camera, cdMo * Vector3d(oP.col(i)));
    s_star.col(i) = p.xy;
    Z_star(i) = p.Z;
  }
  PointIbvsSettings settings;
  settings.lambda = 1.0;                     // 1/s: |e| decays as exp(-t)
  PointIbvs ibvs(settings, 4);               // preallocates for 4 points: step() allocates nothing
  ibvs.setDesired(s_star, Z_star);

  const double dt = 0.01;                    // s
  for (int k = 0; k < 2000; ++k) {
    // 1 measure: project the points into the current camera (a real camera would give pixels;
    //   camera.toNormalized(uv) turns them into s).
    const Pose cMo = oMc.inverse();
    for (int i = 0; i < 4; ++i) {
      const Projection p = project(camera, cMo * Vector3d(oP.col(i)));
      if (p.visibility != Visibility::InView) {
        std::printf("point %d left the image at step %d\n", i + 1, k);
        return 1;
      }
      s.col(i) = p.xy;
      Z(i) = p.Z;
    }
    // 2 the control law: cV = -lambda L^+ (s - s*).
    Twist cV;
    if (ibvs.step(s, Z, cV) != StepStatus::Ok) return 1;  // cV is zero then
    if (ibvs.error().norm() < 1e-6) {
      std::printf("converged after %d steps (%.2f s): |e| = %.2e\n", k, k * dt, ibvs.error().norm());
      return 0;
    }
    // 3 move the camera: exact integration of the twist held over dt.
    oMc = integrateBodyTwist(oMc, cV, dt);
  }
  std::printf("did not converge\n");
  return 1;
}
