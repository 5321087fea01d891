// vservo/geometry/homography.hpp - the Euclidean homography of a plane between the desired and
// the current camera, from the images of its points, and the rotation it gives.
//
// Frames: c the current camera, c* the desired one; normalised image coordinates x = X/Z. For
// points X* of a plane n*^T X* = d* (n* the unit normal in c*, d* > 0 its distance, m), the
// current points are X = cRc* X* + ct_c* and
//   Z x = Z* H x*,   H = cRc* + ct_c* n*^T / d*
// so that x ~ H x* and, for a point of the plane, Z / Z* = (H x*)_z (the depth ratio of 2 1/2 D
// servoing, Malis, Chaumette & Boudet 1999). H is estimated up to scale by the DLT on Hartley-
// normalised points, then scaled to the Euclidean homography: its middle singular value is 1
// and (H x*_i)_z > 0. With the plane's normal n* known in the desired frame (a goal facing the
// target: n* = (0, 0, 1); its sign does not matter), the rotation is exact: for a, b orthonormal
// and orthogonal to n*, H a = cRc* a and H b = cRc* b, hence cRc* = [Ha, Hb, Ha x Hb] [a, b, n*]^T
// (projected on SO(3) when the points are noisy). The other ambiguities of a homography's
// decomposition (Faugeras' four solutions) do not arise.
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "vservo/core/types.hpp"

namespace vservo {

class HomographyEstimator {
 public:
  /// Preallocates for n >= 4 points. Throws InvalidArgument when n < 4.
  explicit HomographyEstimator(Eigen::Index n);
  /// The Euclidean homography H with x_i ~ H x*_i (both 2 x n, normalised coordinates). Returns
  /// false (H unchanged) when the sizes differ from n, a value is not finite, or the points are
  /// degenerate (three of four collinear, all coincident: the DLT's null space is not one line).
  /// Allocates nothing.
  bool estimate(const Eigen::Matrix2Xd& xy_star, const Eigen::Matrix2Xd& xy, Matrix3d& H);
  Eigen::Index size() const { return n_; }

 private:
  Eigen::Index n_;
  Eigen::Matrix<double, 9, 9> AtA_;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig_;
  Eigen::JacobiSVD<Matrix3d> svd_;
};

/// The rotation cRc* from the Euclidean homography H (as HomographyEstimator gives it) and the
/// plane's unit normal n* in the desired camera frame. Returns false when H or n* is not finite,
/// n* is zero, or H maps the plane's directions to a degenerate pair.
bool rotationFromHomography(const Matrix3d& H, const Vector3d& n_star, Matrix3d& cRcd);

}  // namespace vservo
