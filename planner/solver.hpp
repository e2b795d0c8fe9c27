#pragma once
/// \file The planner's searches, one file each: complete backtracking with
/// forward checking (complete.hpp), min-conflicts (min_conflicts.hpp), the
/// seed's Algorithm 1 and the all-regrasps plan (anytime.hpp), its naive
/// optimal baseline (naive.hpp), the exact optimum under the team limits
/// (exact.hpp) and the two-thread portfolio (portfolio.hpp); the team limits
/// and robot identities in team.hpp; shared types in search.hpp.
#include <string>

#include "planner/anytime.hpp"
#include "planner/complete.hpp"
#include "planner/exact.hpp"
#include "planner/min_conflicts.hpp"
#include "planner/naive.hpp"
#include "planner/portfolio.hpp"
#include "planner/search.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

/// By name: "anytime", "exact", "naive", "portfolio", "all-regrasps".
/// Throws std::invalid_argument for another name.
PlanResult plan(const Csp& csp, const std::string& algorithm, const PlanOptions& opt);

}  // namespace teamgrasp::planner
