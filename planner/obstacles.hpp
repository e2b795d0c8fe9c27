#pragma once
/// \file Obstacle boxes put into the work cell after the precompute: which
/// values they touch, from the cache's Geometry and ValueBoxes sections
/// (formats/cell_geometry.hpp) alone, so that the online planner loads no
/// geometry library. A value touches a box when its robot's collision hulls
/// (at the value's configuration) or the parts of its variable's input (at
/// the operation) overlap the box or lie within kObstacleMargin of it: every
/// shape is enclosed (cylinders and spheres circumscribed), so a value kept
/// is free of the box on the true shapes.
#include <array>
#include <optional>
#include <vector>

#include "formats/cache.hpp"
#include "formats/cache_view.hpp"
#include "formats/cell_geometry.hpp"
#include "planner/bitset.hpp"
#include "planner/csp.hpp"

namespace teamgrasp::planner {

/// A box: full sizes (m) and pose (x, y, z, roll, pitch, yaw), as /environment/boxes.
struct ObstacleBox {
  std::array<double, 3> size{0, 0, 0};
  std::array<double, 6> pose{0, 0, 0, 0, 0, 0};
};

/// Distance (m) under which a shape counts as touching a box.
inline constexpr double kObstacleMargin = 1e-6;

/// Whether the convex hull of `points` (x, y, z each) and the box overlap or
/// lie within `margin` of each other (GJK on the box's and the points' support
/// functions; a case it cannot settle counts as touching).
bool box_touches_hull(const ObstacleBox& box, const double* points, std::size_t count, double margin = kObstacleMargin);

class CellGeometry {
 public:
  /// The cache's geometry, or nullopt when it has none. `csp` is the cache's
  /// own (unrestricted) CSP; the view must outlive the result. Throws CacheError.
  static std::optional<CellGeometry> from_cache(const formats::CacheView& view, const Csp& csp);

  /// Per variable of the cache, over its cache values: set where the value
  /// touches one of the boxes.
  std::vector<Bitset> touching(const std::vector<ObstacleBox>& boxes) const;

 private:
  const formats::cell::Geometry* geo_ = nullptr;  // the view's
  struct Var {
    std::uint64_t first = 0, count = 0;
    const std::uint32_t* type = nullptr;
  };
  std::vector<Var> vars_;
  // Per type and hull: the link-frame box of its vertices (centre, half
  // extents), tested against a box before the hull's vertices are.
  struct HullBox {
    std::array<double, 3> c, h;
  };
  std::vector<std::vector<HullBox>> hull_boxes_;
  // Per part: the part-frame box of its triangles, tested under each
  // placement before the triangles are.
  std::vector<HullBox> part_boxes_;
  // Per type and hull: the joints (in order) that must be stepped through
  // before the hull's link has its pose (hulls come in link order).
  std::vector<std::vector<std::size_t>> hull_joint_end_;
  const formats::CacheView* view_ = nullptr;
  const float* boxes_ = nullptr;
};

}  // namespace teamgrasp::planner
