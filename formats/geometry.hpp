#pragma once
/// \file Collision geometry shared by parts, robot links and the environment.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formats/pose.hpp"

namespace teamgrasp::formats {

/// An indexed triangle mesh in its own frame (metres). Immutable once loaded.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::string source;  ///< file it came from, for messages
  /// Diffuse colour (RGBA, [0, 1]) of the file's first material, when the
  /// file names one (pictures use it; geometry ignores it).
  bool has_colour = false;
  Eigen::Vector4d colour = Eigen::Vector4d::Ones();
};

/// One primitive or mesh, placed by `pose` in the frame of its owner
/// (a part, a robot link or the world).
struct Shape {
  enum class Kind { Box, Cylinder, Sphere, Mesh };
  Kind kind = Kind::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< Box: full extents
  double radius = 0;                               ///< Cylinder, Sphere
  double length = 0;                               ///< Cylinder: along local z
  std::shared_ptr<const TriangleMesh> mesh;        ///< Mesh: already scaled
  Pose pose = Pose::Identity();

  static Shape box(const Eigen::Vector3d& size, const Pose& pose);
  static Shape cylinder(double radius, double length, const Pose& pose);
  static Shape sphere(double radius, const Pose& pose);
};

/// Name of a shape kind ("box", "cylinder", "sphere", "mesh").
const char* to_string(Shape::Kind k);

/// Axis-aligned bounds of a shape in its owner's frame.
void shape_bounds(const Shape& s, Eigen::Vector3d& lo, Eigen::Vector3d& hi);

/// Loads a mesh file (STL, OBJ, DAE, PLY, ... through assimp), merges every
/// sub-mesh into one, applies `scale`. Throws std::runtime_error with assimp's
/// reason when the file cannot be read or holds no triangles.
std::shared_ptr<const TriangleMesh> load_mesh(const std::string& path,
                                              const Eigen::Vector3d& scale);

}  // namespace teamgrasp::formats
