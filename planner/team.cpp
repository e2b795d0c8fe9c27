#include "planner/team.hpp"

#include <algorithm>

namespace teamgrasp::planner {

std::vector<CapacityGroup> capacity_groups(const Csp& csp, const std::vector<int>& vars,
                                           const std::vector<TransferConstraint>& T,
                                           const std::vector<std::vector<int>>* reserved) {
  std::vector<char> in(csp.variable_count(), 0);
  for (int v : vars) in[v] = 1;
  std::vector<CapacityGroup> out;
  for (int o = 0; o < csp.operation_count(); ++o) {
    CapacityGroup g;
    g.operation = o;
    const auto& op = csp.operation(o);
    for (int k = 0; k < op.variable_count; ++k)
      if (in[op.first_variable + k]) g.vars.push_back(op.first_variable + k);
    for (const auto& t : T) {
      const int p = csp.variable(t.source).operation, c = csp.variable(t.consumer).operation;
      if (p < o && o < c && in[t.source]) g.vars.push_back(t.source);
    }
    if (g.vars.empty()) continue;
    g.cap.resize(csp.type_count());
    for (int t = 0; t < csp.type_count(); ++t)
      g.cap[t] = csp.team_type(t).count - (reserved ? (*reserved)[o][t] : 0);
    out.push_back(std::move(g));
  }
  return out;
}

std::vector<std::vector<int>> team_usage(const Csp& csp, const Assignment& values,
                                         const std::vector<TransferConstraint>& transfers) {
  std::vector<std::vector<int>> use(csp.operation_count(), std::vector<int>(csp.type_count(), 0));
  for (int v = 0; v < csp.variable_count(); ++v)
    if (values[v] >= 0) ++use[csp.variable(v).operation][csp.variable(v).type[values[v]]];
  for (const auto& t : transfers) {
    if (values[t.source] < 0) continue;
    const int p = csp.variable(t.source).operation, c = csp.variable(t.consumer).operation;
    for (int o = p + 1; o < c; ++o) ++use[o][csp.variable(t.source).type[values[t.source]]];
  }
  return use;
}

bool team_fits(const Csp& csp, const Assignment& values, const std::vector<TransferConstraint>& transfers,
               std::string* why) {
  const auto use = team_usage(csp, values, transfers);
  for (int o = 0; o < csp.operation_count(); ++o)
    for (int t = 0; t < csp.type_count(); ++t)
      if (use[o][t] > csp.team_type(t).count) {
        if (why)
          *why = "operation \"" + csp.operation(o).name + "\" needs " + std::to_string(use[o][t]) + " robots of type \"" +
                 csp.team_type(t).name + "\" (inputs and carriers), the team has " +
                 std::to_string(csp.team_type(t).count);
        return false;
      }
  return true;
}

bool transfers_exceed_team(const Csp& csp, const std::vector<TransferConstraint>& transfers) {
  std::vector<int> carriers(csp.operation_count(), 0);
  for (const auto& t : transfers) {
    const int p = csp.variable(t.source).operation, c = csp.variable(t.consumer).operation;
    for (int o = p + 1; o < c; ++o) ++carriers[o];
  }
  const int team = csp.team_size();
  for (int o = 0; o < csp.operation_count(); ++o)
    if (csp.operation(o).variable_count + carriers[o] > team) return true;
  return false;
}

RobotId robot_id(const Csp& csp, int team_index) {
  RobotId id;
  id.team_index = team_index;
  for (int t = 0; t < csp.type_count(); ++t) {
    const auto& ty = csp.team_type(t);
    if (team_index >= ty.first_index && team_index < ty.first_index + ty.count) {
      id.type = t;
      id.index = ty.number(team_index - ty.first_index);
      id.cache_index = ty.cache_first_index + id.index;
      id.name = ty.name + "_" + std::to_string(id.index);
    }
  }
  return id;
}

bool assign_robots(const Csp& csp, const Plan& plan, RobotAssignment& out, std::string* why) {
  const int R = csp.team_size();
  out.robot_of.assign(csp.variable_count(), -1);
  out.carries.clear();
  std::vector<int> busy_until(R, -1);  // carrying into that operation
  std::vector<int> source_of(csp.variable_count(), -1);
  for (const auto& t : plan.transfers) source_of[t.consumer] = t.source;
  for (int o = 0; o < csp.operation_count(); ++o) {
    const auto& op = csp.operation(o);
    std::vector<char> used(R, 0);
    for (int r = 0; r < R; ++r)
      if (busy_until[r] > o) used[r] = 1;
    // Carriers arriving here keep their robot.
    for (int k = 0; k < op.variable_count; ++k) {
      const int v = op.first_variable + k;
      if (source_of[v] < 0) continue;
      const int r = out.robot_of[source_of[v]];
      if (r < 0 || busy_until[r] != o) {
        if (why) *why = "transfer into \"" + csp.variable(v).name + "\" has no carrying robot";
        return false;
      }
      out.robot_of[v] = r;
      used[r] = 1;
      busy_until[r] = -1;
    }
    for (int k = 0; k < op.variable_count; ++k) {
      const int v = op.first_variable + k;
      if (out.robot_of[v] >= 0) continue;
      const int ty = static_cast<int>(csp.variable(v).type[plan.values[v]]);
      const auto& tt = csp.team_type(ty);
      int free = -1;
      for (int r = tt.first_index; r < tt.first_index + tt.count && free < 0; ++r)
        if (!used[r]) free = r;
      if (free < 0) {
        if (why)
          *why = "operation \"" + op.name + "\": no free robot of type \"" + tt.name + "\" (the team has " +
                 std::to_string(tt.count) + "; the others hold inputs or carry assemblies)";
        return false;
      }
      out.robot_of[v] = free;
      used[free] = 1;
    }
    for (const auto& t : plan.transfers)
      if (csp.variable(t.source).operation == o) {
        const int r = out.robot_of[t.source];
        const int c = csp.variable(t.consumer).operation;
        busy_until[r] = c;
        Carry cy{r, t.consumer, o, c, {}};
        for (int m = o + 1; m < c; ++m) cy.through.push_back(m);
        out.carries.push_back(std::move(cy));
      }
  }
  return true;
}

}  // namespace teamgrasp::planner
