#pragma once
/// \file The CSP of a problem, as a read-only view over a cache file's tables
/// (or over tables a test or benchmark made): variables, value grasp keys,
/// packed collision rows and the possible transfers.
///
/// A Csp is immutable and safe to share between threads; solvers keep their
/// mutable state in their own workspaces.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "formats/cache.hpp"
#include "formats/cache_view.hpp"
#include "planner/bitset.hpp"

namespace teamgrasp::planner {

/// Words per domain or row for n values: ceil(n / 512) * 8 (64-byte rows).
std::uint32_t padded_words(std::uint32_t n);

/// Memory for the tables of Csp::restricted, kept for the next request: a
/// table set goes back to the pool when the restricted CSP that used it is
/// destroyed, and its vectors keep their capacity, so that a planner serving
/// many requests does not fault in fresh pages for each (on a VM a first
/// touch of a 4 kB page costs about 11 us). Thread-safe; must outlive the
/// CSPs made with it.
class TablePool {
 public:
  using Tables = std::vector<std::vector<std::uint64_t>>;
  std::shared_ptr<Tables> take();

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<Tables>> free_;
};

/// One kind of robot of the team: `count` identical robots, team-wide
/// indices first_index .. first_index + count - 1.
struct TeamType {
  std::string name;
  int count = 1;
  int first_index = 0;
  /// Each robot's number within the type in the cache's team ("youbot_2" is
  /// number 2): 0 .. count - 1, unless robots were made unavailable
  /// (Csp::restricted). Empty means 0 .. count - 1.
  std::vector<int> numbers;
  /// Team-wide index of the type's first robot in the cache's team.
  int cache_first_index = 0;
  int number(int k) const { return numbers.empty() ? k : numbers[static_cast<std::size_t>(k)]; }
};

struct CspVariable {
  int operation = -1;
  int input = -1;
  std::uint32_t size = 0;              ///< number of values
  const std::uint32_t* grasp = nullptr; ///< grasp key of each value, ascending (a key implies the robot type)
  const std::uint32_t* type = nullptr;  ///< robot type of each value
  int producer = -1;                   ///< operation whose output this input is, -1 for a part
  std::string name;
};

struct CspOperation {
  int first_variable = 0, variable_count = 0;
  int consumer = -1;           ///< operation that consumes the output, -1 for the last
  int consumer_variable = -1;  ///< the consumer's variable for this output
  std::string name;
};

/// A transfer constraint t(source, consumer): the consumer variable's value
/// holds the same part with the same grasp as the source variable's value.
struct TransferConstraint {
  int source = -1;    ///< a variable of the producing operation
  int consumer = -1;  ///< the consumer operation's variable for that output
  bool operator==(const TransferConstraint&) const = default;
};

class Csp {
 public:
  int variable_count() const { return static_cast<int>(vars_.size()); }
  int operation_count() const { return static_cast<int>(ops_.size()); }
  const CspVariable& variable(int v) const { return vars_[v]; }
  const CspOperation& operation(int o) const { return ops_[o]; }
  std::uint32_t words(int v) const { return padded_words(vars_[v].size); }

  /// Whether a and b share a collision constraint (same operation, a != b).
  bool linked(int a, int b) const { return a != b && vars_[a].operation == vars_[b].operation; }
  /// Row i of the table of (a, b): bit j set when a = i and b = j are compatible.
  /// \pre linked(a, b); the row has words(b) words.
  const std::uint64_t* row(int a, int b, std::uint32_t i) const {
    const Table& t = tables_[row_block_[a] + local_[b]];
    return t.base + static_cast<std::size_t>(i) * t.stride;
  }
  bool compatible(int a, std::uint32_t i, int b, std::uint32_t j) const {
    return (row(a, b, i)[j / 64] >> (j % 64)) & 1u;
  }
  /// Values of v whose grasp key is g: [first, last).
  std::pair<std::uint32_t, std::uint32_t> grasp_range(int v, std::uint32_t g) const;

  /// The consumer variables (one per consumed output) in operation order.
  const std::vector<int>& transfer_targets() const { return targets_; }

  // ---- the team ----
  int type_count() const { return static_cast<int>(team_.size()); }
  const TeamType& team_type(int t) const { return team_[t]; }
  /// Robots in the whole team.
  int team_size() const;
  /// Values of v held by a robot of type t.
  const Bitset& type_mask(int v, int t) const { return masks_[static_cast<std::size_t>(v) * team_.size() + t]; }
  /// The transfer targets (consumer variables) whose output is produced
  /// before operation o and consumed after it: a robot that keeps such a
  /// grasp is busy carrying through o.
  const std::vector<int>& spanning(int o) const { return spanning_[o]; }
  /// Every possible transfer constraint into a consumer variable: one per
  /// variable of the producing operation.
  std::vector<TransferConstraint> transfer_options(int consumer_variable) const;
  /// Whether the assignment satisfies a transfer constraint.
  bool transfer_holds(const TransferConstraint& t, std::uint32_t source_value, std::uint32_t consumer_value) const {
    return vars_[t.source].grasp[source_value] == vars_[t.consumer].grasp[consumer_value];
  }

