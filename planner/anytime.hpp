#pragma once
/// \file The seed's Algorithm 1: the all-regrasps plan (each operation solved
/// alone by complete search), then for n = 1, 2, ... every valid set of n
/// transfer constraints, each solved by min-conflicts seeded with the best
/// plan so far, moving on to n + 1 at the first success.
///
/// Team limits: each operation alone is solved within the team's counts per
/// type; a transfer set whose carriers alone need more robots than the team
/// has at some operation (inputs + carriers > team size) cannot hold and is
/// skipped without a search; min-conflicts counts robots over a type's count
/// as conflicts.
#include "planner/search.hpp"

namespace teamgrasp::planner {

/// Lines 1-5 of Algorithm 1: each operation solved alone (all regrasps).
PlanResult plan_all_regrasps(const Csp& csp, const PlanOptions& opt);
/// Algorithm 1 (anytime). Termination: "all transfers kept", "transfer sets
/// exhausted", "time limit", "stopped" or "infeasible".
PlanResult plan_anytime(const Csp& csp, const PlanOptions& opt);

namespace detail {
/// All regrasps into `out`; false (with res filled) when an operation is
/// infeasible or the budget runs out.
bool all_regrasps(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res,
                  Plan& out, const char* tag);
/// Algorithm 1 reporting into `rec` (the portfolio's first thread).
void anytime_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res);
}  // namespace detail

}  // namespace teamgrasp::planner
