#include "precompute/reach.hpp"

#include <algorithm>
#include <random>

#include "precompute/kinematics.hpp"

namespace teamgrasp::precompute {

using formats::Pose;

bool gripper_blocked(const ReachContext& ctx, const PartsScene& scene, int grasped_part, double width,
                     const Pose& tool_world) {
  for (const auto& b : ctx.gripper.palm)
    if (scene.scene().overlaps(b.transformed(tool_world))) return true;
  const auto fingers = ctx.gripper.fingers_at(width);
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    const Obb w = fingers[f].transformed(tool_world);
    const Eigen::Vector3d closing = -(tool_world.linear() * ctx.gripper.finger_axis[f]);
    Obb forbidden;
    if (scene.scene().overlaps(w, grasped_part) ||
        (pad_forbidden(w, closing, ctx.pad_tolerance, forbidden) && scene.scene().overlaps(forbidden, -1, grasped_part)))
      return true;
  }
  return false;
}

void reach_grasp(const ReachContext& ctx, const PartsScene& scene, int grasped_part, double width,
                 const Pose& tool_world, int quota, std::size_t max_attempts, std::uint64_t seed,
                 VariableStats& counts, std::vector<FoundValue>& out) {
  thread_local std::vector<BasePose> bases;
  thread_local std::vector<ArmConfig> sols;
  thread_local std::vector<Obb> placed;
  ctx.ik.base_candidates(tool_world, ctx.base_spacing, ctx.yaw_step, bases);
  std::mt19937_64 rng(seed);
  std::shuffle(bases.begin(), bases.end(), rng);
  const std::size_t attempts = std::min(bases.size(), max_attempts);
  int found = 0;
  for (std::size_t bi = 0; bi < attempts && found < quota; ++bi) {
    const BasePose& b = bases[bi];
    ++counts.base_candidates;
    const Pose in_base = formats::planar_pose(b.x, b.y, b.yaw).inverse() * tool_world;
    sols.clear();
    const std::uint64_t stream = rng();
    if (!ctx.ik.may_reach(in_base)) {
      ++counts.ik_skipped;
      continue;
    }
    ++counts.ik_solves;
    ctx.ik.solve_arm(in_base, sols, stream, false);
    for (auto& q : sols) {
      if (found >= quota) break;
      ++counts.ik_solutions;
      if (b.x < ctx.lo.x() || b.x > ctx.hi.x() || b.y < ctx.lo.y() || b.y > ctx.hi.y()) continue;
      ++counts.after_workspace;
      ctx.shapes.place(link_poses(ctx.robot, b.x, b.y, b.yaw, q.data(), width), placed);
      if (ctx.shapes.self_collides(placed)) continue;
      ++counts.after_self;
      if (scene.collides(ctx.shapes, placed, grasped_part, ctx.pad_tolerance)) continue;
      ++counts.after_parts;
      if (ctx.env.collides(ctx.shapes, placed)) continue;
      ++counts.after_environment;
      BasePose rb = b;
      double pe, re;
      if (!ctx.ik.refine(tool_world, rb, q.data(), false, &pe, &re)) continue;
      ++counts.refined;
      out.push_back({rb, q});
      ++found;
    }
  }
}

}  // namespace teamgrasp::precompute
