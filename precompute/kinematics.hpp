#pragma once
/// \file Forward kinematics of the whole body: planar base (x, y, yaw) and the
/// arm chain, single and batched over many configurations (structure of arrays).
///
/// ArmKinematics is immutable after construction and safe to share between
/// threads; batches are owned by the caller.
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "formats/pose.hpp"
#include "formats/robot_model.hpp"

namespace teamgrasp::precompute {

using formats::Pose;

/// N whole-body configurations, structure of arrays. q is joint-major:
/// q[j * size() + i] is joint j of configuration i.
struct ConfigBatch {
  std::vector<double> x, y, yaw, q;
  int dof = 0;

  ConfigBatch() = default;
  ConfigBatch(std::size_t n, int dof) : x(n), y(n), yaw(n), q(n * dof), dof(dof) {}
  std::size_t size() const { return x.size(); }
  double& joint(int j, std::size_t i) { return q[j * size() + i]; }
  double joint(int j, std::size_t i) const { return q[j * size() + i]; }
};

/// N poses, structure of arrays: 12 rows of N (R00 R01 R02 R10 R11 R12 R20 R21
/// R22 tx ty tz), row-major rotation.
struct PoseBatch {
  std::vector<double> data;
  std::size_t n = 0;

  void resize(std::size_t count) { n = count; data.assign(12 * count, 0.0); }
  double* row(int k) { return data.data() + k * n; }
  const double* row(int k) const { return data.data() + k * n; }
  /// Pose i as an Eigen isometry.
  Pose pose(std::size_t i) const;
};

/// The arm chain from the base link to the tip with fixed joints folded in.
class ArmKinematics {
 public:
  explicit ArmKinematics(const formats::RobotModel& robot);

  int dof() const { return static_cast<int>(segments_.size()); }
  /// Tip link frame in the base link frame.
  Pose tip_in_base(const double* q) const;
  /// Tool frame in the base link frame.
  Pose tool_in_base(const double* q) const { return tip_in_base(q) * tool_; }
  /// Tool frame in the world, the base link at planar pose (x, y, yaw).
  Pose tool_in_world(double x, double y, double yaw, const double* q) const;
  /// Tool frames in the world for every configuration of the batch.
  /// \pre batch.dof == dof()
  void tool_in_world(const ConfigBatch& batch, PoseBatch& out) const;
  /// Tip frames in the base link frame for every configuration (no tool, no base).
  void tip_in_base(const ConfigBatch& batch, PoseBatch& out) const;

  /// One movable joint with the fixed transform that precedes it.
  struct Segment {
    Eigen::Matrix3d R;       ///< fixed rotation before the joint
    Eigen::Vector3d t;       ///< fixed translation before the joint
    Eigen::Vector3d axis;    ///< joint axis in the joint frame (unit)
    bool prismatic = false;
  };
  const std::vector<Segment>& segments() const { return segments_; }
  /// Fixed transform after the last movable joint, up to the tip link.
  const Pose& tail() const { return tail_; }
  const Pose& tool() const { return tool_; }

 private:
  void batch(const ConfigBatch& b, PoseBatch& out, bool world) const;
  std::vector<Segment> segments_;
  Pose tail_ = Pose::Identity();  // fixed joints after the last movable one
  Pose tool_ = Pose::Identity();
};

/// World pose of every link of the robot (indexed like robot.links) for one
/// configuration: base at (x, y, yaw), arm at q, gripper at `opening`.
std::vector<Pose> link_poses(const formats::RobotModel& robot, double x, double y, double yaw,
                             const double* q, double opening);

}  // namespace teamgrasp::precompute
