#include "planner/plan_file.hpp"

#include <optional>
#include <sstream>

#include "planner/regrasp_path.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

namespace {

formats::Pose pose12(const double* P) {
  formats::Pose p = formats::Pose::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.linear()(i, j) = P[3 * i + j];
  p.translation() = Eigen::Vector3d(P[9], P[10], P[11]);
  return p;
}

}  // namespace

bool make_plan_file(const formats::CacheReader& r, const Csp& csp, const PlanResult& res, const std::string& algorithm,
                    std::uint64_t seed, formats::PlanFile& f, std::string& error) {
  return make_plan_file(formats::CacheView(r), csp, res, algorithm, seed, f, error);
}

bool make_plan_file(const formats::CacheView& view, const Csp& csp, const PlanResult& res, const std::string& algorithm,
                    std::uint64_t seed, formats::PlanFile& f, std::string& error) {
  // A cache that does not hold together is bad input (formats::CacheError,
  // exit 2), never an internal error: the view checked every array against
  // the others, and what it could not (the CSP is another's) is checked here.
  const formats::CacheReader& r = view.reader();
  const auto& names = view.names();
  const auto& parts = names.parts;
  const auto& outputs = names.outputs;
  const auto vars = view.variables();
  const std::size_t N = view.value_count();
  const std::size_t stride = view.joint_stride();
  const auto& joints = names.joints;
  auto fail = [&](const std::string& what) -> bool { throw formats::CacheError(r.path() + ": " + what); };
  if (static_cast<std::size_t>(csp.type_count()) != view.team().size() || static_cast<std::size_t>(csp.variable_count()) != vars.size())
    return fail("the CSP is not this cache's");

  f = formats::PlanFile{};
  f.cache = r.path();
  f.problem = r.meta("problem");
  f.input_hash = formats::hex64(r.header().input_hash);
  f.hash_parameters = r.meta("hash_parameters");
  f.algorithm = algorithm;
  f.seed = seed;
  f.status = to_string(res.status);
  f.reason = res.reason;
  f.time_to_first_s = res.time_to_first;
  f.time_to_best_s = res.time_to_best;
  f.total_s = res.total;
  f.nodes = res.stats.nodes;
  f.steps = res.stats.steps;
  f.termination = res.termination;
  for (const auto& t : res.threads)
    f.threads.push_back({t.algorithm, t.termination, t.seconds, t.stats.nodes, t.stats.steps, t.stats.searches,
                         t.stats.subproblems});
  for (const auto& imp : res.trace) f.improvements.push_back({imp.seconds, imp.regrasps, imp.transfers, imp.algorithm});
  if (res.time_to_first < 0 || res.status == PlanStatus::Infeasible || res.status == PlanStatus::NoPlan) return true;
  const Plan& plan = res.plan;
  RobotAssignment ra;
  if (!assign_robots(csp, plan, ra, &error)) return false;
  f.has_plan = true;
  f.regrasps = plan.regrasps;
  // Robots by their index in the cache's team (the problem's), which skips
  // the unavailable ones of a restricted CSP.
  for (int i = 0; i < csp.team_size(); ++i) {
    const RobotId id = robot_id(csp, i);
    f.robots.push_back({id.cache_index, id.name, csp.team_type(id.type).name, id.type, id.index});
  }
  auto name_of = [&](int robot) { return robot_id(csp, robot).name; };
  auto team_index = [&](int robot) { return robot_id(csp, robot).cache_index; };
  // The cache's index of a variable's value (the CSP may hold fewer values).
  auto value_of = [&](int v) -> std::size_t {
    return vars[v].first_value + csp.cache_value(v, static_cast<std::uint32_t>(plan.values[v]));
  };
  for (int o = 0; o < csp.operation_count(); ++o) {
    const auto& op = csp.operation(o);
    formats::PlanOperation po{op.name, o < static_cast<int>(outputs.size()) ? outputs[o] : "", {}};
    for (int k = 0; k < op.variable_count; ++k) {
      const int v = op.first_variable + k;
      if (plan.values[v] < 0 || static_cast<std::uint32_t>(plan.values[v]) >= csp.variable(v).size)
        return fail("value beyond the arrays");
      const std::size_t g = value_of(v);
      const int type = static_cast<int>(csp.variable(v).type[plan.values[v]]);
      if (g >= N || view.value_part(g) >= parts.size()) return fail("value beyond the arrays");
      const std::uint32_t grasp = view.value_grasp(g);
      const std::string name = csp.variable(v).name;
      formats::PlanInput in;
      // "operation/input": the operation's name may itself hold a '/'.
      in.input = name.compare(0, op.name.size() + 1, op.name + "/") == 0 ? name.substr(op.name.size() + 1)
                                                                         : name.substr(name.find('/') + 1);
      in.variable = name;
      in.robot = team_index(ra.robot_of[v]);
      in.robot_name = name_of(ra.robot_of[v]);
      in.robot_type = csp.team_type(type).name;
      in.value = csp.cache_value(v, static_cast<std::uint32_t>(plan.values[v]));
      in.part = parts[view.value_part(g)];
      in.grasp = grasp;
      in.grasp_pose = pose12(view.grasp_pose(grasp));
      in.width = view.grasp_width(grasp);
      in.base[0] = view.value_x(g);
      in.base[1] = view.value_y(g);
      in.base[2] = view.value_yaw(g);
      for (std::size_t d = 0; d < joints[type].size() && d < stride; ++d)
        in.joints.emplace_back(joints[type][d], view.value_joints(g)[d]);
      in.opening = view.value_opening(g);
      po.inputs.push_back(std::move(in));
    }
    f.operations.push_back(std::move(po));
  }
  for (const auto& t : plan.transfers) {
    const int p = csp.variable(t.source).operation, c = csp.variable(t.consumer).operation;
    const std::size_t g = value_of(t.source);
    f.transfers.push_back({outputs.at(p), csp.operation(p).name, csp.operation(c).name, csp.variable(t.source).name,
                           csp.variable(t.consumer).name, parts.at(view.value_part(g)), team_index(ra.robot_of[t.source]), view.value_grasp(g),
                           name_of(ra.robot_of[t.source])});
  }
  for (const auto& c : ra.carries) {
    formats::PlanCarry pc{team_index(c.robot), name_of(c.robot), outputs.at(c.from_operation), csp.operation(c.from_operation).name,
                          csp.operation(c.to_operation).name, {}};
    for (int m : c.through) pc.through.push_back(csp.operation(m).name);
    f.carrying.push_back(std::move(pc));
  }
  // Regrasps: the shortest sequence of set-downs in the regrasp graph from a
  // grasp of the producer's robots to the consumer's grasp.
  for (int c : csp.transfer_targets()) {
    bool transferred = false;
    for (const auto& t : plan.transfers) transferred = transferred || t.consumer == c;
    if (transferred) continue;
    const int p = csp.variable(c).producer;
    formats::PlanRegrasp rg;
    rg.assembly = outputs.at(p);
    rg.from_operation = csp.operation(p).name;
    rg.to_operation = csp.operation(csp.variable(c).operation).name;
    rg.to_grasp = view.value_grasp(value_of(c));
    rg.robot_after = team_index(ra.robot_of[c]);
    const auto graph = RegraspGraphView::find(view, static_cast<std::uint32_t>(p));
    std::optional<std::vector<RegraspStep>> best;
    int best_src = -1;
    if (graph)
      for (int k = 0; k < csp.operation(p).variable_count; ++k) {
        const int s = csp.operation(p).first_variable + k;
        const std::uint32_t from = view.value_grasp(value_of(s));
        auto path = graph->path(from, static_cast<std::uint32_t>(rg.to_grasp));
        if (path && (!best || path->size() < best->size())) {
          best = std::move(path);
          best_src = s;
        }
      }
    if (best) {
      rg.feasible = true;
      rg.robot_before = team_index(ra.robot_of[best_src]);
      rg.from_grasp = view.value_grasp(value_of(best_src));
      for (const auto& st : *best)
        rg.steps.push_back({st.placement, pose12(graph->placement_pose(st.placement)), st.release_grasp, st.pick_grasp});
    } else {
      rg.reason = graph ? "the regrasp graph joins none of the producer's grasps to the consumer's grasp"
                        : "the cache holds no regrasp graph for this assembly";
    }
    f.regrasp_steps.push_back(std::move(rg));
  }
  return true;
}

}  // namespace teamgrasp::planner
