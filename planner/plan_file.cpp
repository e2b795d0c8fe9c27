#include "planner/plan_file.hpp"

#include <optional>
#include <span>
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

// The search's summary: the cache, the run's settings and its statistics.
void write_summary(const formats::CacheReader& r, const PlanResult& res, const std::string& algorithm,
                   std::uint64_t seed, formats::PlanFile& f) {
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
}

// The plan's part of a plan file, read from the cache's value arrays: the
// robots, the operations' inputs, the transfers, the carrying robots and the
// regrasps. A value beyond the arrays throws formats::CacheError.
class PlanWriter {
 public:
  PlanWriter(const formats::CacheView& view, const Csp& csp, const Plan& plan, const RobotAssignment& ra,
             formats::PlanFile& f)
      : view_(view), csp_(csp), plan_(plan), ra_(ra), f_(f), names_(view.names()), vars_(view.variables()) {}

  // Robots by their index in the cache's team (the problem's), which skips
  // the unavailable ones of a restricted CSP.
  void robots() {
    for (int i = 0; i < csp_.team_size(); ++i) {
      const RobotId id = robot_id(csp_, i);
      f_.robots.push_back({id.cache_index, id.name, csp_.team_type(id.type).name, id.type, id.index});
    }
  }

  void operations() {
    const auto& outputs = names_.outputs;
    for (int o = 0; o < csp_.operation_count(); ++o) {
      const auto& op = csp_.operation(o);
      formats::PlanOperation po{op.name, o < static_cast<int>(outputs.size()) ? outputs[o] : "", {}};
      for (int k = 0; k < op.variable_count; ++k) po.inputs.push_back(input(op, op.first_variable + k));
      f_.operations.push_back(std::move(po));
    }
  }

  void transfers() {
    const auto& parts = names_.parts;
    const auto& outputs = names_.outputs;
    for (const auto& t : plan_.transfers) {
      const int p = csp_.variable(t.source).operation, c = csp_.variable(t.consumer).operation;
      const std::size_t g = value_of(t.source);
      f_.transfers.push_back({outputs.at(p), csp_.operation(p).name, csp_.operation(c).name, csp_.variable(t.source).name,
                              csp_.variable(t.consumer).name, parts.at(view_.value_part(g)), team_index(ra_.robot_of[t.source]),
                              view_.value_grasp(g), name_of(ra_.robot_of[t.source])});
    }
  }

  void carrying() {
    for (const auto& c : ra_.carries) {
      formats::PlanCarry pc{team_index(c.robot), name_of(c.robot), names_.outputs.at(c.from_operation),
                            csp_.operation(c.from_operation).name, csp_.operation(c.to_operation).name, {}};
      for (int m : c.through) pc.through.push_back(csp_.operation(m).name);
      f_.carrying.push_back(std::move(pc));
    }
  }

