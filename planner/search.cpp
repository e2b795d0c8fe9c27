#include "planner/search.hpp"

#include <numeric>

#include "planner/team.hpp"

namespace teamgrasp::planner {

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::Optimal: return "optimal";
    case PlanStatus::BestFound: return "best_found";
    case PlanStatus::Infeasible: return "infeasible";
    case PlanStatus::NoPlan: return "no_plan";
  }
  return "?";
}

bool check_plan(const Csp& csp, const Plan& plan, std::string* why) {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (plan.values.size() != static_cast<std::size_t>(csp.variable_count())) return fail("wrong number of values");
  for (int v = 0; v < csp.variable_count(); ++v)
    if (plan.values[v] < 0 || static_cast<std::uint32_t>(plan.values[v]) >= csp.variable(v).size)
      return fail("variable " + csp.variable(v).name + " has no valid value");
  // An operation's variables are contiguous: each pair of one operation once.
  for (int u = 0; u < csp.variable_count(); ++u)
    for (int v = u + 1; v < csp.variable_count() && csp.linked(u, v); ++v)
      if (!csp.compatible(u, plan.values[u], v, plan.values[v]))
        return fail("robots of " + csp.variable(u).name + " and " + csp.variable(v).name + " collide");
  std::vector<int> per_target(csp.variable_count(), 0);
  for (const auto& t : plan.transfers) {
    if (t.source < 0 || t.consumer < 0 || t.source >= csp.variable_count() || t.consumer >= csp.variable_count() ||
        csp.variable(t.consumer).producer != csp.variable(t.source).operation)
      return fail("a transfer that the problem does not allow");
    if (++per_target[t.consumer] > 1) return fail("two transfers into " + csp.variable(t.consumer).name);
    if (!csp.transfer_holds(t, plan.values[t.source], plan.values[t.consumer]))
      return fail("transfer " + csp.variable(t.source).name + " -> " + csp.variable(t.consumer).name + " changes the grasp");
  }
  if (plan.regrasps != static_cast<int>(csp.transfer_targets().size() - plan.transfers.size()))
    return fail("regrasp count does not match the transfers");
  std::string team;
  if (!team_fits(csp, plan.values, plan.transfers, &team)) return fail(team);
  return true;
}

bool for_each_transfer_combination(const Csp& csp, int n,
                                   const std::function<bool(const std::vector<TransferConstraint>&)>& each) {
  const auto& targets = csp.transfer_targets();
  const int K = static_cast<int>(targets.size());
  if (n < 0 || n > K) return true;
  std::vector<int> pick(n);
  std::iota(pick.begin(), pick.end(), 0);
  std::vector<TransferConstraint> T(n);
  while (true) {
    // Every choice of source for the chosen targets.
    std::vector<std::vector<TransferConstraint>> opts;
    bool empty = false;
    for (int i : pick) {
      opts.push_back(csp.transfer_options(targets[i]));
      empty = empty || opts.back().empty();
    }
    std::vector<std::size_t> idx(n, 0);
    while (!empty) {
      for (int k = 0; k < n; ++k) T[k] = opts[k][idx[k]];
      if (!each(T)) return false;
      int k = n - 1;
      while (k >= 0 && ++idx[k] == opts[k].size()) idx[k--] = 0;
      if (k < 0) break;
    }
    int i = n - 1;
    while (i >= 0 && pick[i] == K - n + i) --i;
    if (i < 0) break;
    ++pick[i];
    for (int j = i + 1; j < n; ++j) pick[j] = pick[j - 1] + 1;
  }
  return true;
}

std::vector<std::vector<TransferConstraint>> transfer_combinations(const Csp& csp, int n) {
  std::vector<std::vector<TransferConstraint>> out;
  for_each_transfer_combination(csp, n, [&](const std::vector<TransferConstraint>& T) {
    out.push_back(T);
    return true;
  });
  return out;
}

namespace detail {

std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Budget budget_for(const PlanOptions& opt, Clock::time_point t0, const std::atomic<bool>* stop) {
  Budget b;
  if (opt.time_limit > 0 && opt.time_limit < 1e9)
    b.deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.time_limit));
  b.stop = stop;
  b.cancel = opt.cancel;
  return b;
}

std::vector<int> all_variables(const Csp& csp) {
  std::vector<int> v(csp.variable_count());
  std::iota(v.begin(), v.end(), 0);
  return v;
}

std::vector<int> operation_variables(const Csp& csp, int o) {
  std::vector<int> v;
  for (int k = 0; k < csp.operation(o).variable_count; ++k) v.push_back(csp.operation(o).first_variable + k);
  return v;
}

bool Recorder::record(const Plan& p, const std::string& algorithm) {
  std::lock_guard<std::mutex> lock(mu);
  if (result->time_to_first >= 0 && p.regrasps >= result->plan.regrasps) return false;
  result->plan = p;
  const double t = since(t0);
  if (result->time_to_first < 0) result->time_to_first = t;
  result->time_to_best = t;
  Improvement imp{t, p.regrasps, static_cast<int>(p.transfers.size()), algorithm};
  result->trace.push_back(imp);
  if (opt->on_improvement) opt->on_improvement(imp);
  return true;
}

int Recorder::best() {
  std::lock_guard<std::mutex> lock(mu);
  return result->time_to_first < 0 ? kInf : result->plan.regrasps;
}

void explain_infeasible(const Csp& csp, int o, PlanResult& res) {
  res.status = PlanStatus::Infeasible;
  res.infeasible_operation = o;
  res.termination = "infeasible";
  const auto& op = csp.operation(o);
  const int n = op.variable_count;
  const int team = csp.team_size();
  if (n > team) {
    res.reason = "operation \"" + op.name + "\" needs " + std::to_string(n) + " robots (one per input), the team has " +
                 std::to_string(team);
    return;
  }
  // Per type: the inputs that only robots of that type can hold.
  for (int t = 0; t < csp.type_count(); ++t) {
    int only = 0;
    for (int k = 0; k < n; ++k) {
      const int v = op.first_variable + k;
      bool other = false;
      for (int u = 0; u < csp.type_count(); ++u)
        if (u != t && csp.type_mask(v, u).any()) other = true;
      only += !other && csp.type_mask(v, t).any();
    }
    if (only > csp.team_type(t).count) {
      res.reason = "operation \"" + op.name + "\" needs " + std::to_string(only) + " robots of type \"" +
                   csp.team_type(t).name + "\" (inputs only that type can hold), the team has " +
                   std::to_string(csp.team_type(t).count);
      return;
    }
  }
  res.reason = "operation \"" + op.name + "\" has no collision-free assignment within the team (proven by exhaustive search)";
}

PlanResult finish(PlanResult r, Clock::time_point t0) {
  r.total = since(t0);
  return r;
}

}  // namespace detail

}  // namespace teamgrasp::planner
