// vservo/core/types.hpp - shared fixed-size Eigen types.
//
// Units: SI throughout (metres, radians, seconds). A twist is (v, w): linear velocity first
// (m/s), angular velocity second (rad/s), both expressed in the frame named by the variable
// (cV = twist of the camera expressed in the camera frame c).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vservo {

using Vector2d = Eigen::Vector2d;
using Vector3d = Eigen::Vector3d;
using Vector4d = Eigen::Vector4d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix3d = Eigen::Matrix3d;
using Matrix4d = Eigen::Matrix4d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix26d = Eigen::Matrix<double, 2, 6>;

/// Twist (v, w): linear part (m/s) in rows 0..2, angular part (rad/s) in rows 3..5.
using Twist = Vector6d;

/// Largest number of joints of a robot (serial arms, the I4R's four motors).
constexpr int kMaxArmJoints = 8;

/// Joint-space vector (size = number of joints; rad or m per joint) with inline storage: never
/// allocates.
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxArmJoints, 1>;

/// Rigid transform aMb: maps coordinates in frame b to frame a (p_a = aMb * p_b).
using Pose = Eigen::Isometry3d;

}  // namespace vservo
