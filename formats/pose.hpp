#pragma once
/// \file Poses as [x, y, z, roll, pitch, yaw] (metres, radians), composed as in URDF:
/// R = Rz(yaw) * Ry(pitch) * Rx(roll), then the translation.
#include <Eigen/Geometry>
#include <array>

namespace teamgrasp::formats {

using Pose = Eigen::Isometry3d;

/// Builds a pose from URDF-style xyz + rpy.
Pose pose_from_xyzrpy(const std::array<double, 6>& v);
/// Roll, pitch, yaw of a rotation, URDF convention (pitch in [-pi/2, pi/2]).
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);
/// The inverse of pose_from_xyzrpy (up to the rpy singularity at pitch = +-pi/2).
std::array<double, 6> xyzrpy_from_pose(const Pose& p);
/// Planar base pose: translation (x, y, 0), rotation yaw about +z.
Pose planar_pose(double x, double y, double yaw);

}  // namespace teamgrasp::formats
