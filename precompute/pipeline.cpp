#include "precompute/pipeline.hpp"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "precompute/collision.hpp"
#include "precompute/ik.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/reach.hpp"

namespace teamgrasp::precompute {

using Clock = std::chrono::steady_clock;
using formats::Pose;

Resolution parse_resolution(const std::string& s) {
  if (s == "coarse") return Resolution::Coarse;
  if (s == "default") return Resolution::Default;
  if (s == "fine") return Resolution::Fine;
  throw std::invalid_argument("resolution must be coarse, default or fine, got \"" + s + "\"");
}

const char* to_string(Resolution r) {
  switch (r) {
    case Resolution::Coarse: return "coarse";
    case Resolution::Default: return "default";
    case Resolution::Fine: return "fine";
  }
  return "?";
}

EffectiveSampling effective_sampling(const formats::Problem& pb, const PrecomputeOptions& opt) {
  const auto& s = pb.sampling;
  EffectiveSampling e{s.grasp_spacing, s.approach_step_deg, s.base_spacing, s.base_yaw_step_deg,
                      s.friction_coefficient, 2000, 0.02};
  switch (opt.resolution) {
    case Resolution::Coarse:
      e.grasp_spacing *= 2.5;
      e.approach_step_deg *= 2;
      e.base_spacing *= 2;
      e.base_yaw_step_deg *= 2;
      e.cap_per_variable = 120;
      e.env_resolution = 0.04;
      break;
    case Resolution::Default: break;
    case Resolution::Fine:
      e.grasp_spacing *= 0.5;
      e.approach_step_deg *= 0.5;
      e.base_spacing *= 0.5;
      e.base_yaw_step_deg *= 0.5;
      e.cap_per_variable = 6000;
      e.env_resolution = 0.01;
      break;
  }
  if (opt.cap_per_variable > 0) e.cap_per_variable = opt.cap_per_variable;
  if (opt.env_resolution > 0) e.env_resolution = opt.env_resolution;
  return e;
}

namespace {

// SplitMix64: a stateless hash for per-item seeds (independent of thread count).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
std::uint64_t seed_of(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) { return mix(mix(mix(a) ^ b) ^ c); }

// Base poses tried per grasp at most (a vertical approach has a 3-D family).
constexpr std::size_t kMaxAttempts = 1024;

struct GraspRef {
  int part;          // problem part index
  int local;         // index in that part's grasp list
  Pose part_world;   // world pose of the part during the operation
};

struct GraspOutcome {
  std::vector<FoundValue> values;
  VariableStats counts;  // only the per-stage counters
};

}  // namespace

void workspace_bounds(const formats::Problem& pb, double reach, double margin, Eigen::Vector2d& lo,
                      Eigen::Vector2d& hi) {
  lo = Eigen::Vector2d(1e300, 1e300);
  hi = Eigen::Vector2d(-1e300, -1e300);
  for (const auto& op : pb.operations) {
    lo = lo.cwiseMin(op.pose.translation().head<2>());
    hi = hi.cwiseMax(op.pose.translation().head<2>());
  }
  const double m = reach + 0.5 + margin;
  lo -= Eigen::Vector2d::Constant(m);
  hi += Eigen::Vector2d::Constant(m);
}

PrecomputeResult run_precompute(const formats::Problem& pb, const PrecomputeOptions& opt) {
  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };

  PrecomputeResult res;
  res.sampling = effective_sampling(pb, opt);
  const auto& es = res.sampling;
  const auto& robot = pb.robot;
  res.dof = robot.dof();

  // ---- grasps per part ---------------------------------------------------
  auto t0 = Clock::now();
  const GripperModel gripper = make_gripper_model(robot, opt.pad_tolerance);
  GraspOptions go;
  go.spacing = es.grasp_spacing;
  go.approach_step_deg = es.approach_step_deg;
  go.friction = es.friction;
  go.opening_min = robot.opening_min;
  go.opening_max = robot.opening_max;
  res.grasp_offset.push_back(0);
  for (const auto& part : pb.parts) {
    GraspStats gs;
    res.grasps.push_back(find_grasps(part, gripper, go, &gs));
    res.grasp_stats.push_back(gs);
    res.grasp_offset.push_back(res.grasp_offset.back() + static_cast<std::uint32_t>(res.grasps.back().size()));
    std::ostringstream os;
    os << "grasps  " << part.name << ": " << gs.samples << " samples, " << gs.antipodal << " antipodal, "
       << gs.kept << " grasps";
    say(os.str());
  }
  res.grasp_seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  // ---- shared geometry -----------------------------------------------------
  t0 = Clock::now();
  const WholeBodyIk ik(robot, IkOptions{opt.position_tolerance, opt.rotation_tolerance, 50, 8});
  const RobotShapes shapes = make_robot_shapes(robot);
  Eigen::Vector2d lo, hi;
  workspace_bounds(pb, ik.reach(), opt.workspace_margin, lo, hi);
  const EnvironmentMap env(pb, es.env_resolution, lo, hi);
  std::vector<std::unique_ptr<PartsScene>> scenes;
  for (std::size_t o = 0; o < pb.operations.size(); ++o)
    scenes.push_back(std::make_unique<PartsScene>(pb, static_cast<int>(o)));

