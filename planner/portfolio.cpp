#include "planner/portfolio.hpp"

#include <thread>

#include "planner/anytime.hpp"
#include "planner/exact.hpp"

namespace teamgrasp::planner {

PlanResult plan_portfolio(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  std::atomic<bool> stop{false};
  detail::Recorder rec{t0, &opt, &res};
  PlanResult any_res, exact_res;
  double any_s = 0, exact_s = 0;
  if (opt.threads >= 2) {
    // The exact search is not stopped by the anytime one, so that the plan
    // returned (the exact search's) is the same at any thread count.
    std::thread anytime([&] {
      detail::anytime_into(csp, opt, detail::budget_for(opt, t0, &stop), rec, any_res);
      any_s = detail::since(t0);
    });
    detail::exact_into(csp, opt, detail::budget_for(opt, t0, nullptr), rec, exact_res);
    exact_s = detail::since(t0);
    stop = true;
    anytime.join();
  } else {
    // One thread: the all-regrasps plan first, then the exact search.
    const Budget budget = detail::budget_for(opt, t0, nullptr);
    Plan p;
    if (detail::all_regrasps(csp, opt, budget, rec, any_res, p, "anytime")) {
      any_res.termination = "all-regrasps plan";
      any_s = detail::since(t0);
      detail::exact_into(csp, opt, budget, rec, exact_res);
    }
    exact_s = detail::since(t0);
  }
  res.stats = any_res.stats;
  res.stats.add(exact_res.stats);
  res.threads.push_back({"anytime", any_res.termination, any_res.stats, any_s});
  res.threads.push_back({"exact", exact_res.termination, exact_res.stats, exact_s});
  if (exact_res.status == PlanStatus::Infeasible || any_res.status == PlanStatus::Infeasible) {
    const PlanResult& inf = exact_res.status == PlanStatus::Infeasible ? exact_res : any_res;
    res.status = PlanStatus::Infeasible;
    res.infeasible_operation = inf.infeasible_operation;
    res.reason = inf.reason;
    res.termination = "infeasible";
  } else if (exact_res.status == PlanStatus::Optimal) {
    res.status = PlanStatus::Optimal;
    res.plan = exact_res.plan;  // the same plan at any thread count
    res.termination = "optimum proven";
  } else if (res.time_to_first >= 0) {
    res.status = res.plan.regrasps == 0 ? PlanStatus::Optimal : PlanStatus::BestFound;
    if (res.status == PlanStatus::BestFound) res.reason = exact_res.reason;
    res.termination = res.status == PlanStatus::Optimal ? "optimum proven" : "time limit";
  } else {
    res.status = PlanStatus::NoPlan;
    res.reason = any_res.reason.empty() ? exact_res.reason : any_res.reason;
    res.termination = "time limit";
  }
  return detail::finish(std::move(res), t0);
}

}  // namespace teamgrasp::planner
