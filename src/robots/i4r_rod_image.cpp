#include "vservo/robots/i4r_rod_image.hpp"

#include <algorithm>

#include "vservo/features/cylinder_edge.hpp"

namespace vservo {

namespace {
/// Liang-Barsky clip of the segment [a, b] to [0, w] x [0, h]; false when nothing is left.
bool clipToImage(Vector2d& a, Vector2d& b, double w, double h) {
  double t0 = 0.0, t1 = 1.0;
  const Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x(), w - a.x(), a.y(), h - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  const Vector2d a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}
}  // namespace

RodImage imageCylinder(const CameraIntrinsics& camera, const Vector3d& cA, const Vector3d& cB, double R) {
  RodImage img;
  if (!camera.validate().empty() || !cA.allFinite() || !cB.allFinite() || !((cB - cA).norm() > 0.0)) return img;
  Vector3d A = cA, B = cB;
  const Vector3d u = (B - A).normalized();
  img.exists = cylinderEdges(B, u, R, img.n[0], img.n[1]);
  if (!img.exists) return img;
  const Matrix3d K = camera.K();
  for (int k = 0; k < 2; ++k) img.p[k] = pixelLine(K, img.n[k]);
  // Visible part of the projected axis: clip in front of the camera, project, clip to the image.
  constexpr double z_near = 1e-3;
  if (A.z() < z_near && B.z() < z_near) return img;
  if (A.z() < z_near) A = A + (B - A) * ((z_near - A.z()) / (B.z() - A.z()));
  if (B.z() < z_near) B = B + (A - B) * ((z_near - B.z()) / (A.z() - B.z()));
  Vector2d a = camera.toPixel(A.head<2>() / A.z()), b = camera.toPixel(B.head<2>() / B.z());
  const double full = (b - a).norm();
  if (clipToImage(a, b, camera.width, camera.height)) {
    img.a_px = a;
    img.b_px = b;
    img.visible_px = (b - a).norm();
    img.visible_fraction = full > 0.0 ? img.visible_px / full : 0.0;
  }
  return img;
}

RodImage imageRod(const I4rModel& robot, const CameraIntrinsics& camera, const Pose& cMb, int leg,
                  int rodj, double q, const I4rPose& pose) {
  if (leg < 0 || leg > 3 || (rodj != 0 && rodj != 1)) return RodImage{};  // exists = false
  const Rod r = rod(robot, leg, rodj, q, pose);
  return imageCylinder(camera, cMb * r.A, cMb * r.B, robot.R);
}

}  // namespace vservo
