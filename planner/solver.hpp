#pragma once
/// \file The planner's searches over a Csp: complete backtracking with forward
/// checking, min-conflicts local search, the seed's Algorithm 1 (anytime), its
/// naive optimal baseline, an exact optimum over the assembly tree, and a
/// two-thread portfolio.
///
/// Every entry point takes the Csp by const reference and keeps its mutable
/// state in locals; several may run at once on one Csp.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "planner/bitset.hpp"
#include "planner/csp.hpp"

namespace teamgrasp::planner {

using Clock = std::chrono::steady_clock;

/// A value index per variable; -1 = unassigned.
using Assignment = std::vector<std::int32_t>;

/// Limits that combine: a deadline, a node/step limit and an external stop flag.
struct Budget {
  Clock::time_point deadline = Clock::time_point::max();
  std::uint64_t max_nodes = UINT64_MAX;
  const std::atomic<bool>* stop = nullptr;
  bool out(std::uint64_t nodes) const {
    return nodes >= max_nodes || (stop && stop->load(std::memory_order_relaxed)) ||
           ((nodes & 255) == 0 && Clock::now() >= deadline);
  }
};

enum class SearchStatus { Solved, Infeasible, BudgetOut };

struct SearchStats {
  std::uint64_t nodes = 0;  ///< complete search: assignments tried
  std::uint64_t steps = 0;  ///< local search: moves
};

/// Complete backtracking with forward checking over `vars` (the others are
/// ignored), the collision constraints among them and the transfer
/// constraints `T` whose both ends are in `vars`. MRV variable order, value
/// order a permutation drawn from `seed`. `domains`, when given, restricts
/// each variable's values (indexed by variable; empty bitsets mean "all").
/// On Solved, `out` holds the values of `vars`.
SearchStatus solve_complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                            const std::vector<Bitset>* domains, Assignment& out, std::uint64_t seed,
                            const Budget& budget, SearchStats* stats = nullptr);

struct MinConflictsOptions {
  std::uint64_t max_steps = 20000;  ///< moves per try
  int restarts = 4;                 ///< tries after the first, each from the seed assignment
};

/// Min-conflicts over every variable with the collision constraints and `T`,
/// starting from the full assignment `a` (changed in place). Returns true with
/// a consistent `a`; false leaves the last state of the last try.
bool min_conflicts(const Csp& csp, const std::vector<TransferConstraint>& T, Assignment& a, std::uint64_t seed,
                   const MinConflictsOptions& opt, const Budget& budget, SearchStats* stats = nullptr);

/// Number of constraints a full assignment violates (collision and T).
std::size_t violations(const Csp& csp, const std::vector<TransferConstraint>& T, const Assignment& a);

/// A full plan: a value per variable and the transfers it keeps.
struct Plan {
  Assignment values;
  std::vector<TransferConstraint> transfers;
  int regrasps = 0;  ///< consumed outputs without a transfer
};

/// Whether the plan satisfies every collision constraint and its transfers,
/// with at most one transfer per consumer variable; `why` says what fails.
bool check_plan(const Csp& csp, const Plan& plan, std::string* why = nullptr);

/// All valid n-combinations of transfer constraints (at most one per consumer
/// variable, any variable of the producer as its source), in a fixed order.
std::vector<std::vector<TransferConstraint>> transfer_combinations(const Csp& csp, int n);
/// The same combinations, one at a time (their number grows exponentially
/// with the number of transfers); `each` returns false to stop. Returns false
/// when stopped.
bool for_each_transfer_combination(const Csp& csp, int n,
                                   const std::function<bool(const std::vector<TransferConstraint>&)>& each);

enum class PlanStatus { Optimal, BestFound, Infeasible, NoPlan };
const char* to_string(PlanStatus s);

struct Improvement {
  double seconds = 0;
  int regrasps = 0, transfers = 0;
  std::string algorithm;
};

struct PlanOptions {
  std::uint64_t seed = 1;
  double time_limit = 60;  ///< seconds, for the whole call
  int threads = 2;         ///< portfolio: 2 runs anytime and exact side by side
  MinConflictsOptions local;
  /// Called (under a lock) with every improvement as it happens.
  std::function<void(const Improvement&)> on_improvement;
};

struct PlanResult {
  PlanStatus status = PlanStatus::NoPlan;
  Plan plan;
  std::vector<Improvement> trace;
  double time_to_first = -1, time_to_best = -1, total = 0;
  int infeasible_operation = -1;  ///< with Infeasible: the operation proven to have no solution
  std::string reason;
  SearchStats stats;
};

/// Lines 1-5 of Algorithm 1: each operation solved alone (all regrasps).
PlanResult plan_all_regrasps(const Csp& csp, const PlanOptions& opt);
/// Algorithm 1: all regrasps, then n = 1, 2, ... transfer constraints by min-conflicts.
PlanResult plan_anytime(const Csp& csp, const PlanOptions& opt);
/// The naive optimal baseline: the most transfer constraints first, complete
/// search on the whole CSP, fewer as no solution is found.
PlanResult plan_naive(const Csp& csp, const PlanOptions& opt);
/// The exact optimum by dynamic programming over the assembly tree.
PlanResult plan_exact(const Csp& csp, const PlanOptions& opt);
/// Anytime and exact side by side (two threads when opt.threads >= 2); the
/// anytime search supplies early incumbents, and the plan returned is the
/// exact search's whenever it finishes, so it is the same at any thread count.
PlanResult plan_portfolio(const Csp& csp, const PlanOptions& opt);
/// By name: "anytime", "exact", "naive", "portfolio", "all-regrasps".
PlanResult plan(const Csp& csp, const std::string& algorithm, const PlanOptions& opt);

}  // namespace teamgrasp::planner
