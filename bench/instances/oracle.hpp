#pragma once
/// \file The brute-force oracle of the hard instances: it reads only the
/// instance's generating data (keys, types, the team and the compatible
/// predicate), never a Csp, its packed tables, compatible() or
/// transfer_options(), and re-implements the team limits by counting.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hard.hpp"

namespace teamgrasp::instances {

/// choice[p]: the input of operation p whose robot keeps its grasp into
/// p's consumer, -1 for a regrasp (or for the last operation).
using Choice = std::vector<int>;
using Values = std::vector<std::vector<int>>;  ///< values[o][k]

/// Robots of type t in use at operation o (inputs plus carriers waiting).
std::vector<std::vector<int>> usage(const Instance& in, const Values& values, const Choice& choice);
/// Whether the usage stays within the team (always, without a team).
bool team_fits(const Instance& in, const Values& values, const Choice& choice, std::string* why = nullptr);

struct OracleResult {
  int optimum = -1;         ///< -1: no plan (or not finished)
  bool finished = false;    ///< false: the node cap ran out first
  std::uint64_t nodes = 0;  ///< values tried
  Values values;            ///< an optimal plan
  Choice choice;
};
/// Depth-first enumeration of every value and every transfer choice
/// (decided at the producer, so the carriers are known at the operations
/// they wait through), pruned only by constraint checks and the best count.
OracleResult brute_force(const Instance& in, std::uint64_t max_nodes = 200'000'000);

/// The independent check of a planner's plan: values per variable in the
/// Csp's order (operation-major), transfers as (source, consumer) variable
/// indices, and the regrasps it claims.
bool check(const Instance& in, const std::vector<std::int32_t>& values,
           const std::vector<std::pair<int, int>>& transfers, int regrasps, std::string* why = nullptr);

}  // namespace teamgrasp::instances
