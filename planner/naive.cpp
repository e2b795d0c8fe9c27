#include "planner/naive.hpp"

#include "planner/anytime.hpp"
#include "planner/complete.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

PlanResult plan_naive(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  detail::Recorder rec{t0, &opt, &res};
  const Budget budget = detail::budget_for(opt, t0, nullptr);
  const int K = static_cast<int>(csp.transfer_targets().size());
  const auto vars = detail::all_variables(csp);
  // One value order per variable, drawn once: every round's search shares it.
  const ValueOrders orders = draw_value_orders(csp, detail::mix(opt.seed * 104729));
  auto done_with = [&](PlanResult r) {
    r.threads.push_back({"naive", r.termination, r.stats, detail::since(t0)});
    return detail::finish(std::move(r), t0);
  };
  for (int n = K; n >= 0; --n) {
    bool done = false;
    for_each_transfer_combination(csp, n, [&](const std::vector<TransferConstraint>& T) {
      // Small searches stop before their own clock check: look at it here.
      if (budget.expired()) {
        res.status = PlanStatus::NoPlan;
        res.reason = "time limit before the naive search found a plan";
        res.termination = "time limit";
        done = true;
        return false;
      }
      if (transfers_exceed_team(csp, T)) return true;
      Assignment a;
      const auto s = solve_complete(csp, vars, T, nullptr, a, orders, budget, &res.stats);
      if (s == SearchStatus::BudgetOut) {
        res.status = PlanStatus::NoPlan;
        res.reason = "time limit before the naive search found a plan";
        res.termination = "time limit";
        done = true;
      } else if (s == SearchStatus::Solved) {
        rec.record(Plan{a, T, K - n}, "naive");
        res.status = PlanStatus::Optimal;
        res.termination = "optimum proven";
        done = true;
      }
      return !done;
    });
    if (done) return done_with(std::move(res));
  }
  // No plan even without transfers: some operation is infeasible; name it.
  Plan p;
  PlanResult probe;
  detail::Recorder rp{t0, &opt, &probe};
  detail::all_regrasps(csp, opt, budget, rp, probe, p, "naive");
  res.status = PlanStatus::Infeasible;
  res.termination = "infeasible";
  res.infeasible_operation = probe.infeasible_operation;
  res.reason = probe.reason.empty() ? "no plan" : probe.reason;
  return done_with(std::move(res));
}

}  // namespace teamgrasp::planner
