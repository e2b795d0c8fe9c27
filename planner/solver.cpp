#include "planner/solver.hpp"

#include <stdexcept>

namespace teamgrasp::planner {

PlanResult plan(const Csp& csp, const std::string& algorithm, const PlanOptions& opt) {
  if (algorithm == "anytime") return plan_anytime(csp, opt);
  if (algorithm == "exact") return plan_exact(csp, opt);
  if (algorithm == "naive") return plan_naive(csp, opt);
  if (algorithm == "portfolio") return plan_portfolio(csp, opt);
  if (algorithm == "all-regrasps") return plan_all_regrasps(csp, opt);
  throw std::invalid_argument("unknown algorithm \"" + algorithm + "\"");
}

}  // namespace teamgrasp::planner
