#pragma once
/// \file Min-conflicts local search (the solver of every transfer set in
/// Alg. 1), with the team limits counted as conflicts.
#include <vector>

#include "planner/search.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

/// Min-conflicts over every variable with the collision constraints, `T` and
/// the team limits (capacity_groups(csp, all variables, T)), starting from
/// the full assignment `a` (changed in place). Each step picks a conflicted
/// variable at random and gives it a value with the fewest conflicts (ties at
/// random); a value of a type whose group is full counts one conflict per
/// robot over the cap. Returns true with a consistent `a`; false leaves the
/// last state of the last try.
bool min_conflicts(const Csp& csp, const std::vector<TransferConstraint>& T, Assignment& a, std::uint64_t seed,
                   const MinConflictsOptions& opt, const Budget& budget, SearchStats* stats = nullptr);

/// Number of constraints a full assignment violates: collision pairs, broken
/// transfers of T, and robots over a type's count at an operation.
std::size_t violations(const Csp& csp, const std::vector<TransferConstraint>& T, const Assignment& a);

}  // namespace teamgrasp::planner
