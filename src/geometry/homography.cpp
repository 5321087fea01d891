#include "vservo/geometry/homography.hpp"

#include <cmath>
#include <string>

#include "vservo/core/error.hpp"

namespace vservo {

namespace {
// Hartley's normalisation: T maps the points to centroid 0 and mean distance sqrt(2).
bool normaliser(const Eigen::Matrix2Xd& p, Matrix3d& T) {
  const Vector2d c = p.rowwise().mean();
  double d = 0.0;
  for (Eigen::Index i = 0; i < p.cols(); ++i) d += (p.col(i) - c).norm();
  d /= static_cast<double>(p.cols());
  if (!(d > 0.0)) return false;
  const double s = std::sqrt(2.0) / d;
  T << s, 0.0, -s * c.x(), 0.0, s, -s * c.y(), 0.0, 0.0, 1.0;
  return true;
}
}  // namespace

HomographyEstimator::HomographyEstimator(Eigen::Index n) : n_(n) {
  if (n < 4) throw InvalidArgument("HomographyEstimator: needs at least 4 points, not " + std::to_string(n));
  AtA_.setZero();
}

bool HomographyEstimator::estimate(const Eigen::Matrix2Xd& xy_star, const Eigen::Matrix2Xd& xy, Matrix3d& H) {
  if (xy_star.cols() != n_ || xy.cols() != n_) return false;
  if (!xy_star.allFinite() || !xy.allFinite()) return false;
  Matrix3d Ts, T;
  if (!normaliser(xy_star, Ts) || !normaliser(xy, T)) return false;
  // Rows of the DLT for x ~ G x* (normalised): [0 -p*^T y p*^T ; p*^T 0 -x p*^T], accumulated in A^T A.
  AtA_.setZero();
  Eigen::Matrix<double, 9, 1> r1, r2;
  for (Eigen::Index i = 0; i < n_; ++i) {
    const Vector3d ps = Ts * Vector3d(xy_star(0, i), xy_star(1, i), 1.0);
    const Vector3d p = T * Vector3d(xy(0, i), xy(1, i), 1.0);
    r1 << 0.0, 0.0, 0.0, -p.z() * ps, p.y() * ps;
    r2 << p.z() * ps, 0.0, 0.0, 0.0, -p.x() * ps;
    AtA_.noalias() += r1 * r1.transpose();
    AtA_.noalias() += r2 * r2.transpose();
  }
  eig_.compute(AtA_);
  if (eig_.info() != Eigen::Success) return false;
  const auto& ev = eig_.eigenvalues();  // ascending
  if (!(ev(1) > 1e-12 * ev(8))) return false;  // a null space of more than one line: degenerate
  const Eigen::Matrix<double, 9, 1> h = eig_.eigenvectors().col(0);
  Matrix3d Gn;
  Gn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Matrix3d G = T.inverse() * Gn * Ts;
  // Scale: middle singular value 1; sign: positive depth ratios.
  svd_.compute(G);
  const double s2 = svd_.singularValues()(1);
  if (!(s2 > 0.0) || !std::isfinite(s2)) return false;
  G /= s2;
  double z = 0.0;
  for (Eigen::Index i = 0; i < n_; ++i) z += (G * Vector3d(xy_star(0, i), xy_star(1, i), 1.0)).z();
  if (z < 0.0) G = -G;
  if (!G.allFinite()) return false;
  H = G;
  return true;
}

bool rotationFromHomography(const Matrix3d& H, const Vector3d& n_star, Matrix3d& cRcd) {
  if (!H.allFinite() || !n_star.allFinite() || !(n_star.norm() > 0.0)) return false;
  const Vector3d n = n_star.normalized();
  // a, b: an orthonormal basis of the plane's directions
  const Vector3d helper = std::abs(n.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  const Vector3d a = n.cross(helper).normalized();
  const Vector3d b = n.cross(a);
  const Vector3d Ha = H * a, Hb = H * b;
  const Vector3d Hn = Ha.cross(Hb);
  if (!(Hn.norm() > 1e-12)) return false;
  Matrix3d M, B;
  M << Ha, Hb, Hn;
  B << a, b, n;
  const Matrix3d R = M * B.transpose();
  // The nearest rotation (exact points: R already is one).
  Eigen::JacobiSVD<Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d U = svd.matrixU();
  const Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  cRcd = U * V.transpose();
  return cRcd.allFinite();
}

}  // namespace vservo