  // Regrasps: the shortest sequence of set-downs in the regrasp graph from a
  // grasp of the producer's robots to the consumer's grasp.
  void regrasps() {
    for (int c : csp_.transfer_targets()) {
      bool transferred = false;
      for (const auto& t : plan_.transfers) transferred = transferred || t.consumer == c;
      if (transferred) continue;
      f_.regrasp_steps.push_back(regrasp(c));
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw formats::CacheError(view_.reader().path() + ": " + what);
  }
  std::string name_of(int robot) const { return robot_id(csp_, robot).name; }
  int team_index(int robot) const { return robot_id(csp_, robot).cache_index; }
  // The cache's index of a variable's value (the CSP may hold fewer values).
  std::size_t value_of(int v) const {
    return vars_[v].first_value + csp_.cache_value(v, static_cast<std::uint32_t>(plan_.values[v]));
  }

  // Input v of operation op: its robot and its configuration.
  formats::PlanInput input(const CspOperation& op, int v) const {
    const auto& parts = names_.parts;
    const auto& joints = names_.joints;
    if (plan_.values[v] < 0 || static_cast<std::uint32_t>(plan_.values[v]) >= csp_.variable(v).size)
      fail("value beyond the arrays");
    const std::size_t g = value_of(v);
    const int type = static_cast<int>(csp_.variable(v).type[plan_.values[v]]);
    if (g >= view_.value_count() || view_.value_part(g) >= parts.size()) fail("value beyond the arrays");
    const std::uint32_t grasp = view_.value_grasp(g);
    const std::string name = csp_.variable(v).name;
    formats::PlanInput in;
    // "operation/input": the operation's name may itself hold a '/'.
    in.input = name.compare(0, op.name.size() + 1, op.name + "/") == 0 ? name.substr(op.name.size() + 1)
                                                                       : name.substr(name.find('/') + 1);
    in.variable = name;
    in.robot = team_index(ra_.robot_of[v]);
    in.robot_name = name_of(ra_.robot_of[v]);
    in.robot_type = csp_.team_type(type).name;
    in.value = csp_.cache_value(v, static_cast<std::uint32_t>(plan_.values[v]));
    in.part = parts[view_.value_part(g)];
    in.grasp = grasp;
    in.grasp_pose = pose12(view_.grasp_pose(grasp));
    in.width = view_.grasp_width(grasp);
    in.base[0] = view_.value_x(g);
    in.base[1] = view_.value_y(g);
    in.base[2] = view_.value_yaw(g);
    for (std::size_t d = 0; d < joints[type].size() && d < view_.joint_stride(); ++d)
      in.joints.emplace_back(joints[type][d], view_.value_joints(g)[d]);
    in.opening = view_.value_opening(g);
    return in;
  }

  // The regrasp into consumer variable c: the shortest path from one of the
  // producer's inputs' grasps.
  formats::PlanRegrasp regrasp(int c) const {
    const int p = csp_.variable(c).producer;
    formats::PlanRegrasp rg;
    rg.assembly = names_.outputs.at(p);
    rg.from_operation = csp_.operation(p).name;
    rg.to_operation = csp_.operation(csp_.variable(c).operation).name;
    rg.to_grasp = view_.value_grasp(value_of(c));
    rg.robot_after = team_index(ra_.robot_of[c]);
    const auto graph = RegraspGraphView::find(view_, static_cast<std::uint32_t>(p));
    std::optional<std::vector<RegraspStep>> best;
    int best_src = -1;
    if (graph)
      for (int k = 0; k < csp_.operation(p).variable_count; ++k) {
        const int s = csp_.operation(p).first_variable + k;
        const std::uint32_t from = view_.value_grasp(value_of(s));
        auto path = graph->path(from, static_cast<std::uint32_t>(rg.to_grasp));
        if (path && (!best || path->size() < best->size())) {
          best = std::move(path);
          best_src = s;
        }
      }
    if (best) {
      rg.feasible = true;
      rg.robot_before = team_index(ra_.robot_of[best_src]);
      rg.from_grasp = view_.value_grasp(value_of(best_src));
      for (const auto& st : *best)
        rg.steps.push_back({st.placement, pose12(graph->placement_pose(st.placement)), st.release_grasp, st.pick_grasp});
    } else {
      rg.reason = graph ? "the regrasp graph joins none of the producer's grasps to the consumer's grasp"
                        : "the cache holds no regrasp graph for this assembly";
    }
    return rg;
  }

  const formats::CacheView& view_;
  const Csp& csp_;
  const Plan& plan_;
  const RobotAssignment& ra_;
  formats::PlanFile& f_;
  const formats::cache::Names& names_;
  const std::span<const formats::cache::VariableRecord> vars_;
};

}  // namespace

bool make_plan_file(const formats::CacheReader& r, const Csp& csp, const PlanResult& res, const std::string& algorithm,
                    std::uint64_t seed, formats::PlanFile& f, std::string& error) {
  return make_plan_file(formats::CacheView(r), csp, res, algorithm, seed, f, error);
}

bool make_plan_file(const formats::CacheView& view, const Csp& csp, const PlanResult& res, const std::string& algorithm,
                    std::uint64_t seed, formats::PlanFile& f, std::string& error) {
  // A cache that does not hold together is bad input (formats::CacheError,
  // exit 2), never an internal error: the view checked every array against
  // the others, and what it could not (the CSP is another's) is checked here
  // and by PlanWriter.
  const formats::CacheReader& r = view.reader();
  if (static_cast<std::size_t>(csp.type_count()) != view.team().size() ||
      static_cast<std::size_t>(csp.variable_count()) != view.variables().size())
    throw formats::CacheError(r.path() + ": the CSP is not this cache's");

  f = formats::PlanFile{};
  write_summary(r, res, algorithm, seed, f);
  if (res.time_to_first < 0 || res.status == PlanStatus::Infeasible || res.status == PlanStatus::NoPlan) return true;
  const Plan& plan = res.plan;
  RobotAssignment ra;
  if (!assign_robots(csp, plan, ra, &error)) return false;
  f.has_plan = true;
  f.regrasps = plan.regrasps;
  PlanWriter w(view, csp, plan, ra, f);
  w.robots();
  w.operations();
  w.transfers();
  w.carrying();
  w.regrasps();
  return true;
}

}  // namespace teamgrasp::planner
