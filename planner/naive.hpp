#pragma once
/// \file The seed's naive optimal baseline: the most transfer constraints
/// first, complete search on the whole coupled CSP (collisions, transfers
/// and team limits), fewer transfers as no solution is found. The first
/// solution is optimal. Transfer sets whose carriers alone exceed the team
/// at some operation are skipped without a search (they cannot hold).
#include "planner/search.hpp"

namespace teamgrasp::planner {

/// Termination: "optimum proven", "time limit" or "infeasible".
PlanResult plan_naive(const Csp& csp, const PlanOptions& opt);

}  // namespace teamgrasp::planner
