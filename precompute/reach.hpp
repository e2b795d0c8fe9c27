#pragma once
/// \file The search shared by the values of a variable and the regrasp graph:
/// whole-body configurations of one robot that hold a grasp at a given world
/// pose and pass every unary filter.
#include <cstdint>
#include <vector>

#include "precompute/collision.hpp"
#include "precompute/grasps.hpp"
#include "precompute/ik.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::precompute {

/// Everything the search reads; all of it immutable and shared between threads.
struct ReachContext {
  const formats::RobotModel& robot;
  const WholeBodyIk& ik;
  const RobotShapes& shapes;
  const GripperModel& gripper;
  const EnvironmentMap& env;
  Eigen::Vector2d lo, hi;  ///< workspace bounds of the base
  double base_spacing = 0.05, yaw_step = 0.17, pad_tolerance = 1e-3;
};

struct FoundValue {
  BasePose base;
  ArmConfig q{};
};

/// Whether the gripper alone, at `tool_world` with jaw width `width`, touches
/// the scene (the grasped part beyond the finger pads, any other part at all).
bool gripper_blocked(const ReachContext& ctx, const PartsScene& scene, int grasped_part, double width,
                     const formats::Pose& tool_world);

/// Tries base poses in a seeded order (at most `max_attempts`) until `quota`
/// configurations pass IK, the workspace, self-collision, the scene, the
/// environment and the Ceres refinement; appends them to `out` and adds the
/// per-stage counts to `counts`.
void reach_grasp(const ReachContext& ctx, const PartsScene& scene, int grasped_part, double width,
                 const formats::Pose& tool_world, int quota, std::size_t max_attempts, std::uint64_t seed,
                 VariableStats& counts, std::vector<FoundValue>& out);

}  // namespace teamgrasp::precompute
