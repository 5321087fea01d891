// vservo/features/cylinder_edge.hpp - image edges of a cylinder (a rod of radius R) and their
// interaction with the rod's motion (Andreff, Dallej, Martinet; Dallej et al. eq 1, 29-33).
//
// Frames: camera frame c (optical centre at the origin), pixel frame p. A rod is a cylinder with
// axis through the point B (m, camera frame) of unit direction u. Each of its two image edges is
// the interpretation plane through the optical centre tangent to the cylinder, represented by its
// unit normal n (camera frame):  n.u = 0,  n.n = 1,  B.n = -R.
// In the pixel frame the same edge is the image line p_n . (u_px, v_px, 1) = 0 with
// p_n = K^-T n / |K^-T n| (unit 3-vector).
//
// Orientation and labelling (the convention every measured edge pair must follow): each normal
// has B.n = -R < 0 (points inside the rod's image band give n . (x, y, 1) < 0); edge 1 is labelled
// so that n1 x n2 points along +u (from A to B).
#pragma once

#include <random>

#include "vservo/core/types.hpp"

namespace vservo {

/// The two edge normals of the cylinder (B, u, R). Returns false (n1, n2 untouched) when the
/// optical centre is within R of the axis (d <= R): no edge exists then.
/// Closed form: B0 = (I - u u^T) B, d = |B0|, c = sqrt(d^2 - R^2), w = B0 x u,
/// n1 = (-R B0 - c w)/d^2, n2 = (-R B0 + c w)/d^2, so that n1 x n2 = (2 R c / d^2) u.
bool cylinderEdges(const Vector3d& B, const Vector3d& u, double R, Vector3d& n1, Vector3d& n2);

/// Pixel-frame line of a camera-frame edge normal: p_n = K^-T n / |K^-T n|.
Vector3d pixelLine(const Matrix3d& K, const Vector3d& c_n);

/// Camera-frame normal of a pixel-frame line: n = K^T p_n / |K^T p_n|.
Vector3d cameraNormal(const Matrix3d& K, const Vector3d& p_n);

/// p_J_c (eq 31): d(p_n)/dt = p_J_c d(c_n)/dt, p_J_c = |K^T p_n| (I - p_n p_n^T) K^-T.
Matrix3d pixelLineJacobian(const Matrix3d& K, const Vector3d& p_n);

/// Q and R of eq 33: n_dot = Q B_dot + R u_dot, with
/// Q = -(u x n) n^T / (B^T (u x n)), R = -(n x B) n^T / (B^T (u x n)).
/// The denominator is -c for edge 1 and +c for edge 2 (never zero while d > R).
void edgeVelocityMatrices(const Vector3d& n, const Vector3d& u, const Vector3d& B, Matrix3d& Q,
                          Matrix3d& Rm);

/// Rotates the unit vector n by the rotation vector (angle * axis), for the edge noise model.
Vector3d rotateUnit(const Vector3d& n, const Vector3d& rotation_vector);

/// The edge noise model of Dallej et al. (used for the I4R and the hexapod): rotates n about a
/// uniformly random axis by an angle uniform in [0, max_rad] (n unchanged when max_rad <= 0).
Vector3d perturbEdgeNormal(const Vector3d& n, double max_rad, std::mt19937_64& rng);

/// Puts a measured edge pair into the convention above: flips each normal so that the interior
/// direction `inside` (camera frame, e.g. the ray through a pixel of the rod's band) gives
/// n . inside < 0, then swaps the labels if (n1 x n2) . along < 0 for the rough rod direction
/// `along` (A towards B).
void orientEdgePair(Vector3d& n1, Vector3d& n2, const Vector3d& inside, const Vector3d& along);

}  // namespace vservo
