#include "vservo/features/cylinder_edge.hpp"

#include <cmath>
#include <random>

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
  // K^-T n by forward substitution on the lower-triangular K^T = [fx 0 0; s fy 0; u0 v0 1],
  // written out (the simulated cameras call this for every edge of every image).
  const double p0 = c_n(0) / K(0, 0);
  const double p1 = (c_n(1) - K(0, 1) * p0) / K(1, 1);
  const double p2 = (c_n(2) - (K(0, 2) * p0 + K(1, 2) * p1)) / K(2, 2);
  const double norm = std::sqrt(p0 * p0 + p1 * p1 + p2 * p2);
  return Vector3d(p0 / norm, p1 / norm, p2 / norm);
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
  // expSO3(phi) n = n + a (phi x n) + b phi x (phi x n) (Rodrigues, the coefficients of
  // geometry/se3's expSO3) without forming the matrix.
  const Vector3d& phi = rotation_vector;
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a, b;
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Vector3d w = phi.cross(n);
  return n + a * w + b * phi.cross(w);
}

void orientEdgePair(Vector3d& n1, Vector3d& n2, const Vector3d& inside, const Vector3d& along) {
  if (n1.dot(inside) > 0.0) n1 = -n1;
  if (n2.dot(inside) > 0.0) n2 = -n2;
  if (n1.cross(n2).dot(along) < 0.0) std::swap(n1, n2);
}

Vector3d perturbEdgeNormal(const Vector3d& n, double max_rad, std::mt19937_64& rng) {
  if (max_rad <= 0.0) return n;
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, max_rad);
  Vector3d axis(g(rng), g(rng), g(rng));
  const double an = axis.norm();
  axis = an > 0.0 ? Vector3d(axis / an) : Vector3d::UnitX();
  return rotateUnit(n, axis * angle(rng));
}

}  // namespace vservo
