#pragma once
/// \file The robot model: a URDF (through urdfdom) restricted to the subtree
/// of a planar mobile base, with a named arm chain and a parallel-jaw gripper.
///
/// A RobotModel is immutable after loading and safe to share between threads.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "formats/geometry.hpp"
#include "formats/pose.hpp"

namespace teamgrasp::formats {

enum class JointType { Fixed, Revolute, Continuous, Prismatic };
const char* to_string(JointType t);

/// A joint of the model. `origin` is the child link frame relative to the
/// parent link frame at zero joint value, `axis` is a unit vector in the
/// joint (child) frame, as in URDF.
struct Joint {
  std::string name;
  JointType type = JointType::Fixed;
  int parent_link = -1;
  int child_link = -1;
  Pose origin = Pose::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double lower = 0, upper = 0;  ///< limits (rad or m); +-pi for continuous joints
  double velocity = 0;          ///< <limit velocity> (rad/s or m/s); 0 when the URDF gives none
};

/// A `<visual>` of a link: its shape (in the link frame) and colour. The
/// colour is the URDF material's rgba when it has one, else the mesh file's
/// own material colour, else none (pictures choose).
struct Visual {
  Shape shape;
  bool has_colour = false;
  Eigen::Vector4d rgba = Eigen::Vector4d::Ones();
  std::string material;  ///< URDF material name, may be empty
};

/// A link with its collision shapes, each placed in the link frame, and its
/// visuals (loaded only when RobotSpec::load_visuals is set).
struct Link {
  std::string name;
  int parent_joint = -1;  ///< -1 for the base link
  std::vector<Shape> collisions;
  std::vector<Visual> visuals;
};

/// What the problem file says about the robot, with the JSON pointers of
/// each field so that errors can name them.
struct RobotSpec {
  std::string problem_file;               ///< for error messages
  std::string urdf_path;                  ///< resolved path of the URDF
  std::string base_link, base_pointer;    ///< planar base link
  std::string arm_root, root_pointer;     ///< first link of the arm chain
  std::string arm_tip, tip_pointer;       ///< last link of the arm chain
  Pose tool_frame = Pose::Identity();     ///< tool point in the tip frame
  double opening_min = 0, opening_max = 0;
  std::string opening_pointer;
  std::vector<std::string> finger_joints;  ///< prismatic finger joints (may be empty)
  std::string fingers_pointer;
  std::vector<std::string> package_path;  ///< directories searched for package:// URIs
  double base_height = 0;                 ///< m: base link frame above the floor (/robots/base/height)
  std::string height_pointer;             ///< pointer of /robots/base/height, or of /robots/base
  /// Also load every link's <visual> geometry (pictures and the viewer need
  /// it, planning does not; a visual mesh that cannot be loaded is an error then).
  bool load_visuals = false;
};

/// The loaded robot. Links and joints are restricted to the subtree of the
/// base link and sorted so that a joint always comes after the joint of its
/// parent link (links[0] is the base link).
struct RobotModel {
  std::string name;
  std::string urdf_path;
  /// What the loader stood in for (a missing visual mesh drawn with the
  /// link's collision geometry); printed as warnings by the commands.
  std::vector<std::string> warnings;
  std::vector<Link> links;
  std::vector<Joint> joints;
  int arm_root_link = -1;
  int tip_link = -1;
  /// Indices into `joints` of the movable joints from the arm root to the tip.
  std::vector<int> arm_joints;
  /// Indices into `joints` of every joint (fixed ones too) from the base link
  /// to the tip, in order.
  std::vector<int> chain_joints;
  std::vector<int> finger_joints;
  Pose tool_frame = Pose::Identity();
  double opening_min = 0, opening_max = 0;
  /// Height (m) of the base link frame above the floor (/robots/base/height).
  /// Folded in at load time: every joint whose parent is the base link and
  /// every collision and visual of the base link are raised by it, so links[0]'s frame
  /// (the one the planar base pose x, y, yaw places, at z = 0) is the floor
  /// point under the base link, and kinematics need not know about it.
  double base_height = 0;
  /// Directories searched for package:// URIs (RobotSpec::package_path), so
  /// that another reader of the same URDF resolves its meshes alike.
  std::vector<std::string> package_path;

