#include "formats/pose.hpp"

#include <cmath>

namespace teamgrasp::formats {

Pose pose_from_xyzrpy(const std::array<double, 6>& v) {
  Pose p = Pose::Identity();
  p.linear() = (Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(v[4], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(v[3], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return p;
}

Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R) {
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

std::array<double, 6> xyzrpy_from_pose(const Pose& p) {
  const Eigen::Vector3d rpy = rpy_from_rotation(p.linear());
  const Eigen::Vector3d t = p.translation();
  return {t.x(), t.y(), t.z(), rpy.x(), rpy.y(), rpy.z()};
}

Pose planar_pose(double x, double y, double yaw) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, 0.0);
  return p;
}

}  // namespace teamgrasp::formats
