#pragma once
/// \file What every search of the planner shares: assignments, budgets, the
/// plan and result types, the options common to all algorithms, and the plan
/// checker. Each algorithm lives in its own file (complete.hpp,
/// min_conflicts.hpp, anytime.hpp, naive.hpp, exact.hpp, portfolio.hpp) with
/// its own options; solver.hpp includes them all.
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

#include "planner/csp.hpp"

namespace teamgrasp::planner {

using Clock = std::chrono::steady_clock;

/// A value index per variable; -1 = unassigned.
using Assignment = std::vector<std::int32_t>;

/// Limits that combine: a deadline, a node/step limit and an external stop flag.
struct Budget {
  Clock::time_point deadline = Clock::time_point::max();
  std::uint64_t max_nodes = UINT64_MAX;
  const std::atomic<bool>* stop = nullptr;    ///< an internal stop (the portfolio's)
  const std::atomic<bool>* cancel = nullptr;  ///< the caller's stop (PlanOptions::cancel)
  /// Whether either flag is set.
  bool stopped() const {
    return (stop && stop->load(std::memory_order_relaxed)) || (cancel && cancel->load(std::memory_order_relaxed));
  }
  bool out(std::uint64_t nodes) const {
    return nodes >= max_nodes || stopped() || ((nodes & 255) == 0 && Clock::now() >= deadline);
  }
  bool expired() const { return stopped() || Clock::now() >= deadline; }
};

enum class SearchStatus { Solved, Infeasible, BudgetOut };

struct SearchStats {
  std::uint64_t nodes = 0;     ///< complete search: assignments tried
  std::uint64_t steps = 0;     ///< local search: moves
  std::uint64_t searches = 0;  ///< complete searches or local-search runs started
  std::uint64_t subproblems = 0;  ///< exact: branch-and-bound nodes over the team limits
  void add(const SearchStats& o) {
    nodes += o.nodes;
    steps += o.steps;
    searches += o.searches;
    subproblems += o.subproblems;
  }
};

/// A full plan: a value per variable and the transfers it keeps.
struct Plan {
  Assignment values;
  std::vector<TransferConstraint> transfers;
  int regrasps = 0;  ///< consumed outputs without a transfer
};

enum class PlanStatus { Optimal, BestFound, Infeasible, NoPlan };
const char* to_string(PlanStatus s);

struct Improvement {
  double seconds = 0;
  int regrasps = 0, transfers = 0;
  std::string algorithm;
};

struct MinConflictsOptions {
  std::uint64_t max_steps = 20000;  ///< moves per try
  int restarts = 4;                 ///< tries after the first, each from the seed assignment
};

/// Options every algorithm reads, plus the fields of the algorithms that
/// need more (Alg. 1's local search, the portfolio's threads).
struct PlanOptions {
  std::uint64_t seed = 1;
  double time_limit = 60;  ///< seconds, for the whole call
  int threads = 2;         ///< portfolio: 2 runs anytime and exact side by side
  MinConflictsOptions local;  ///< anytime (Alg. 1): each min-conflicts run
  /// Called (under a lock) with every improvement as it happens.
  std::function<void(const Improvement&)> on_improvement;
  /// When set, every search of the call stops soon after it becomes true
  /// (every search checks it at each node or move): a caller's cancellation.
  const std::atomic<bool>* cancel = nullptr;
};

/// What one thread of a search did (the portfolio has two).
struct ThreadSummary {
  std::string algorithm;
  std::string termination;  ///< why it stopped
  SearchStats stats;
  double seconds = 0;
};

/// The result and summary of a planning call (as Ceres's Solver::Summary).
struct PlanResult {
  PlanStatus status = PlanStatus::NoPlan;
  Plan plan;
  std::vector<Improvement> trace;
  double time_to_first = -1, time_to_best = -1, total = 0;
  int infeasible_operation = -1;  ///< with Infeasible: the operation proven to have no solution
  std::string reason;
  /// Why the search stopped: "optimum proven", "time limit", "infeasible",
  /// "local search exhausted", "all transfers kept", ...
  std::string termination;
  SearchStats stats;               ///< all threads together
  std::vector<ThreadSummary> threads;
};

/// Whether the plan satisfies every collision constraint, its transfers
/// (at most one per consumer variable) and the team limits (robot types per
/// operation, carriers included); `why` says what fails.
bool check_plan(const Csp& csp, const Plan& plan, std::string* why = nullptr);

/// All valid n-combinations of transfer constraints (at most one per consumer
/// variable, any variable of the producer as its source), in a fixed order.
std::vector<std::vector<TransferConstraint>> transfer_combinations(const Csp& csp, int n);
/// The same combinations, one at a time (their number grows exponentially
/// with the number of transfers); `each` returns false to stop. Returns false
/// when stopped.
bool for_each_transfer_combination(const Csp& csp, int n,
                                   const std::function<bool(const std::vector<TransferConstraint>&)>& each);

namespace detail {

constexpr int kInf = 1 << 29;

/// SplitMix64, for per-search seeds.
std::uint64_t mix(std::uint64_t x);
double since(Clock::time_point t0);
Budget budget_for(const PlanOptions& opt, Clock::time_point t0, const std::atomic<bool>* stop);
std::vector<int> all_variables(const Csp& csp);
std::vector<int> operation_variables(const Csp& csp, int o);

/// The shared incumbent and trace (the portfolio's threads report into one).
struct Recorder {
  Recorder(Clock::time_point start, const PlanOptions* options, PlanResult* res) : t0(start), opt(options), result(res) {}
  Clock::time_point t0;
  const PlanOptions* opt = nullptr;
  PlanResult* result = nullptr;
  std::mutex mu;
  /// Keeps p when it improves on the incumbent; returns whether it did.
  bool record(const Plan& p, const std::string& algorithm);
  int best();
};

/// Fills res with the reason when operation o cannot be carried out by the
/// team at all (more inputs than robots, or inputs that no type can hold).
void explain_infeasible(const Csp& csp, int o, PlanResult& res);

PlanResult finish(PlanResult r, Clock::time_point t0);

}  // namespace detail

}  // namespace teamgrasp::planner
