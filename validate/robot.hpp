#pragma once
/// \file A robot type as `validate` sees it, built from the URDF alone: the
/// joint tree through urdfdom and KDL (kdl_parser), link poses by KDL's
/// forward kinematics, and every link's collision geometry from the URDF's
/// own <collision> elements (meshes through formats' loader). It shares no
/// code with the precompute's kinematics or collision models, so that a bug
/// there is caught here rather than repeated.
///
/// What it takes from the loaded formats::RobotModel is only what the problem
/// declares: the URDF path, the package path, the base link and its height,
/// the arm and finger joints by name, the tool frame and the opening range.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "formats/geometry.hpp"
#include "formats/pose.hpp"
#include "formats/robot_model.hpp"

namespace teamgrasp::validate {

class UrdfRobot {
 public:
  /// Throws formats::InputError naming the URDF when it cannot be read again.
  explicit UrdfRobot(const formats::RobotModel& declared);
  ~UrdfRobot();
  UrdfRobot(UrdfRobot&&) noexcept;
  UrdfRobot& operator=(UrdfRobot&&) noexcept;

  /// Names of the links of the base's subtree, base first.
  const std::vector<std::string>& link_names() const { return links_; }
  /// Collision shapes: (link index, shape in the link frame).
  const std::vector<std::pair<int, formats::Shape>>& shapes() const { return shapes_; }
  /// Per shape: carried by a finger joint; rigid with the base (no arm or
  /// finger joint above it); the unit closing direction in its link frame
  /// (zero off the fingers).
  const std::vector<char>& is_finger() const { return is_finger_; }
  const std::vector<char>& on_base() const { return on_base_; }
  const std::vector<Eigen::Vector3d>& closing() const { return closing_; }
  /// Shape pairs checked for self-collision: the model's definition
  /// (formats::self_collision_pairs), the precompute's too.
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }

  /// World pose of every link (link_names() order) for a planar base pose, arm
  /// joint values (in the declared arm order) and a gripper opening: every
  /// other joint at 0 clamped into its limits, each finger joint at its lower
  /// limit plus half of (opening - opening_min).
  std::vector<formats::Pose> link_poses(double x, double y, double yaw, const double* arm, double opening) const;
  /// The tool point in the world: the tip link's pose times the tool frame.
  formats::Pose tool(const std::vector<formats::Pose>& link_poses) const;

 private:
  struct Kdl;
  std::unique_ptr<Kdl> kdl_;
  std::vector<std::string> links_;
  std::vector<std::pair<int, formats::Shape>> shapes_;
  std::vector<char> is_finger_, on_base_;
  std::vector<Eigen::Vector3d> closing_;
  std::vector<std::pair<int, int>> self_pairs_;
  int tip_ = -1;
  formats::Pose tool_frame_ = formats::Pose::Identity();
  double base_height_ = 0;
};

/// The pad rule on a true shape (formats/README.md, "Finger pads"): the part
/// of finger shape `s` (in its link frame) that may not touch the grasped part,
/// as a closed triangle mesh in the same frame: the shape cut by the plane
/// `pad_tolerance` behind its inner face (its farthest extent along the unit
/// `closing` direction), keeping the side away from the other finger.
/// Cylinders and spheres are circumscribed polyhedra (they contain the true
/// shape; the precompute's finger_box contains them). Empty when the shape is
/// no thicker than the tolerance along `closing`.
formats::TriangleMesh pad_forbidden_mesh(const formats::Shape& s, const Eigen::Vector3d& closing, double pad_tolerance);

/// Triangles of a shape in its owner's frame: boxes exact, cylinders a
/// circumscribed 32-gon prism, spheres a circumscribed subdivided octahedron
/// (circumradius under 1.05 r), meshes as they are.
formats::TriangleMesh shape_triangles(const formats::Shape& s);

}  // namespace teamgrasp::validate
