#pragma once
/// \file Regrasp sequences from a cache's regrasp graphs: the fewest set-downs
/// that take an assembly from one grasp to another.
#include <cstdint>
#include <optional>
#include <vector>

#include "formats/cache.hpp"
#include "formats/cache_view.hpp"

namespace teamgrasp::planner {

struct RegraspStep {
  std::uint32_t placement = 0;     ///< index into the graph's placements
  std::uint32_t release_grasp = 0; ///< grasp held when setting the assembly down
  std::uint32_t pick_grasp = 0;    ///< grasp taken when picking it up
};

/// The regrasp graph of the output of `producer_operation`, read from a cache.
class RegraspGraphView {
 public:
  static std::optional<RegraspGraphView> find(const formats::CacheView& view, std::uint32_t producer_operation);
  static std::optional<RegraspGraphView> find(const formats::CacheReader& r, std::uint32_t producer_operation);
  /// Shortest sequence of set-downs from grasp `from` to grasp `to` (global
  /// ids); empty when from == to; nullopt when the graph holds no path (or one
  /// of the grasps is not a node).
  std::optional<std::vector<RegraspStep>> path(std::uint32_t from, std::uint32_t to) const;
  std::uint32_t placements() const { return rec_.placements; }
  /// Placement p's pose, 12 doubles (R row-major, t).
  const double* placement_pose(std::uint32_t p) const { return placements_ + 13 * p; }

 private:
  formats::cache::RegraspGraphRecord rec_{};
  const double* placements_ = nullptr;
  const std::uint32_t* node_grasp_ = nullptr;
  const std::uint32_t* node_first_ = nullptr;
  const std::uint32_t* inc_placement_ = nullptr;
};

}  // namespace teamgrasp::planner
