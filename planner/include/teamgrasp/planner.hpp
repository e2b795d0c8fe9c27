#pragma once
/// \file The online planner as a library: a Planner opens a cache once and
/// answers any number of plan requests, from several threads at once, each
/// with its own algorithm, time limit, seed, stop token and online changes
/// (robots unavailable, values excluded, obstacle boxes). Results carry the
/// decoded plan (formats/plan.hpp: base poses, joint values by URDF name,
/// openings, who carries what), the same data `teamgrasp plan` writes.
///
/// The library sets no process-wide state: no allocator settings, no thread
/// pool limits. A Planner is immutable after construction; plan() keeps its
/// state in locals and may run concurrently from any number of threads.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "formats/plan.hpp"

namespace teamgrasp {

/// The searches (planner/solver.hpp has their details).
enum class Algorithm {
  Anytime,      ///< the seed's Algorithm 1: all-regrasps plan, then more and more transfers by min-conflicts
  Exact,        ///< the proven optimum under the team limits
  Naive,        ///< the seed's naive optimal baseline
  Portfolio,    ///< anytime and exact side by side (two threads)
  AllRegrasps,  ///< only the all-regrasps plan
};
const char* to_string(Algorithm a);
/// "anytime", "exact", "naive", "portfolio", "all-regrasps"; nullopt otherwise.
std::optional<Algorithm> parse_algorithm(std::string_view name);

/// Why a request's search stopped.
enum class Termination {
  OptimumProven,      ///< the plan is optimal (or the only question was answered)
  Infeasible,         ///< proven: no plan exists (Result::infeasible_operation says where)
  TimeLimit,          ///< the request's time limit
  Cancelled,          ///< the request's stop token
  StoppedByCallback,  ///< the improvement callback returned false
  SearchExhausted,    ///< a local search found no better plan (anytime)
  AllRegraspsPlan,    ///< AllRegrasps: its plan found
};
const char* to_string(Termination t);

enum class Status { Optimal, BestFound, Infeasible, NoPlan };
const char* to_string(Status s);

/// A box put into the work cell, as in the problem's /environment/boxes:
/// full sizes (m) and its pose in the world (x, y, z, roll, pitch, yaw; m and rad).
struct Obstacle {
  std::array<double, 3> size{0, 0, 0};
  std::array<double, 6> pose{0, 0, 0, 0, 0, 0};
};

/// A value that may not be used: a variable ("operation/input") and the
/// value's index in the cache (the plan file's "value").
struct ExcludedValue {
  std::string variable;
  std::int64_t value = -1;
};

/// What changed since the precompute, for one request.
struct Changes {
  std::vector<std::string> unavailable;   ///< robots by their plan name ("youbot_3")
  std::vector<ExcludedValue> excluded;
  std::vector<Obstacle> obstacles;
  bool empty() const { return unavailable.empty() && excluded.empty() && obstacles.empty(); }
};

struct Improvement {
  double seconds = 0;  ///< since the search started
  int regrasps = 0, transfers = 0;
  std::string algorithm;
};

struct Request {
  Algorithm algorithm = Algorithm::Exact;
  double time_limit = 1.0;  ///< seconds for the search (> 0)
  std::uint64_t seed = 1;
  int threads = 2;          ///< Portfolio: 2 runs anytime and exact side by side; 1 one after the other
  Changes changes;
  /// Requesting a stop makes the search return within about a millisecond
  /// with Termination::Cancelled and the best plan found so far.
  std::stop_token stop;
  /// Called with every improvement as it happens (under a lock, from the
  /// search's threads); returning false stops the search (StoppedByCallback).
  std::function<bool(const Improvement&)> on_improvement;
};

/// What one thread of the search did.
struct ThreadSummary {
  std::string algorithm;
  std::string termination;  ///< in words ("optimum proven", "time limit", ...)
  double seconds = 0;
  std::uint64_t nodes = 0, steps = 0, searches = 0, subproblems = 0;
};

/// What the changes of a request took out before the search.
struct ChangeSummary {
  int robots_unavailable = 0;
  std::uint64_t values = 0;               ///< values of the cache
  std::uint64_t excluded = 0;             ///< taken out by Changes::excluded
  std::uint64_t masked_by_obstacles = 0;  ///< taken out by the obstacle boxes (and not excluded)
  double seconds = 0;                     ///< to apply them
};

struct Result {
  Status status = Status::NoPlan;
  Termination termination = Termination::TimeLimit;
  std::string reason;             ///< with Infeasible or NoPlan: why
  int infeasible_operation = -1;  ///< with Infeasible: the operation proven to have no solution
  std::string infeasible_operation_name;
  int regrasps = 0, transfers = 0;  ///< of the plan, when there is one
  double time_to_first = -1, time_to_best = -1, total = 0;  ///< seconds
  std::vector<ThreadSummary> threads;
  std::vector<Improvement> trace;
  ChangeSummary changes;
  /// The plan (plan.has_plan tells whether there is one), as the plan file
  /// holds it; plan.changes records the request's changes.
  formats::PlanFile plan;
  bool has_plan() const { return plan.has_plan; }
  /// The plan file's text (formats/README.md, "Plan file").
  std::string to_json() const;
};

/// Every error of the library: a cache that cannot be used, or a request
/// that does not fit it. `file` is the cache; `reason` says what is wrong
/// (for a request, naming its field and value).
class Error : public std::runtime_error {
 public:
  Error(std::string file, std::string reason);
  const std::string& file() const { return file_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, reason_;
};

/// A robot of the cache's team.
struct RobotInfo {
  std::string name, type;  ///< "youbot_3", "youbot"
  int index = -1;          ///< team-wide
};

class Planner {
 public:
  /// Opens and checks the cache (every structural check is done here once).
  /// Throws Error.
  explicit Planner(const std::string& cache_path);
  ~Planner();
  Planner(Planner&&) noexcept;
  Planner& operator=(Planner&&) noexcept;
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// Plans one request. Thread-safe. Throws Error for a request that does
  /// not fit the cache (an unknown robot or variable, a value out of range,
  /// a bad time limit or obstacle); an infeasible problem is a Result.
  Result plan(const Request& request) const;

  const std::string& path() const;
  std::vector<RobotInfo> robots() const;
  /// The variables' names ("operation/input") and their number of values.
  std::vector<std::pair<std::string, std::uint64_t>> variables() const;
  std::vector<std::string> operations() const;
  /// Whether the cache holds the geometry obstacle boxes need.
  bool has_geometry() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teamgrasp