  // A fixed priority order of the grasps of each part, shared by every
  // operation, so that the grasps tried for a transfer's two ends coincide.
  std::vector<std::vector<int>> order(pb.parts.size());
  for (std::size_t p = 0; p < pb.parts.size(); ++p) {
    order[p].resize(res.grasps[p].size());
    std::iota(order[p].begin(), order[p].end(), 0);
    std::mt19937_64 rng(seed_of(opt.seed, 0x9a5b, p));
    std::shuffle(order[p].begin(), order[p].end(), rng);
  }

  const double yaw_step = es.base_yaw_step_deg * M_PI / 180.0;
  const ReachContext ctx{robot, ik, shapes, gripper, env, lo, hi, es.base_spacing, yaw_step, opt.pad_tolerance};
  const int dof = robot.dof();
  for (std::size_t vi = 0; vi < pb.variables.size(); ++vi) {
    const auto tv = Clock::now();
    const auto& var = pb.variables[vi];
    const auto& op = pb.operations[var.operation];
    VariableStats vs;
    // Grasps of every part of the input, parts interleaved round-robin.
    std::vector<GraspRef> refs;
    {
      const auto placed = pb.input_parts(var.operation, var.input);
      std::size_t longest = 0;
      for (const auto& pp : placed) longest = std::max(longest, order[pp.part].size());
      for (std::size_t k = 0; k < longest; ++k)
        for (const auto& pp : placed)
          if (k < order[pp.part].size()) refs.push_back({pp.part, order[pp.part][k], op.pose * pp.pose});
    }
    vs.grasps = refs.size();
    const int cap = es.cap_per_variable;
    // Few grasps (screws): more configurations per grasp, so that the variable
    // still reaches its cap; many grasps: a few each, for diversity.
    const int quota = std::clamp(static_cast<int>(std::ceil(3.0 * cap / std::max<std::size_t>(refs.size(), 1))), 2, 64);

    // One grasp: try its base poses in a seeded order until `quota` values.
    auto process = [&](std::size_t gi, int quota, std::size_t max_attempts, GraspOutcome& g) {
      g = GraspOutcome{};
      const GraspRef& ref = refs[gi];
      const Grasp& grasp = res.grasps[ref.part][ref.local];
      const Pose tool_world = ref.part_world * grasp.pose;
      const std::uint32_t gid = res.grasp_offset[ref.part] + static_cast<std::uint32_t>(ref.local);
      const PartsScene& scene = *scenes[var.operation];
      // The gripper alone must be free of the operation's parts (a cheap
      // subset of the full check): otherwise no configuration is.
      if (gripper_blocked(ctx, scene, ref.part, grasp.width, tool_world)) {
        g.counts.gripper_blocked = 1;
        return;
      }
      reach_grasp(ctx, scene, ref.part, grasp.width, tool_world, quota, max_attempts, seed_of(opt.seed, vi + 1, gid),
                  g.counts, g.values);
    };

    // Pass 1: blocks of grasps in priority order until `cap` grasps are usable.
    std::vector<GraspOutcome> outcomes;
    std::size_t productive = 0;
    const std::size_t block = 256;
    for (std::size_t begin = 0; begin < refs.size() && productive < static_cast<std::size_t>(cap); begin += block) {
      const std::size_t end = std::min(refs.size(), begin + block);
      outcomes.resize(end);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t gi = r.begin(); gi != r.end(); ++gi) process(gi, quota, kMaxAttempts, outcomes[gi]);
      });
      for (std::size_t gi = begin; gi < end; ++gi) productive += !outcomes[gi].values.empty();
      say("values  " + pb.variables[vi].name + ": " + std::to_string(end) + "/" + std::to_string(refs.size()) +
          " grasps, " + std::to_string(productive) + " usable");
    }
    // Pass 2: too few values and grasps that met their quota: ask those for
    // more configurations (more base poses per grasp), from scratch.
    std::size_t total_values = 0, saturated = 0;
    for (const auto& g : outcomes) {
      total_values += g.values.size();
      saturated += static_cast<int>(g.values.size()) >= quota;
    }
    if (total_values < static_cast<std::size_t>(cap) && saturated > 0) {
      const int quota2 = std::clamp(static_cast<int>(std::ceil(2.0 * (cap - total_values) / saturated)) + quota, quota, 512);
      std::vector<std::size_t> again;
      for (std::size_t gi = 0; gi < outcomes.size(); ++gi)
        if (static_cast<int>(outcomes[gi].values.size()) >= quota) again.push_back(gi);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, again.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) process(again[k], quota2, 8 * kMaxAttempts, outcomes[again[k]]);
      });
      say("values  " + pb.variables[vi].name + ": second pass over " + std::to_string(again.size()) + " grasps");
    }
    int max_rank = 0;
    for (const auto& g : outcomes) {
      max_rank = std::max(max_rank, static_cast<int>(g.values.size()));
      vs.grasps_tried += 1;
      vs.gripper_blocked += g.counts.gripper_blocked;
      vs.base_candidates += g.counts.base_candidates;
      vs.ik_solutions += g.counts.ik_solutions;
      vs.after_workspace += g.counts.after_workspace;
      vs.after_self += g.counts.after_self;
      vs.after_parts += g.counts.after_parts;
      vs.after_environment += g.counts.after_environment;
      vs.refined += g.counts.refined;
    }

    if (vs.refined == 0) {
      std::string stage;
      if (vs.grasps == 0) stage = "no grasp (no antipodal grasp fits the gripper on the input's parts)";
      else if (vs.ik_solutions == 0) stage = "no reachable base pose (no IK solution for any grasp)";
      else if (vs.after_workspace == 0) stage = "every base pose outside the workspace";
      else if (vs.after_self == 0) stage = "all filtered by self-collision";
      else if (vs.after_parts == 0) stage = "all filtered by parts (every configuration touches a part)";
      else if (vs.after_environment == 0) stage = "all filtered by environment";
      else stage = "no configuration within the IK tolerance after refinement";
      throw NoValuesError("operation \"" + op.name + "\", input \"" + op.inputs[var.input] + "\": no value: " + stage);
    }

    // Stratified cap: the first value of every grasp in priority order, then
    // the second, ... until the cap; stored sorted by (grasp id, rank).
    struct Pick {
      std::uint32_t gid;
      int rank;
      std::size_t outcome;
    };
    std::vector<Pick> picks;
    for (int rank = 0; rank < max_rank && static_cast<int>(picks.size()) < cap; ++rank)
      for (std::size_t k = 0; k < outcomes.size() && static_cast<int>(picks.size()) < cap; ++k)
        if (rank < static_cast<int>(outcomes[k].values.size())) {
          const GraspRef& ref = refs[k];
          picks.push_back({res.grasp_offset[ref.part] + static_cast<std::uint32_t>(ref.local), rank, k});
        }
    std::sort(picks.begin(), picks.end(),
              [](const Pick& a, const Pick& b) { return a.gid != b.gid ? a.gid < b.gid : a.rank < b.rank; });
    VariableValues vals;
    for (const auto& pk : picks) {
      const GraspRef& ref = refs[pk.outcome];
      const Grasp& grasp = res.grasps[ref.part][ref.local];
      const FoundValue& fv = outcomes[pk.outcome].values[pk.rank];
      vals.part.push_back(static_cast<std::uint32_t>(ref.part));
      vals.grasp.push_back(pk.gid);
      vals.x.push_back(fv.base.x);
      vals.y.push_back(fv.base.y);
      vals.yaw.push_back(fv.base.yaw);
      for (int k = 0; k < dof; ++k) vals.joints.push_back(fv.q[k]);
      vals.opening.push_back(grasp.width);
      vals.quality.push_back(grasp.quality);
    }
    vs.kept = vals.size();
    vs.seconds = std::chrono::duration<double>(Clock::now() - tv).count();
    res.values.push_back(std::move(vals));
    res.stats.push_back(vs);
  }
  res.values_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

}  // namespace teamgrasp::precompute
