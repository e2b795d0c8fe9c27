#pragma once
/// \file What the online planner needs to test obstacle boxes put into the
/// work cell after the precompute, without any geometry library: section
/// Geometry (each robot type's kinematic tree with its collision shapes as
/// convex hulls, and each variable's parts as triangles in the world at its
/// operation, as placements of each part's triangles) and section ValueBoxes (each value's world bounds of its
/// robot's shapes). Byte layouts in formats/README.md, "Geometry".
///
/// Standard library only (part of teamgrasp_cache).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace teamgrasp::formats::cell {

/// Most part triangles, parts and part placements section Geometry holds
/// (the precompute's estimate refuses a problem beyond them up front).
inline constexpr std::uint64_t kMaxTriangles = 1u << 22, kMaxParts = 1u << 20, kMaxPlacements = 1u << 26;

/// A rigid transform as 12 numbers: R row-major, then t.
using Pose12 = std::array<double, 12>;
Pose12 identity12();
Pose12 compose(const Pose12& a, const Pose12& b);
std::array<double, 3> apply(const Pose12& p, const std::array<double, 3>& x);

/// A joint of a robot type's tree, in parent-before-child order. Its value is
/// q[arm_index] (arm_index >= 0) + opening_gain * opening + constant.
struct Joint {
  std::int32_t parent_link = -1, child_link = -1;
  std::uint32_t motion = 0;  ///< 0 fixed, 1 revolute, 2 prismatic
  std::int32_t arm_index = -1;
  double constant = 0, opening_gain = 0;
  Pose12 origin{};              ///< child frame in the parent frame at value 0
  std::array<double, 3> axis{0, 0, 1};  ///< unit, in the child frame
};

/// A collision shape as the vertices of a convex polytope that contains it
/// (boxes exact, cylinders and spheres circumscribed, meshes by their hull).
struct Hull {
  std::uint32_t link = 0;
  std::vector<double> vertices;  ///< x, y, z per vertex, in the link frame
};

struct TypeGeometry {
  std::uint32_t links = 1;  ///< link 0 is the base, placed by the value's (x, y, yaw) at z = 0
  std::vector<Joint> joints;
  std::vector<Hull> hulls;
};

/// A part placed in the world: part index and the part frame's world pose.
struct Placement {
  std::uint32_t part = 0;
  Pose12 pose{};
};

struct Geometry {
  std::vector<TypeGeometry> types;
  /// Per part: its shapes as triangles in the part frame (9 numbers each),
  /// conservative (cylinders and spheres circumscribed).
  std::vector<std::vector<double>> part_triangles;
  /// Per variable: its input's parts at the operation, as placements of the
  /// parts' triangles (a sequence's assemblies grow with it, and each part's
  /// triangles are stored once).
  std::vector<std::vector<Placement>> placements;
};

std::vector<std::uint8_t> encode_geometry(const Geometry& g);
/// Decodes and checks (counts, indices, parent order, finite numbers, unit
/// axes); throws CacheError naming `path`.
Geometry decode_geometry(const std::uint8_t* data, std::size_t size, const std::string& path);

/// World poses of every link of a type for a value: joint values from `q`
/// (arm joints) and `opening`, the base at (x, y, yaw).
void link_poses(const TypeGeometry& t, const double* q, std::size_t dof, double opening, double x, double y, double yaw,
                std::vector<Pose12>& out);

/// One step of link_poses: the pose of joint j's child link from its
/// parent's (out[0] and the parents already set, out sized to the links).
void joint_step(const TypeGeometry& t, std::size_t j, const double* q, std::size_t dof, double opening, std::vector<Pose12>& out);
/// The base link's world pose for (x, y, yaw).
Pose12 base_pose(double x, double y, double yaw);

/// The world bounds (lo x, y, z, hi x, y, z) of every hull of the type at
/// those link poses, rounded outward to float.
std::array<float, 6> value_box(const TypeGeometry& t, const std::vector<Pose12>& poses);

}  // namespace teamgrasp::formats::cell
