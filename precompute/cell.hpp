#pragma once
/// \file The cache's Geometry and ValueBoxes sections from a problem and its
/// values (formats/cell_geometry.hpp): what the online planner tests obstacle
/// boxes against.
#include <cstdint>
#include <vector>

#include "formats/cell_geometry.hpp"
#include "formats/problem.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::precompute {

/// Each type's kinematic tree with every collision shape as the convex hull of
/// its enclosing polyhedron (tessellate: boxes exact, cylinders and spheres
/// circumscribed, meshes by their hull), and each variable's input parts at
/// its operation as triangles in the world.
formats::cell::Geometry make_cell_geometry(const formats::Problem& pb);
/// What make_cell_geometry would hold of the parts, counted, not made: the
/// parts' triangles and the placements of the variables' parts.
struct PartGeometryCounts {
  std::uint64_t triangles = 0, placements = 0;
};
PartGeometryCounts part_geometry_counts(const formats::Problem& pb);

/// f32[values][6]: each value's world bounds of its robot's hulls, in the
/// cache's value order (variables in order; `dof` is the joint stride).
std::vector<float> value_boxes(const formats::cell::Geometry& g, const std::vector<VariableValues>& values, std::uint32_t dof);

}  // namespace teamgrasp::precompute
