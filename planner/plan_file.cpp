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
  using namespace formats::cache;
  // A cache that does not hold together is bad input (formats::CacheError,
  // exit 2), never an internal error: the reader validated it, and what it
  // did not cover is checked here.
  r.require_valid();
  const formats::cache::Names names = r.names();
  const auto& parts = names.parts;
  const auto& outputs = names.outputs;
  const auto vars = r.array<VariableRecord>(Section::Variables);
  const auto vpart = r.array<std::uint32_t>(Section::ValuePart);
  const auto vgrasp = r.array<std::uint32_t>(Section::ValueGrasp);
  const auto base = r.array<double>(Section::ValueBase);
  const auto vjoints = r.array<double>(Section::ValueJoints);
  const auto vopen = r.array<double>(Section::ValueOpening);
  const auto gpose = r.array<double>(Section::GraspPose);
  const auto gwidth = r.array<double>(Section::GraspWidth);
  const std::size_t N = vpart.size();
  std::vector<std::vector<std::string>> joints(csp.type_count());
  if (names.joints.size() != static_cast<std::size_t>(csp.type_count()))
    throw formats::CacheError(r.path() + ": section names holds the joints of " + std::to_string(names.joints.size()) +
                              " robot types, not " + std::to_string(csp.type_count()));
  for (int t = 0; t < csp.type_count(); ++t) joints[t] = names.joints[t];
  std::size_t stride = 0;
  for (const auto& j : joints) stride = std::max(stride, j.size());
  if (!r.meta("joint_stride").empty()) stride = static_cast<std::size_t>(std::stoul(r.meta("joint_stride")));  // validated: 0..64
  auto fail = [&](const std::string& what) -> bool { throw formats::CacheError(r.path() + ": " + what); };
  if (base.size() != 3 * N || vjoints.size() != N * stride || vopen.size() != N || gwidth.size() * 12 != gpose.size())
    return fail("value or grasp arrays of inconsistent sizes");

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
      if (g >= N || vpart[g] >= parts.size() || vgrasp[g] >= gwidth.size()) return fail("value beyond the arrays");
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
      in.part = parts[vpart[g]];
      in.grasp = vgrasp[g];
      in.grasp_pose = pose12(&gpose[12 * vgrasp[g]]);
      in.width = gwidth[vgrasp[g]];
      in.base[0] = base[g];
      in.base[1] = base[N + g];
      in.base[2] = base[2 * N + g];
      for (std::size_t d = 0; d < joints[type].size() && d < stride; ++d)
        in.joints.emplace_back(joints[type][d], vjoints[g * stride + d]);
      in.opening = vopen[g];
      po.inputs.push_back(std::move(in));
    }
    f.operations.push_back(std::move(po));
  }
  for (const auto& t : plan.transfers) {
    const int p = csp.variable(t.source).operation, c = csp.variable(t.consumer).operation;
    const std::size_t g = value_of(t.source);
    f.transfers.push_back({outputs.at(p), csp.operation(p).name, csp.operation(c).name, csp.variable(t.source).name,
                           csp.variable(t.consumer).name, parts.at(vpart[g]), team_index(ra.robot_of[t.source]), vgrasp[g],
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
    rg.to_grasp = vgrasp[value_of(c)];
    rg.robot_after = team_index(ra.robot_of[c]);
    const auto graph = RegraspGraphView::find(r, static_cast<std::uint32_t>(p));
    std::optional<std::vector<RegraspStep>> best;
    int best_src = -1;
    if (graph)
      for (int k = 0; k < csp.operation(p).variable_count; ++k) {
        const int s = csp.operation(p).first_variable + k;
        const std::uint32_t from = vgrasp[value_of(s)];
        auto path = graph->path(from, static_cast<std::uint32_t>(rg.to_grasp));
        if (path && (!best || path->size() < best->size())) {
          best = std::move(path);
          best_src = s;
        }
      }
    if (best) {
      rg.feasible = true;
      rg.robot_before = team_index(ra.robot_of[best_src]);
      rg.from_grasp = vgrasp[value_of(best_src)];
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
