#pragma once
/// \file The motion stage's collision model: what one moving robot (with the
/// load its gripper holds) may not touch while every other robot holds still.
///
/// Every test is the precompute's (precompute/collision.hpp, obb.hpp): robot
/// links as conservative oriented boxes, the environment as the same OctoMap
/// occupancy tree, parts as the enclosing boxes of their shapes. So a state
/// this model calls free is free for `validate`'s true shapes too (the
/// conservative side), and the pad rule (formats/README.md, "Finger pads")
/// is the one rule for fingers against a part they hold or just let go.
///
/// A World is immutable after construction and safe to query from several
/// threads.
#include <memory>
#include <string>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/obb.hpp"

namespace teamgrasp::precompute {
class EnvironmentMap;
class ArmKinematics;
struct RobotShapes;
}  // namespace teamgrasp::precompute

namespace teamgrasp::motion {

using precompute::Obb;

/// A whole-body state: planar base, arm joints (the type's chain order), gripper opening.
struct Config {
  double x = 0, y = 0, yaw = 0;
  std::vector<double> q;
  double opening = 0;
};

/// One part, resting or held, as boxes in the world (or, in a Load, in the tool frame).
struct PartBoxes {
  std::string part;       ///< the part's name
  std::vector<Obb> boxes;
};

/// What a gripper holds rigidly: a part or an assembly, its parts' boxes in the tool frame.
struct Load {
  std::string name;               ///< the part or assembly
  std::vector<PartBoxes> parts;   ///< in the tool frame
  /// Parts that the load may touch: the other inputs of the operation it is
  /// brought to (the fastening joins them; the stage does not plan it).
  std::vector<std::string> may_touch;
};

/// Something that holds still during a move: another robot's links, or a part
/// (held by another robot, or resting where an operation or a set-down left it).
struct Static {
  std::string name;        ///< robot name, or part name
  std::string owner;       ///< for a part: the robot holding it, or "" when it rests
  bool is_part = false;
  std::vector<Obb> boxes;  ///< world frame
};

/// The moving robot's exemptions for the part it has just let go of: while
/// the gripper opens, its fingers move away from that part along their
/// closing axes and are not tested against it (`release_part`); afterwards
/// they may touch it with their pads only (`pad_part`, the pad rule).
struct Exemption {
  std::string pad_part;      ///< part name, "" for none
  std::string release_part;  ///< part name, "" for none
};

class World {
 public:
  /// The environment's OctoMap voxels at `env_resolution` (m), laid over the
  /// xy box [lo, hi] (the workspace the stage plans in).
  World(const formats::Problem& pb, double env_resolution, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const formats::Problem& problem() const { return pb_; }
  const Eigen::Vector2d& lo() const { return lo_; }
  const Eigen::Vector2d& hi() const { return hi_; }
  double env_resolution() const { return resolution_; }

  /// The robot's boxes in the world at `c`.
  void place(int type, const Config& c, std::vector<Obb>& out) const;
  /// The tool frame in the world at `c`.
  formats::Pose tool(int type, const Config& c) const;
  /// A load's boxes in the world with the tool at `tool`.
  static std::vector<PartBoxes> place(const Load& load, const formats::Pose& tool);
  /// The enclosing boxes of parts placed in an assembly frame at `world` (obb_of_shape of each shape).
  std::vector<PartBoxes> part_boxes(const std::vector<formats::PlacedPart>& parts, const formats::Pose& world) const;
  /// A robot of `type` at `c` as a Static, named `name`.
  Static robot_static(int type, const Config& c, const std::string& name) const;

  /// Whether the robot of `type` at `c`, holding `load` (may be null), is free:
  /// of itself, of the environment (links fixed to the base skip the floor),
  /// of every static object, and its load of the environment (floor
  /// included), of every static object but those it may touch, and of the
  /// robot's own links that move relative to the tool (the links from the tip
  /// on are rigid with the load and skipped). `why` (may be null) names the
  /// first contact found.
  bool free(int type, const Config& c, const Load* load, const std::vector<Static>& statics, const Exemption& ex,
            std::string* why) const;

  /// A bound (m per unit of |dyaw| + sum |dq|) on how far any point of the
  /// robot or its load moves when the base turns or a joint moves: the
  /// largest distance of any of their points from the base axis or a joint.
  double lever(int type, const Load* load) const;
  /// Upper bound of the largest displacement of any point of the robot or
  /// its load between two states (base, arm and fingers).
  double displacement(int type, const Config& a, const Config& b, const Load* load) const;

 private:
  const formats::Problem& pb_;
  Eigen::Vector2d lo_, hi_;
  double resolution_;
  std::unique_ptr<precompute::EnvironmentMap> env_;
  std::vector<std::unique_ptr<precompute::RobotShapes>> shapes_;
  std::vector<std::unique_ptr<precompute::ArmKinematics>> arms_;
  std::vector<std::vector<char>> rigid_with_tool_;  ///< per type, per box
  std::vector<double> arm_lever_;                   ///< per type, without a load
};

}  // namespace teamgrasp::motion
