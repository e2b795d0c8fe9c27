#pragma once
/// \file Complete backtracking with forward checking: the search behind the
/// all-regrasps plan, the naive baseline and every subproblem of the exact
/// search.
#include <cstdint>
#include <memory>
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

/// One value order per variable of a CSP (a permutation of its values),
/// indexed by variable: drawn once and shared by many searches, so that a
/// caller running thousands of small searches (the exact search's
/// subproblems, the naive baseline's rounds) pays for no seeding or shuffle
/// per search.
using ValueOrders = std::vector<std::vector<std::uint32_t>>;
/// Every variable's values in an order drawn from `seed` (SplitMix64 and a
/// Fisher-Yates shuffle: the same orders for the same seed on every platform).
ValueOrders draw_value_orders(const Csp& csp, std::uint64_t seed);

/// One set of variables searched many times with different domains (the exact
/// search's subproblems): the neighbours, value orders, team groups and the
/// domains' memory are set up once, and each solve() only copies domains in.
class CompleteSearch {
 public:
  /// `vars`, `T` and `groups` as for solve_complete (groups nullptr:
  /// capacity_groups(csp, vars, T)); `orders` from draw_value_orders(csp, ...)
  /// must outlive this object.
  CompleteSearch(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                 const ValueOrders& orders, const std::vector<CapacityGroup>* groups = nullptr);
  ~CompleteSearch();
  CompleteSearch(const CompleteSearch&) = delete;
  CompleteSearch& operator=(const CompleteSearch&) = delete;
  /// One search from `domains` (as for solve_complete); when
  /// `restrict_variable` is one of the vars, only its values [first, last)
  /// are kept on top of that.
  SearchStatus solve(const std::vector<Bitset>* domains, Assignment& out, const Budget& budget,
                     SearchStats* stats = nullptr, int restrict_variable = -1, std::size_t first = 0,
                     std::size_t last = 0);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// As above, the value orders taken from `orders` (draw_value_orders of the
/// same CSP) instead of drawn from a seed.
SearchStatus solve_complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                            const std::vector<Bitset>* domains, Assignment& out, const ValueOrders& orders,
                            const Budget& budget, SearchStats* stats = nullptr,
                            const std::vector<CapacityGroup>* groups = nullptr);

}  // namespace teamgrasp::planner
