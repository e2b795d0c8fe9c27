#pragma once
/// \file Complete backtracking with forward checking: the search behind the
/// all-regrasps plan, the naive baseline and every subproblem of the exact
/// search.
#include <vector>

#include "planner/bitset.hpp"
#include "planner/search.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

/// Backtracking with forward checking over `vars` (the others are ignored),
/// the collision constraints among them, the transfer constraints `T` whose
/// both ends are in `vars`, and the team limits of `groups` (at most cap[t]
/// values of type t per group; nullptr: capacity_groups(csp, vars, T), the
/// team's full counts). MRV variable order, value order a permutation drawn
/// from `seed`. `domains`, when given, restricts each variable's values
/// (indexed by variable; empty bitsets mean "all"). On Solved, `out` holds
/// the values of `vars`.
///
/// Forward checking: an assignment ANDs the neighbours' domains with its
/// collision rows, keeps the grasp range of a transfer's other end, and when
/// a group reaches its cap for a type, clears that type from the group's
/// unassigned members.
SearchStatus solve_complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                            const std::vector<Bitset>* domains, Assignment& out, std::uint64_t seed,
                            const Budget& budget, SearchStats* stats = nullptr,
                            const std::vector<CapacityGroup>* groups = nullptr);

}  // namespace teamgrasp::planner
