#include "precompute/kinematics.hpp"

#include <cmath>
#include <stdexcept>

namespace teamgrasp::precompute {

using formats::JointType;

Pose PoseBatch::pose(std::size_t i) const {
  Pose p = Pose::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p.linear()(r, c) = row(3 * r + c)[i];
  p.translation() = Eigen::Vector3d(row(9)[i], row(10)[i], row(11)[i]);
  return p;
}

ArmKinematics::ArmKinematics(const formats::RobotModel& robot) : tool_(robot.tool_frame) {
  Pose pending = Pose::Identity();
  for (int ji : robot.chain_joints) {
    const formats::Joint& j = robot.joints[ji];
    pending = pending * j.origin;
    if (j.type == JointType::Fixed) continue;
    Segment s;
    s.R = pending.linear();
    s.t = pending.translation();
    s.axis = j.axis;
    s.prismatic = j.type == JointType::Prismatic;
    segments_.push_back(s);
    pending = Pose::Identity();
  }
  tail_ = pending;
}

Pose ArmKinematics::tip_in_base(const double* q) const {
  Pose T = Pose::Identity();
  for (std::size_t k = 0; k < segments_.size(); ++k) {
    const Segment& s = segments_[k];
    Pose step = Pose::Identity();
    step.linear() = s.R;
    step.translation() = s.t;
    Pose motion = Pose::Identity();
    if (s.prismatic) motion.translation() = s.axis * q[k];
    else motion.linear() = Eigen::AngleAxisd(q[k], s.axis).toRotationMatrix();
    T = T * step * motion;
  }
  return T * tail_;
}

Pose ArmKinematics::tool_in_world(double x, double y, double yaw, const double* q) const {
  return formats::planar_pose(x, y, yaw) * tool_in_base(q);
}

void ArmKinematics::tool_in_world(const ConfigBatch& b, PoseBatch& out) const { batch(b, out, true); }
void ArmKinematics::tip_in_base(const ConfigBatch& b, PoseBatch& out) const { batch(b, out, false); }

void ArmKinematics::batch(const ConfigBatch& b, PoseBatch& out, bool world) const {
  if (b.dof != dof()) throw std::invalid_argument("ArmKinematics: batch dof does not match the chain");
  const std::size_t n = b.size();
  out.resize(n);
  double* T[12];
  for (int k = 0; k < 12; ++k) T[k] = out.row(k);
  // Start from the identity (base link frame).
  for (std::size_t i = 0; i < n; ++i) {
    T[0][i] = T[4][i] = T[8][i] = 1.0;
  }
  for (std::size_t k = 0; k < segments_.size(); ++k) {
    const Segment& s = segments_[k];
    const double* qk = b.q.data() + k * n;
    const double ax = s.axis.x(), ay = s.axis.y(), az = s.axis.z();
    const Eigen::Matrix3d& F = s.R;
    const Eigen::Vector3d& ft = s.t;
    for (std::size_t i = 0; i < n; ++i) {
      // M = F * Rot(axis, q) (or F for prismatic), m = ft (+ F * axis * q).
      double M[9];
      double m0 = ft.x(), m1 = ft.y(), m2 = ft.z();
      if (s.prismatic) {
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) M[3 * r + c] = F(r, c);
        const double d = qk[i];
        m0 += (F(0, 0) * ax + F(0, 1) * ay + F(0, 2) * az) * d;
        m1 += (F(1, 0) * ax + F(1, 1) * ay + F(1, 2) * az) * d;
        m2 += (F(2, 0) * ax + F(2, 1) * ay + F(2, 2) * az) * d;
      } else {
        const double c = std::cos(qk[i]), sn = std::sin(qk[i]), v = 1.0 - c;
        const double Rq[9] = {c + ax * ax * v,      ax * ay * v - az * sn, ax * az * v + ay * sn,
                              ay * ax * v + az * sn, c + ay * ay * v,      ay * az * v - ax * sn,
                              az * ax * v - ay * sn, az * ay * v + ax * sn, c + az * az * v};
        for (int r = 0; r < 3; ++r)
          for (int cc = 0; cc < 3; ++cc)
            M[3 * r + cc] = F(r, 0) * Rq[cc] + F(r, 1) * Rq[3 + cc] + F(r, 2) * Rq[6 + cc];
      }
      // T = T * [M m]
      const double R0 = T[0][i], R1 = T[1][i], R2 = T[2][i];
      const double R3 = T[3][i], R4 = T[4][i], R5 = T[5][i];
      const double R6 = T[6][i], R7 = T[7][i], R8 = T[8][i];
      T[9][i] += R0 * m0 + R1 * m1 + R2 * m2;
      T[10][i] += R3 * m0 + R4 * m1 + R5 * m2;
      T[11][i] += R6 * m0 + R7 * m1 + R8 * m2;
      for (int cc = 0; cc < 3; ++cc) {
        T[cc][i] = R0 * M[cc] + R1 * M[3 + cc] + R2 * M[6 + cc];
        T[3 + cc][i] = R3 * M[cc] + R4 * M[3 + cc] + R5 * M[6 + cc];
        T[6 + cc][i] = R6 * M[cc] + R7 * M[3 + cc] + R8 * M[6 + cc];
      }
    }
  }
  // Append the fixed tail (and the tool), then the planar base.
  const Pose tail = world ? Pose(tail_ * tool_) : tail_;
  const Eigen::Matrix3d& F = tail.linear();
  const Eigen::Vector3d ft = tail.translation();
  for (std::size_t i = 0; i < n; ++i) {
    double R[9];
    for (int k = 0; k < 9; ++k) R[k] = T[k][i];
    T[9][i] += R[0] * ft.x() + R[1] * ft.y() + R[2] * ft.z();
    T[10][i] += R[3] * ft.x() + R[4] * ft.y() + R[5] * ft.z();
    T[11][i] += R[6] * ft.x() + R[7] * ft.y() + R[8] * ft.z();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        T[3 * r + c][i] = R[3 * r] * F(0, c) + R[3 * r + 1] * F(1, c) + R[3 * r + 2] * F(2, c);
    if (!world) continue;
    const double c = std::cos(b.yaw[i]), s = std::sin(b.yaw[i]);
    for (int col = 0; col < 4; ++col) {
      double* a = col < 3 ? T[col] : T[9];
      double* bb = col < 3 ? T[3 + col] : T[10];
      const double u = a[i], w = bb[i];
      a[i] = c * u - s * w;
      bb[i] = s * u + c * w;
    }
    T[9][i] += b.x[i];
    T[10][i] += b.y[i];
  }
}

std::vector<Pose> link_poses(const formats::RobotModel& robot, double x, double y, double yaw,
                             const double* q, double opening) {
  const std::vector<double> v = robot.joint_values(q, opening);
  std::vector<Pose> T(robot.links.size(), Pose::Identity());
  T[0] = formats::planar_pose(x, y, yaw);
  for (std::size_t ji = 0; ji < robot.joints.size(); ++ji) {
    const formats::Joint& j = robot.joints[ji];
    Pose motion = Pose::Identity();
    if (j.type == JointType::Prismatic) motion.translation() = j.axis * v[ji];
    else if (j.type != JointType::Fixed) motion.linear() = Eigen::AngleAxisd(v[ji], j.axis).toRotationMatrix();
    T[j.child_link] = T[j.parent_link] * j.origin * motion;
  }
  return T;
}

}  // namespace teamgrasp::precompute
