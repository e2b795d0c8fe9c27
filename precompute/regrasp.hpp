#pragma once
/// \file Regrasp graphs: for every assembly that a later operation consumes,
/// its stable placements on the floor and which grasps one robot can take or
/// leave with the assembly resting in each placement.
///
/// The graph is bipartite (grasp nodes, placement hubs): grasps g and h are
/// joined by an edge through placement p exactly when both list p — a robot
/// sets the assembly down in p holding g, moves its base if it must, and picks
/// it up again with h. Stored as CSR from each grasp to its placements, with a
/// witness configuration per incidence; this holds every edge of the
/// per-placement cliques without writing them out.
#include <cstdint>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::precompute {

/// A stable resting pose of an assembly on the floor.
struct Placement {
  formats::Pose pose = formats::Pose::Identity();  ///< assembly frame in the world
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(); ///< outward normal of the face on the floor (assembly frame)
  double stability = 0;                            ///< distance (m) from the centre of mass's projection to the face's edge
};

/// Centre of mass of placed parts: each part's mass (or its volume when no
/// mass is given) at the volume-weighted centre of its shapes.
Eigen::Vector3d centre_of_mass(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts);

/// Hull sizes of one stable_placements call (progress lines, benchmarks).
struct HullStats {
  std::size_t points = 0;         ///< distinct input points (vertices of the tessellated shapes)
  std::size_t hull_vertices = 0;  ///< Qhull's vertices
  std::size_t hull_facets = 0;    ///< Qhull's facets (already merged where coplanar within round-off)
  std::size_t faces = 0;          ///< faces after merging coplanar facets
  bool degenerate = false;        ///< fewer than 4 points, or all within round-off of one plane
  std::size_t placements = 0;     ///< stable placements kept
};

/// A face of a convex hull: outward unit normal, plane n . x = offset, and the
/// indices of the input points on it (within 1e-6 m of the plane).
struct HullFace {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double offset = 0;
  std::vector<std::size_t> points;
  std::size_t facets = 0;  ///< Qhull facets merged into this face
};

/// The points whose hull stable_placements takes: every vertex of the parts'
/// (circumscribing) tessellations in the assembly frame, deduplicated at 1e-8 m.
std::vector<Eigen::Vector3d> hull_input_points(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts);

/// Faces of the convex hull of `pts` with Qhull (O(n log n)); neighbouring
/// facets whose vertices lie within 1e-6 m of one plane are one face. The
/// order is deterministic for the same input. Flat or collinear input (or
/// fewer than 4 points) has no faces (stats->degenerate); any other Qhull
/// failure throws std::runtime_error quoting Qhull's message.
std::vector<HullFace> convex_hull_faces(const std::vector<Eigen::Vector3d>& pts, HullStats* stats = nullptr);

/// The 2-D cross product (a - o) x (b - o).
double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b);
/// Counter-clockwise convex hull of 2-D points (Andrew's monotone chain),
/// collinear points dropped.
std::vector<Eigen::Vector2d> hull2(std::vector<Eigen::Vector2d> p);

/// Faces of the convex hull of the parts on which the assembly rests with its
/// centre of mass's projection at least `margin` inside the face; the pose puts
/// the face on z = 0 with the centre of mass above `station` (x, y). Sorted by
/// stability (most stable first), ties by normal. A flat assembly has none.
std::vector<Placement> stable_placements(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts,
                                         const Eigen::Vector2d& station, double margin = 0.002,
                                         HullStats* stats = nullptr);

struct RegraspGraph {
  int producer = -1;                       ///< operation whose output this is
  std::vector<Placement> placements;
  std::vector<std::uint32_t> node_grasp;   ///< global grasp id of each node (sorted)
  std::vector<std::uint32_t> node_first;   ///< CSR: incidences of node n are [node_first[n], node_first[n+1])
  std::vector<std::uint32_t> inc_placement;
  std::vector<double> inc_witness;         ///< per incidence: base x, y, yaw, then joint_stride joints (the grasp type's dof, zero-padded)
  std::vector<std::uint32_t> component;    ///< per node; UINT32_MAX for a node no placement reaches
  std::uint32_t components = 0;            ///< among reachable nodes
  std::uint32_t unreachable = 0;           ///< nodes with no placement
  std::uint64_t edges = 0;                 ///< grasp pairs sharing a placement
  double seconds = 0;
};

struct RegraspOptions {
  std::size_t max_attempts = 192;  ///< base poses tried per (grasp, placement)
  double com_margin = 0.002;       ///< m
};

/// One graph per consumed assembly, nodes = the grasps that the cache's values
/// use on that assembly (in the producing operation or in its consumer) whose
/// robot type may hold the whole assembly (payload); each witness uses the
/// model of its grasp's type.
std::vector<RegraspGraph> build_regrasp_graphs(const formats::Problem& pb, const PrecomputeResult& res,
                                               const PrecomputeOptions& opt, const RegraspOptions& ropt = {});
/// The graphs of the transfers t with which[t] != 0 (one entry per transfer;
/// the others are left empty, producer -1). A graph reads the values of its
/// producer's variables and of its consumer's input only.
std::vector<RegraspGraph> build_regrasp_graphs(const formats::Problem& pb, const PrecomputeResult& res,
                                               const PrecomputeOptions& opt, const std::vector<char>& which,
                                               const RegraspOptions& ropt = {});

}  // namespace teamgrasp::precompute
