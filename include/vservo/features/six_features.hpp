// vservo/features/six_features.hpp - the six image features of Keshmiri & Xie (eqs 5-8) built
// from four ordered image points, their Jacobian and their interaction matrix.
//
// Frames and units: image points are normalised coordinates (x = X/Z, y = Y/Z, dimensionless) of
// four target points in the camera frame c (x right, y down, z along the optical axis); depths Z
// in metres; the camera twist cV = (v, w) is expressed in the camera frame (m/s, rad/s).
//
// The points are ordered 1-2-3-4 around the quadrilateral (as in the paper's Table II: edge 1-2 on
// top, 2-3 on the right, 3-4 at the bottom, 4-1 on the left of the desired image). s stacks them
// as (x1, y1, x2, y2, x3, y3, x4, y4). The features s_n = (x_c, y_c, p_z, theta_x, theta_y,
// theta_z) are
//   x_c, y_c   centroid of the four points;
//   p_z        closed perimeter |P1P2| + |P2P3| + |P3P4| + |P4P1|;
//   theta_x    half the wrapped difference of the angles of edges 1->2 and 4->3,
//              theta_x = wrap(a12 - a43) / 2 with a_ij = atan2(y_j - y_i, x_j - x_i);
//   theta_y    half the wrapped difference of the angles of edges 1->4 and 2->3 measured from the
//              image y axis, theta_y = wrap(b14 - b23) / 2 with b_ij = atan2(x_j - x_i, y_j - y_i);
//   theta_z    the mean of b14 and b23 taken as the angle of the sum of the two unit edge vectors,
//              theta_z = atan2(ux14 + ux23, uy14 + uy23) = wrap(b23 + wrap(b14 - b23) / 2).
// These equal the repaired eq. 8 (notes/trajectory-planning.md) where that is defined and have the
// same derivatives, but nothing divides by zero at vertical or horizontal edges. theta_z is a
// continuous, 2*pi-periodic function of a rotation of the image about the optical axis (an image
// rotated by phi has theta_z shifted by -phi, mod 2 pi), so a 180 deg rotation is seen; compare
// features with sixFeatureError(), which wraps the angle differences to (-pi, pi].
// Degenerate input (a zero-length edge, or edges 1->4 and 2->3 exactly anti-parallel) has no
// defined angle; callers check minEdgeLength().
#pragma once

#include "vservo/core/types.hpp"

namespace vservo {

/// Four image points, one per column (row 0: x, row 1: y), in the order 1, 2, 3, 4.
using Points4 = Eigen::Matrix<double, 2, 4>;
/// Four 3D points, one per column, metres.
using Points3x4 = Eigen::Matrix<double, 3, 4>;
using Vector8d = Eigen::Matrix<double, 8, 1>;
using Matrix68d = Eigen::Matrix<double, 6, 8>;
using Matrix86d = Eigen::Matrix<double, 8, 6>;

/// Index of each feature in s_n.
enum SixFeature : int { kXc = 0, kYc = 1, kPz = 2, kThetaX = 3, kThetaY = 4, kThetaZ = 5 };

/// Wraps an angle to (-pi, pi].
double wrapToPi(double angle);

/// s_n = (x_c, y_c, p_z, theta_x, theta_y, theta_z) of the four points.
Vector6d sixFeatures(const Points4& s);

/// e = s_n - s_n*, with the three angle differences wrapped to (-pi, pi].
Vector6d sixFeatureError(const Vector6d& sn, const Vector6d& sn_star);

/// Analytic Jacobian d s_n / d s (6 x 8), s = (x1, y1, ..., x4, y4). Allocation-free.
void sixFeatureJacobian(const Points4& s, Matrix68d& J);

/// Stacked point interaction matrix L_s (8 x 6) of the four points at depths Z (metres).
void stackedInteraction4(const Points4& s, const Vector4d& Z, Matrix86d& Ls);

/// Interaction matrix of the six features, A = (d s_n / d s) L_s (6 x 6): s_n_dot = A cV.
/// Allocation-free.
void sixFeatureInteraction(const Points4& s, const Vector4d& Z, Matrix6d& A);

/// Shortest of the four edges 1-2, 2-3, 3-4, 4-1 (normalised units).
double minEdgeLength(const Points4& s);

/// Normalised image of 3D points given in the camera frame (x = X/Z, y = Y/Z); Z must be > 0.
Points4 projectPoints(const Points3x4& cP);

/// 3D points in the camera frame from their normalised image and depths: cP_i = Z_i (x_i, y_i, 1).
Points3x4 backProject(const Points4& s, const Vector4d& Z);

}  // namespace vservo
