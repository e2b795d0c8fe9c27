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

/// Faces of the convex hull of the parts on which the assembly rests with its
/// centre of mass's projection at least `margin` inside the face; the pose puts
/// the face on z = 0 with the centre of mass above `station` (x, y).
std::vector<Placement> stable_placements(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts,
                                         const Eigen::Vector2d& station, double margin = 0.002);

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

}  // namespace teamgrasp::precompute
