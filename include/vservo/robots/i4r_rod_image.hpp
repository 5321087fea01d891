// vservo/robots/i4r_rod_image.hpp - the image of the I4R's forearm rods seen by a camera: the
// closed-form edges of each rod and the part of it inside the image.
//
// Frames: robot base b (i4r.hpp), camera c (cMb: the base expressed in the camera frame), pixel
// frame p (geometry/camera.hpp). Units: metres, radians, pixels. Edge normals follow the
// orientation and labelling convention of features/cylinder_edge.hpp. Used by the simulated
// cameras (the truth) and by the image trackers (a prediction from the controller's model).
#pragma once

#include "vservo/geometry/camera.hpp"
#include "vservo/robots/i4r.hpp"

namespace vservo {

/// The image of one rod: its two edges and the part of it that lies in the image.
struct RodImage {
  bool exists = false;            ///< false when the optical centre is within R of the axis
  Vector3d n[2];                  ///< camera-frame edge normals (convention of cylinder_edge.hpp)
  Vector3d p[2];                  ///< pixel-frame lines
  Vector2d a_px = Vector2d::Zero();  ///< visible part of the projected axis, A end (px)
  Vector2d b_px = Vector2d::Zero();  ///< visible part of the projected axis, B end (px)
  double visible_px = 0.0;        ///< length of the visible part (px)
  double visible_fraction = 0.0;  ///< visible length / projected length
};

/// Closed-form image of any cylinder of radius R (m) whose axis runs from cA to cB (camera frame,
/// m): its two edges (edge 1 labelled so that n1 x n2 points from A to B) and the visible part of
/// the projected segment [A, B]. exists = false when the camera does not validate, a point is not
/// finite, A == B, or the optical centre is within R of the axis. Used for the I4R's rods and the
/// hexapod's legs (robots/hexapod.hpp).
RodImage imageCylinder(const CameraIntrinsics& camera, const Vector3d& cA, const Vector3d& cB, double R);

/// Closed-form image of rod j of leg i of the robot at (q, pose) seen with (camera, cMb). A leg or
/// rod index out of range, or a camera that does not validate, gives exists = false.
RodImage imageRod(const I4rModel& robot, const CameraIntrinsics& camera, const Pose& cMb, int leg,
                  int rodj, double q, const I4rPose& pose);

}  // namespace vservo
