#pragma once
/// \file Anytime and exact side by side (two threads when opt.threads >= 2).
/// The anytime search supplies early incumbents; the plan returned is the
/// exact search's whenever it finishes, so it is the same at any thread
/// count. The exact search stops the anytime one when it ends.
#include "planner/search.hpp"

namespace teamgrasp::planner {

/// Termination: the exact search's, or "time limit" with the best plan found.
PlanResult plan_portfolio(const Csp& csp, const PlanOptions& opt);

}  // namespace teamgrasp::planner
