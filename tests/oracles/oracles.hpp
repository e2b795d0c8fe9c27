#pragma once
// Independent reference implementations shared by the tests and the
// benchmarks: a KDL chain built from the URDF (as kdl_parser does) and FCL
// objects of the true shapes.
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/narrowphase/collision_object.h>

#include <kdl/chain.hpp>
#include <memory>
#include <string>
#include <vector>

#include "formats/geometry.hpp"
#include "formats/robot_model.hpp"

namespace teamgrasp::oracles {

/// One KDL segment per URDF joint from `base` to `tip`, read with urdfdom
/// directly from the file; with `tool`, the tool frame as a last fixed segment.
KDL::Chain kdl_chain(const std::string& urdf_file, const std::string& base, const std::string& tip,
                     const formats::Pose* tool = nullptr);
/// The arm chain of a loaded robot, base link to tip, with its tool frame.
KDL::Chain kdl_chain_with_tool(const formats::RobotModel& robot);

/// FCL geometry of a shape, shrunk by `shrink` on every side.
std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const formats::Shape& s, double shrink = 0);
/// The shape placed at world * shape.pose.
std::unique_ptr<fcl::CollisionObjectd> fcl_object(const formats::Shape& s, const formats::Pose& world, double shrink = 0);
/// Whether two objects collide (touching counts).
bool fcl_collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b);

/// Every collision shape of a robot at given link poses, in FCL's dynamic AABB tree.
struct FclRobot {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager;
  /// Whether any shape of this robot collides with any shape of the other.
  bool collides(const FclRobot& other) const;
};
FclRobot fcl_robot(const formats::RobotModel& robot, const std::vector<formats::Pose>& link_poses);

}  // namespace teamgrasp::oracles