  /// The cache's index of value i of variable v: i itself, unless values
  /// were taken out (restricted).
  std::uint32_t cache_value(int v, std::uint32_t i) const {
    return origin_ && !(*origin_)[v].empty() ? (*origin_)[v][i] : i;
  }

  /// The same CSP with fewer values and robots, for a request's online
  /// changes: `keep[v]` (size of v, or empty for all) says which values of v
  /// stay, renumbered in order (cache_value maps them back);
  /// `unavailable[t]` lists robot numbers of type t that take no part (the
  /// type's count shrinks; a type may drop to no robot). Tables of variables
  /// that lose no value are shared, the others copied with the columns and
  /// rows left out; a variable may be left with no value. Throws
  /// std::invalid_argument for a keep of the wrong size or an unknown number.
  /// `pool`, when given, lends the tables' memory.
  Csp restricted(const std::vector<Bitset>& keep, const std::vector<std::vector<int>>& unavailable,
                 TablePool* pool = nullptr) const;

  /// Builds the CSP over a cache's view; the reader must outlive the Csp.
  /// Throws formats::CacheError when a section is missing or inconsistent
  /// (the reader's form makes the view itself).
  static Csp from_cache(const formats::CacheView& view);
  static Csp from_cache(const formats::CacheReader& reader);

  /// Builder for CSPs made in memory (tests, benchmarks). Tables and keys are
  /// owned by the Csp.
  struct Spec {
    struct Op {
      std::vector<std::vector<std::uint32_t>> grasps;  ///< per input: grasp key per value (ascending)
      std::vector<int> producer;                       ///< per input: producing operation or -1
    };
    std::vector<Op> ops;
    /// Robots per type (empty: one type of 64 robots, i.e. no team limit).
    std::vector<int> team;
    /// types[op][input][value]: the robot type of each value (empty: all type 0).
    /// Keys of values of different types must differ (a key implies its type).
    std::vector<std::vector<std::vector<std::uint32_t>>> types;
    /// compatible(op, input_a, i, input_b, j), queried for input_a < input_b.
    std::function<bool(int, int, std::uint32_t, int, std::uint32_t)> compatible;
  };
  static Csp from_spec(const Spec& spec);

 private:
  struct Table {
    const std::uint64_t* base = nullptr;
    std::uint32_t stride = 0;
  };
  void finish();
  /// Sizes the table index from ops_ and vars_ (each operation's variables
  /// contiguous, in order). Throws std::invalid_argument otherwise.
  void make_index();
  Table& table(std::size_t a, std::size_t b) { return tables_[row_block_[a] + local_[b]]; }
  std::vector<CspVariable> vars_;
  std::vector<CspOperation> ops_;
  // The table index, block-diagonal by operation (only variables of one
  // operation share a table): operation o with k variables has a k x k block;
  // variable a's row of its block starts at row_block_[a], and b's column in
  // it is local_[b], its place within its operation. Its size is the sum of
  // k^2 over the operations, which the tables themselves outgrow.
  std::vector<Table> tables_;
  std::vector<std::size_t> row_block_;
  std::vector<std::uint32_t> local_;
  std::vector<int> targets_;
  std::vector<TeamType> team_;
  std::vector<Bitset> masks_;                 // V x types
  std::vector<std::vector<int>> spanning_;    // per operation
  std::shared_ptr<std::vector<std::vector<std::uint32_t>>> owned_types_;
  std::shared_ptr<std::vector<std::vector<std::uint64_t>>> owned_tables_;
  std::shared_ptr<std::vector<std::vector<std::uint32_t>>> owned_keys_;
  std::shared_ptr<std::vector<std::vector<std::uint32_t>>> origin_;  // per variable, or empty
  // Further tables, keys and types of restricted() copies (their own and the
  // ones they share with the Csp they came from).
  std::vector<std::shared_ptr<const void>> keep_alive_;
};

/// The team a cache describes (its `type.*` metadata, or one type of
/// `robot_count` robots). Throws formats::CacheError on bad metadata.
std::vector<TeamType> read_team(const formats::CacheReader& reader);
std::vector<TeamType> read_team(const formats::CacheView& view);

}  // namespace teamgrasp::planner
