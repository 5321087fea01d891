#include "vservo/features/cylinder_edge.hpp"

#include <cmath>

#include "vservo/geometry/se3.hpp"

namespace vservo {

bool cylinderEdges(const Vector3d& B, const Vector3d& u, double R, Vector3d& n1, Vector3d& n2) {
  const Vector3d B0 = B - u * u.dot(B);
  const double d2 = B0.squaredNorm();
  if (!(d2 > R * R)) return false;
  const double c = std::sqrt(d2 - R * R);
  const Vector3d w = B0.cross(u);
  n1 = (-R * B0 - c * w) / d2;
  n2 = (-R * B0 + c * w) / d2;
  return true;
}

Vector3d pixelLine(const Matrix3d& K, const Vector3d& c_n) {
  const Vector3d p = K.transpose().triangularView<Eigen::Lower>().solve(c_n);  // K^-T n
  return p / p.norm();
}

Vector3d cameraNormal(const Matrix3d& K, const Vector3d& p_n) {
  const Vector3d c = K.transpose() * p_n;
  return c / c.norm();
}

Matrix3d pixelLineJacobian(const Matrix3d& K, const Vector3d& p_n) {
  const Matrix3d KinvT = K.inverse().transpose();
  return (K.transpose() * p_n).norm() * (Matrix3d::Identity() - p_n * p_n.transpose()) * KinvT;
}

void edgeVelocityMatrices(const Vector3d& n, const Vector3d& u, const Vector3d& B, Matrix3d& Q,
                          Matrix3d& Rm) {
  const Vector3d uxn = u.cross(n);
  const double den = B.dot(uxn);
  Q = -(uxn * n.transpose()) / den;
  Rm = -(n.cross(B) * n.transpose()) / den;
}

Vector3d rotateUnit(const Vector3d& n, const Vector3d& rotation_vector) {
  return expSO3(rotation_vector) * n;
}

void orientEdgePair(Vector3d& n1, Vector3d& n2, const Vector3d& inside, const Vector3d& along) {
  if (n1.dot(inside) > 0.0) n1 = -n1;
  if (n2.dot(inside) > 0.0) n2 = -n2;
  if (n1.cross(n2).dot(along) < 0.0) std::swap(n1, n2);
}

}  // namespace vservo
