#pragma once
/// \file Triangle scenes on Embree: ray casts, inside tests and exact
/// box-versus-triangle overlap queries (Embree's BVH as the broad phase, a
/// separating-axis test in double precision as the narrow phase).
///
/// A TriangleScene is immutable after construction; every query is safe to
/// call from several threads at once.
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "formats/geometry.hpp"
#include "precompute/obb.hpp"

namespace teamgrasp::precompute {

struct RayHit {
  bool hit = false;
  double t = 0;                 ///< distance along the (unit) direction
  int geometry = -1;            ///< index of the closed mesh that was hit
  int group = -1;               ///< caller's group of that mesh (e.g. a part index)
  Eigen::Vector3d normal;       ///< outward unit normal of the hit triangle
};

class TriangleScene {
 public:
  /// One closed mesh per entry (world or owner frame), each with a group id.
  /// Meshes must be closed and outward-oriented (tessellate() makes them so).
  TriangleScene(std::vector<formats::TriangleMesh> meshes, std::vector<int> groups);
  ~TriangleScene();
  TriangleScene(const TriangleScene&) = delete;
  TriangleScene& operator=(const TriangleScene&) = delete;

  /// First hit along origin + t * dir for t in (tnear, tfar); dir must be unit.
  RayHit intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double tnear = 0,
                   double tfar = 1e30) const;
  /// Whether p lies inside any of the closed meshes (per-mesh ray parity),
  /// mesh `skip_mesh` excepted.
  bool inside(const Eigen::Vector3d& p, int skip_mesh = -1) const;
  /// Whether the box overlaps any triangle or lies inside a mesh. Meshes of
  /// group `skip_group` are ignored; when `only_group` >= 0 only that group is tested.
  bool overlaps(const Obb& box, int skip_group = -1, int only_group = -1) const;

  std::size_t mesh_count() const { return meshes_.size(); }
  const formats::TriangleMesh& mesh(std::size_t i) const { return meshes_[i]; }
  int group(std::size_t i) const { return groups_[i]; }

 private:
  struct Impl;
  /// Per-mesh crossing parity of a fixed ray from p.
  std::vector<int> parity(const Eigen::Vector3d& p) const;
  std::vector<formats::TriangleMesh> meshes_;
  std::vector<int> groups_;
  std::vector<std::vector<Eigen::Vector3d>> normals_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teamgrasp::precompute
