#pragma once
/// \file Unary collision filters for one robot configuration: self-collision,
/// collision with the operation's parts (Embree) and with the environment
/// (OctoMap occupancy tree). Every test is conservative (see obb.hpp).
///
/// RobotShapes, PartsScene and EnvironmentMap are immutable after
/// construction and safe to query from several threads.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/obb.hpp"
#include "precompute/raycast.hpp"

namespace octomap {
class OcTree;
}

namespace teamgrasp::precompute {

/// Per link, the unit direction in the link frame in which the link moves
/// when the jaw closes (towards the other finger): minus the opening axis of
/// the finger joint that carries it; zero for links no finger joint carries.
std::vector<Eigen::Vector3d> finger_closing(const formats::RobotModel& robot);

/// The robot's collision boxes, one per collision shape, in link frames.
/// A finger's box is its finger_box (axis 0 = the closing direction), so the
/// pad rule (pad_forbidden) applies to it after any placement.
struct RobotShapes {
  std::vector<Obb> boxes;          ///< in the frame of link_of[i]
  std::vector<int> link_of;
  std::vector<char> is_finger;     ///< carried by a finger joint
  std::vector<char> on_base;       ///< rigidly attached to the base (moves with no arm joint)
  /// Box pairs checked for self-collision: formats::self_collision_pairs (one
  /// definition for precompute and validate).
  std::vector<std::pair<int, int>> self_pairs;

  /// World boxes for a configuration, from the link poses of link_poses().
  void place(const std::vector<formats::Pose>& link_poses, std::vector<Obb>& out) const;
  bool self_collides(const std::vector<Obb>& placed) const;
};

/// `bound` says how mesh links are enclosed (a tight oriented box by default).
RobotShapes make_robot_shapes(const formats::RobotModel& robot, MeshBound bound = MeshBound::TightBox);

/// Every part of one operation in its final world pose, as an Embree scene.
class PartsScene {
 public:
  PartsScene(const formats::Problem& problem, int operation);
  /// Any placed parts (in an assembly frame), the assembly frame at `world`.
  PartsScene(const formats::Problem& problem, const std::vector<formats::PlacedPart>& parts, const formats::Pose& world);
  /// Whether the robot, grasping `grasped_part` (problem part index), touches
  /// any part beyond the finger pads: every box against every part, except
  /// finger boxes against the grasped part, where only the part of the box
  /// beyond pad_tolerance behind the inner face counts (pad_forbidden).
  bool collides(const RobotShapes& robot, const std::vector<Obb>& placed, int grasped_part,
                double pad_tolerance) const;
  const TriangleScene& scene() const { return *scene_; }

 private:
  std::unique_ptr<TriangleScene> scene_;
};

/// Reads an OctoMap file: binary (.bt) or full (.ot, an OcTree). Throws
/// InputError naming the file when it cannot be read or holds another tree type.
std::unique_ptr<octomap::OcTree> read_octomap(const std::string& path);

/// The environment as an OctoMap occupancy tree: the floor (a layer of voxels
/// under z = 0 over the workspace), the problem's boxes and its OctoMap file.
class EnvironmentMap {
 public:
  /// Workspace bounds in x and y (m) over which the floor is laid.
  EnvironmentMap(const formats::Problem& problem, double resolution, const Eigen::Vector2d& lo,
                 const Eigen::Vector2d& hi);
  ~EnvironmentMap();
  /// Whether a box overlaps or touches an occupied voxel. With `ignore_floor`
  /// the floor layer (voxels below z = 0) is skipped: for the links rigidly
  /// attached to the base, which stands on the floor by construction.
  bool collides(const Obb& box, bool ignore_floor = false) const;
  /// Every box of a placed robot; boxes on the base ignore the floor.
  bool collides(const RobotShapes& robot, const std::vector<Obb>& placed) const;
  std::size_t occupied_voxels() const;
  double resolution() const { return resolution_; }
  const octomap::OcTree& tree() const { return *tree_; }

 private:
  std::unique_ptr<octomap::OcTree> tree_;
  double resolution_;
};

}  // namespace teamgrasp::precompute
