#pragma once
// Independent reference implementations shared by the tests and the
// benchmarks: a KDL chain built from the URDF (as kdl_parser does), KDL's
// forward kinematics and its LMA IK with random restarts, and FCL objects of
// the true shapes or of our boxes, with FCL's dynamic AABB tree as the broad phase.
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/narrowphase/collision_object.h>
#include "formats/input_file.hpp"

#include <array>
#include <cstdint>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <memory>
#include <string>
#include <vector>

#include "formats/geometry.hpp"
#include "formats/problem.hpp"
#include "formats/robot_model.hpp"

namespace teamgrasp::precompute {
struct RobotShapes;
}

namespace teamgrasp::oracles {

/// One KDL segment per URDF joint from `base` to `tip`, read with urdfdom
/// directly from the file; with `tool`, the tool frame as a last fixed segment.
KDL::Chain kdl_chain(const std::string& urdf_file, const std::string& base, const std::string& tip,
                     const formats::Pose* tool = nullptr);
/// The arm chain of a loaded robot, base link to tip, with its tool frame.
KDL::Chain kdl_chain_with_tool(const formats::RobotModel& robot);

KDL::Frame to_kdl(const formats::Pose& p);
formats::Pose from_kdl(const KDL::Frame& f);

/// KDL's recursive FK solver on a chain (owns a copy of the chain).
class KdlFk {
 public:
  explicit KdlFk(KDL::Chain chain);
  int dof() const { return static_cast<int>(chain_.getNrOfJoints()); }
  /// Tool (chain end) frame at q (dof() entries).
  formats::Pose operator()(const double* q);

 private:
  KDL::Chain chain_;
  KDL::ChainFkSolverPos_recursive solver_;
  KDL::JntArray q_;
};

/// Moves each revolute or continuous arm joint outside its limits by +-2 pi
/// (or +-4 pi) where that brings it within them (tolerance 1e-12). Returns
/// whether every joint is within its limits afterwards.
bool wrap_into_limits(const formats::RobotModel& robot, double* q);

/// KDL's ChainIkSolverPos_LMA (weights 1, 1, 1, 0.1, 0.1, 0.1; eps 1e-5;
/// 500 iterations; eps_joints 1e-15) with random restarts: the first seed is
/// the zero configuration, each further one uniform within the joint limits.
/// After each solve, revolute and continuous joints are wrapped into their
/// limits by whole turns; a result counts when KDL's own FK puts the tool
/// within the tolerances of the target and every joint is within its limits
/// (whatever the solver's return code). Not thread-safe.
class KdlRestartIk {
 public:
  explicit KdlRestartIk(const formats::RobotModel& robot, double position_tolerance = 1e-4,
                        double rotation_tolerance = 1e-3);
  struct Result {
    bool success = false;
    int seeds = 0;                  ///< LMA solves started
    std::array<double, formats::limits::kArmJoints> q{};  ///< the solution (when success)
  };
  /// Restarts until a valid solution, `max_seeds` solves (0: no limit) or, with
  /// budget_s > 0, until budget_s seconds have passed since the call (checked
  /// before each restart: the first solve always runs, a solve in progress is
  /// not interrupted). `seed` makes the random seeds of this call.
  Result solve(const formats::Pose& target, int max_seeds, double budget_s, std::uint64_t seed);
  /// Whether q puts the tool (KDL FK) within tolerance of target and within the limits.
  bool valid(const formats::Pose& target, const double* q);
  /// One line naming the configuration.
  static std::string describe();

 private:
  const formats::RobotModel& robot_;
  KDL::Chain chain_;
  KDL::ChainIkSolverPos_LMA lma_;
  KdlFk fk_;
  double ptol_, rtol_;
};

/// FCL geometry of a shape, shrunk by `shrink` on every side.
std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const formats::Shape& s, double shrink = 0);
/// The shape placed at world * shape.pose.
std::unique_ptr<fcl::CollisionObjectd> fcl_object(const formats::Shape& s, const formats::Pose& world, double shrink = 0);
/// Whether two objects collide (touching counts).
bool fcl_collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b);

/// Which geometry the FCL side is given: our boxes (the oriented boxes that
/// precompute's filters and pair tests use: exact for boxes, the enclosing box
/// of a cylinder, sphere or mesh) or the true shapes.
enum class FclShapes { OurBoxes, TrueShapes };
const char* to_string(FclShapes s);

/// The robot's collision geometry, one entry per collision shape in the order
/// of precompute::RobotShapes (links in order, then their shapes), made once
/// and shared by every placement of the robot.
struct FclRobotGeometry {
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> geometry;
  std::vector<formats::Pose> offset;  ///< shape frame in its link frame
  std::vector<int> link_of;
};
/// With OurBoxes, `shapes` (make_robot_shapes of the robot) gives the boxes;
/// `shrink` shrinks every shape on every side (the finger-pad allowance).
FclRobotGeometry fcl_robot_geometry(const formats::RobotModel& robot, const precompute::RobotShapes& shapes,
                                    FclShapes kind, double shrink = 0);

/// Every collision shape of a robot at given link poses, in FCL's dynamic AABB tree.
struct FclRobot {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager;
  /// Whether any shape of this robot collides with any shape of the other.
  bool collides(const FclRobot& other) const;
};
/// The true shapes, each with its own geometry.
FclRobot fcl_robot(const formats::RobotModel& robot, const std::vector<formats::Pose>& link_poses);
/// Shared geometry (made once), placed at the link poses.
FclRobot fcl_robot(const FclRobotGeometry& geometry, const std::vector<formats::Pose>& link_poses);

/// precompute's three unary filters done with FCL, on the same model:
///  - self: the same shape pairs (RobotShapes::self_pairs);
///  - parts: every shape against every part of the operation's output in its
///    final pose, finger shapes against the grasped part shrunk by
///    `pad_tolerance` on every side first (as PartsScene::collides);
///  - floor: shapes not on the base against the layer that EnvironmentMap
///    lays at `floor_resolution` over [lo, hi] (the voxels [k r, (k + 1) r)
///    under z = 0, as one box), plus the problem's obstacle boxes; no OctoMap file.
/// With OurBoxes the robot is our boxes and the parts are what PartsScene
/// tests (boxes exact; cylinders and spheres as the circumscribed polyhedra
/// of precompute::tessellate, as FCL convex shapes; meshes as they are);
/// with TrueShapes both are the true shapes.
/// Objects are made once; each query moves the robot's (setTransform,
/// computeAABB, manager update) and runs FCL's dynamic AABB tree against
/// itself (self pairs) and against the operation's tree (parts and floor).
class FclUnary {
 public:
  FclUnary(const formats::Problem& pb, const precompute::RobotShapes& shapes, FclShapes kind, double pad_tolerance,
           double floor_resolution, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);
  ~FclUnary();
  FclUnary(const FclUnary&) = delete;
  FclUnary& operator=(const FclUnary&) = delete;
  struct Verdict {
    bool self = false, parts = false, floor = false;
    bool any() const { return self || parts || floor; }
  };
  /// The robot at `link_poses` during operation `op`, grasping problem part
  /// `grasped_part`. With `all` false it stops at the first collision found
  /// (self, then parts and floor); with `all` every filter is evaluated.
  Verdict collides(int op, int grasped_part, const std::vector<formats::Pose>& link_poses, bool all = false);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teamgrasp::oracles
