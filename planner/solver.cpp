#include "planner/solver.hpp"

#include "formats/cache.hpp"

#include <stdexcept>

namespace teamgrasp::planner {

namespace {

PlanResult run(const Csp& csp, const std::string& algorithm, const PlanOptions& opt) {
  if (algorithm == "anytime") return plan_anytime(csp, opt);
  if (algorithm == "exact") return plan_exact(csp, opt);
  if (algorithm == "naive") return plan_naive(csp, opt);
  if (algorithm == "portfolio") return plan_portfolio(csp, opt);
  if (algorithm == "all-regrasps") return plan_all_regrasps(csp, opt);
  throw std::invalid_argument("unknown algorithm \"" + algorithm + "\"");
}

}  // namespace

PlanResult plan(const Csp& csp, const std::string& algorithm, const PlanOptions& opt) {
  PlanResult r = run(csp, algorithm, opt);
  // Every plan is checked against the tables as the cache states them (bit
  // (i, j) of each pair table's rows, the transfer keys, the team) before it
  // is handed out. The searches read each table both ways (its rows and its
  // transpose), and a cache whose two halves disagree passes the reader's
  // checks (comparing them would cost the online path a pass over every
  // table), so this is where such a cache shows: a fault of the file, exit 2.
  if (r.time_to_first >= 0) {
    std::string why;
    if (!check_plan(csp, r.plan, &why))
      throw formats::CacheError("the cache's tables contradict each other (the " + algorithm +
                                " search's plan breaks them: " + why +
                                "; a pair table and its transpose disagree?): the file is corrupt or not from this program");
  }
  return r;
}

}  // namespace teamgrasp::planner
