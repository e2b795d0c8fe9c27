#pragma once
/// \file The convex hull of a 3-D point set, by Qhull (Debian's libqhull-dev,
/// reentrant): the project's one hull. Its facets feed the stable placements
/// (precompute/regrasp.cpp) and, triangulated, the hull meshes of parts that
/// ask for one and of robot links (convex_hull_mesh, formats/mesh.hpp).
#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace teamgrasp::formats {

struct ConvexHull {
  struct Facet {
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< outward unit normal
    double offset = 0;                                 ///< normal . x = offset on the facet's plane
    std::vector<std::size_t> vertices;                 ///< indices of input points
    std::vector<std::size_t> neighbours;               ///< indices of facets sharing a ridge
  };
  std::vector<Facet> facets;  ///< Qhull's order, deterministic for the same input
  std::size_t vertex_count = 0;
  /// Fewer than 4 points, or all within round-off of one plane or line: no
  /// solid (and no facets).
  bool degenerate = false;
};

/// Qhull's hull of `points` with its default options in 3-D (facets
/// coplanar within round-off merged); `triangulated` splits every facet into
/// triangles (option Qt) with the same plane. Throws std::runtime_error
/// quoting Qhull's message when it fails on input that is not degenerate.
ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points, bool triangulated = false);

}  // namespace teamgrasp::formats
