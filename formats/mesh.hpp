#pragma once
/// \file Checks and safe repairs of part meshes, and the convex hull of a
/// point set as a mesh (Qhull's, formats/convex_hull.hpp).
///
/// A part's mesh must be closed (the inside test depends on it): after
/// merging vertices at the same position, every edge is shared by exactly two
/// triangles that traverse it in opposite directions.
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "formats/geometry.hpp"

namespace teamgrasp::formats {

/// What mesh_repair did and what it found.
struct MeshReport {
  std::size_t merged_vertices = 0;       ///< vertices merged into another at the same position
  std::size_t degenerate_triangles = 0;  ///< zero-area triangles dropped
  std::size_t duplicate_triangles = 0;   ///< triangles dropped because another has the same three vertices
  bool flipped = false;                  ///< every triangle reversed (closed mesh that faced inwards)
  std::size_t boundary_edges = 0;        ///< edges used by one triangle
  std::size_t nonmanifold_edges = 0;     ///< edges used by three triangles or more
  std::size_t inconsistent_edges = 0;    ///< edges two triangles traverse in the same direction
  double extent = 0;                     ///< largest side of the axis-aligned bounding box (m)

  bool closed() const { return boundary_edges == 0 && nonmanifold_edges == 0 && inconsistent_edges == 0; }
  /// The repairs as text, one item each ("merged 12 duplicate vertices", ...); empty when none.
  std::vector<std::string> repairs() const;
  /// Why the mesh is not closed ("3 boundary edges (used by one triangle), ..."); "" when closed.
  std::string defects() const;
};

/// Merges vertices at the same position (to 1e-6 of the mesh's size), drops
/// zero-area and repeated triangles, reverses every triangle when a closed
/// mesh encloses a negative volume, then classifies the edges. Keeps `source`.
std::shared_ptr<TriangleMesh> repair_mesh(const TriangleMesh& in, MeshReport& report);

/// Convex hull of the points as a closed, outward-oriented triangle mesh
/// (Qhull's facets triangulated). Throws std::runtime_error when the points
/// span less than three dimensions.
std::shared_ptr<TriangleMesh> convex_hull_mesh(const std::vector<Eigen::Vector3d>& points);

/// Signed volume enclosed by a closed mesh (positive when it faces outwards).
double signed_volume(const TriangleMesh& m);

}  // namespace teamgrasp::formats
