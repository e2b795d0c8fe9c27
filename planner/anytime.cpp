#include "planner/anytime.hpp"

#include "planner/complete.hpp"
#include "planner/min_conflicts.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

namespace detail {

bool all_regrasps(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res,
                  Plan& out, const char* tag) {
  out.values.assign(csp.variable_count(), -1);
  out.transfers.clear();
  for (int o = 0; o < csp.operation_count(); ++o) {
    const auto vars = operation_variables(csp, o);
    // A small search stops before its own clock check: look at it per operation.
    const auto s = budget.expired() ? SearchStatus::BudgetOut
                                    : solve_complete(csp, vars, {}, nullptr, out.values, mix(opt.seed ^ (0x51ull * (o + 1))),
                                                     budget, &res.stats);
    if (s == SearchStatus::Infeasible) {
      explain_infeasible(csp, o, res);
      return false;
    }
    if (s == SearchStatus::BudgetOut) {
      const bool stopped = budget.stopped();
      res.status = PlanStatus::NoPlan;
      res.reason = stopped ? "stopped before the all-regrasps plan" : "time limit before the all-regrasps plan";
      res.termination = stopped ? "stopped" : "time limit";
      return false;
    }
  }
  out.regrasps = static_cast<int>(csp.transfer_targets().size());
  rec.record(out, tag);
  return true;
}

void anytime_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res) {
  Plan best;
  if (!all_regrasps(csp, opt, budget, rec, res, best, "anytime")) return;
  res.status = PlanStatus::BestFound;
  const int K = static_cast<int>(csp.transfer_targets().size());
  std::uint64_t round = 0;
  res.termination = K == 0 ? "all transfers kept" : "transfer sets exhausted";
  for (int n = 1; n <= K; ++n) {
    bool stopped = false, found = false;
    for_each_transfer_combination(csp, n, [&](const std::vector<TransferConstraint>& T) {
      if (budget.expired()) {
        stopped = true;
        return false;
      }
      if (transfers_exceed_team(csp, T)) return true;  // the team is too small for these carriers
      Assignment a = best.values;
      if (min_conflicts(csp, T, a, mix(opt.seed * 7919 + ++round), opt.local, budget, &res.stats)) {
        best = Plan{a, T, K - n};
        rec.record(best, "anytime");
        found = true;
        return false;  // line 11: on to n + 1
      }
      return true;
    });
    if (stopped) {
      res.termination = budget.stopped() ? "stopped" : "time limit";
      return;
    }
    if (found && n == K) res.termination = "all transfers kept";
  }
}

}  // namespace detail

PlanResult plan_all_regrasps(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  detail::Recorder rec{t0, &opt, &res};
  Plan p;
  if (detail::all_regrasps(csp, opt, detail::budget_for(opt, t0, nullptr), rec, res, p, "all-regrasps")) {
    res.status = csp.transfer_targets().empty() ? PlanStatus::Optimal : PlanStatus::BestFound;
    res.termination = "all-regrasps plan";
  }
  res.threads.push_back({"all-regrasps", res.termination, res.stats, detail::since(t0)});
  return detail::finish(std::move(res), t0);
}

PlanResult plan_anytime(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  detail::Recorder rec{t0, &opt, &res};
  detail::anytime_into(csp, opt, detail::budget_for(opt, t0, nullptr), rec, res);
  if (res.status == PlanStatus::BestFound && res.plan.regrasps == 0) res.status = PlanStatus::Optimal;
  res.threads.push_back({"anytime", res.termination, res.stats, detail::since(t0)});
  return detail::finish(std::move(res), t0);
}

}  // namespace teamgrasp::planner