  int dof() const { return static_cast<int>(arm_joints.size()); }
  /// Index of the link or joint with that name, -1 when absent.
  int find_link(const std::string& name) const;
  int find_joint(const std::string& name) const;
  /// Value of every joint for an arm configuration `q` (size dof()) and a
  /// gripper opening: arm joints from q, finger joints from the opening,
  /// every other joint at 0 clamped into its limits.
  std::vector<double> joint_values(const double* q, double opening) const;
  /// Whether link `l` is the tip link or hangs below it (the gripper and its
  /// fingers): rigid with the tool frame while the opening holds still.
  bool below_tip(int l) const;
  /// Whether every arm joint of q lies within its limits (+- tol).
  bool within_limits(const double* q, double tol = 0) const;
};

/// A collision shape fixed to the base (no arm or finger joint above its link)
/// that reaches below the floor when the base stands at the origin.
struct BelowFloor {
  std::string link;
  double depth = 0;  ///< m below z = 0 (> 0)
};

/// Poses of every link in the base frame with every joint at rest (arm at 0,
/// fingers at their lower limit, other joints at 0 clamped into their limits).
std::vector<Pose> rest_link_poses(const RobotModel& m);
/// Lowest z of a shape placed by `owner` (its link's pose): exact for boxes,
/// cylinders, spheres and meshes.
double lowest_z(const Shape& s, const Pose& owner);
/// Links fixed to the base whose collision shapes reach more than `tol` below
/// the floor at the base pose, with the deepest point of each, in link order.
std::vector<BelowFloor> base_shapes_below_floor(const RobotModel& m, double tol = 1e-6);

/// A collision shape of a model: the link's index and the shape's index among
/// its link's collisions.
struct ShapeRef {
  int link = -1, index = -1;
  bool operator==(const ShapeRef&) const = default;
};
/// The shape pairs checked for self-collision, one definition for every stage
/// (precompute and validate): shapes on different rigid bodies (a body is
/// what the last arm or finger joint above a link moves), not on adjacent
/// bodies, and whose axis-aligned boxes (shape_bounds, in the base frame) do
/// not overlap in the rest configuration (arm joints at 0 clamped into their
/// limits, fingers at the minimum opening): shapes touching at rest touch by design.
std::vector<std::pair<ShapeRef, ShapeRef>> self_collision_pairs(const RobotModel& m);

/// The gripper as its URDF models it (what `check` reports): the finger
/// collision geometry in the tool frame with both finger joints at their
/// lower and at their upper limits. Measured for two fingers that close along
/// the tool frame's y axis; `measured` is false otherwise (`why` says why).
struct GripperMeasure {
  bool measured = false;
  std::string why;
  double gap_lower = 0, gap_upper = 0;  ///< m between the inner faces at the joints' lower / upper limits
  double pad_z_lo = 0, pad_z_hi = 0;    ///< m: the inner faces' extent along the approach axis (tool z)
  double pad_x_lo = 0, pad_x_hi = 0;    ///< m: their extent across it (tool x)
  double centre_y = 0;                  ///< m: midway between the inner faces along tool y (0 when centred)
  /// Where the declaration disagrees with the model: each names the values and what would fit.
  std::vector<std::string> warnings;
};
GripperMeasure measure_gripper(const RobotModel& m);

/// A link whose visual geometry and collision geometry hardly overlap: the
/// intersection over union of their link-frame bounding boxes is below the
/// threshold (a mesh turned on its side, a wrong scale or origin).
struct VisualMismatch {
  std::string link, visual, collision;  ///< link name; the files (or shape kinds) of each
  double iou = 0;
};
/// Links with both visuals and collisions (visuals loaded) whose boxes overlap little.
std::vector<VisualMismatch> visual_collision_mismatches(const RobotModel& m, double threshold = 0.25);

/// Loads and checks a robot. Throws InputError naming the URDF for a file
/// that cannot be read or parsed, or a mesh that cannot be resolved; naming
/// the problem file and the field's pointer for a base link, root, tip,
/// finger joint or opening that does not fit the URDF.
RobotModel load_robot(const RobotSpec& spec);

/// Resolves a URDF mesh URI (package://, file://, absolute or relative to
/// `urdf_dir`) against the search path; returns "" when nothing exists.
std::string resolve_mesh_uri(const std::string& uri, const std::string& urdf_dir,
                             const std::vector<std::string>& package_path);

}  // namespace teamgrasp::formats
