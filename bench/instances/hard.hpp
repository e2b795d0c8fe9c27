#pragma once
/// \file Hard synthetic grasp-planning CSPs whose optimum is known by
/// construction, for the tests (HardInstances.*), teamgrasp-bench hard and
/// other solvers' comparisons (a MiniZinc model reads the same fields).
///
/// The API, all in namespace teamgrasp::instances:
///
///   std::vector<Instance> small_instances();   // brute-force size (oracle.hpp)
///   std::vector<Instance> bench_instances();   // larger, same families
///   Instance i = ...;
///   i.name, i.optimum                           // the fewest regrasps, known
///   i.ops[o][k].key / .type / .producer         // the values of input k of operation o
///   i.team                                      // robots per type (empty: no limit)
///   i.compatible(o, a, ia, b, ib)               // the generating collision predicate
///   i.transfer_allowed(so, sk, si, co, ck, ci)  // the generating transfer predicate
///   planner::Csp csp = i.csp();                 // the same CSP through Csp::from_spec
///
/// The model (the planner's, restated): operations run in index order; each
/// input k of operation o takes one value i in [0, ops[o][k].key.size()).
/// Two inputs of one operation must be compatible(o, a, i, b, j). An input fed
/// by operation p (producer >= 0) may keep the grasp of one input s of p:
/// the transfer holds when transfer_allowed(p, s, value of s, o, k, value of
/// k) (the grasp keys are equal); every fed input without a transfer is a
/// regrasp, and the objective is the fewest regrasps. Team limits: at every
/// operation o and robot type t, (inputs of o whose value has type t) +
/// (transfers from p to c with p < o < c whose source value has type t) <=
/// team[t]: a robot that keeps its grasp is busy until the consumer.
///
/// How the optimum is known: a planted plan (planted_value, planted_source)
/// satisfies every constraint, so optimum <= its regrasps; and its regrasps
/// are exactly one per certificate, a set of transfers that cannot all be
/// kept whatever the other values (the certificates are disjoint), so
/// optimum >= that count. Certificates:
///  - collision gadget (p, o): the transfer from p into o's input c and o's
///    own output's transfer (into q) cannot both hold:
///    every value of c whose key p has is incompatible with every value of
///    another input of o whose key q's input has, and c's p-keys are not
///    among q's input's keys;
///  - team-forced transfer: its carrier waits through an operation whose
///    inputs alone need every robot of each type the carrier could be;
///  - team pair: two carriers wait through one operation that has one robot
///    free (one robot type).
/// Beyond the planted pairs the tables are random and tight (a density of
/// compatible pairs), which never changes the optimum.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "planner/csp.hpp"

namespace teamgrasp::instances {

struct Input {
  int producer = -1;                ///< producing operation, -1 for a part
  std::vector<std::uint32_t> key;   ///< grasp key per value, ascending
  std::vector<std::uint32_t> type;  ///< robot type per value (a key implies its type)
};

struct Instance {
  std::string name, family, description;
  std::vector<std::vector<Input>> ops;  ///< ops[o][k]; a producer's index is below its consumer's
  std::vector<int> team;                ///< robots per type; empty: no team limit
  int optimum = -1;                     ///< the fewest regrasps (known by construction)
  int certificates_collision = 0, certificates_team = 0;  ///< how the lower bound is made
  bool small = false;                   ///< small enough for the brute-force oracle
  /// The generating collision predicate (symmetric; a != b, same operation).
  /// Reads only the generator's own data, never a Csp.
  std::function<bool(int o, int a, std::uint32_t i, int b, std::uint32_t j)> compatible;
  /// The generating transfer predicate: input ck of operation co (fed by so)
  /// at value ci keeps the grasp of input sk of so at value si.
  bool transfer_allowed(int so, int sk, std::uint32_t si, int co, int ck, std::uint32_t ci) const {
    return ops[so][sk].key[si] == ops[co][ck].key[ci];
  }
  /// The planted plan: a value per input, and per fed input the producer's
  /// input whose grasp it keeps (-1: regrasp).
  std::vector<std::vector<int>> planted_value, planted_source;

  int operation_count() const { return static_cast<int>(ops.size()); }
  int variable_count() const;
  int transfer_count() const;  ///< fed inputs (the regrasps of the all-regrasps plan)
  /// The CSP spec (variables operation-major, inputs in order) and the CSP.
  planner::Csp::Spec spec() const;
  planner::Csp csp() const { return planner::Csp::from_spec(spec()); }
  /// Variable index of input k of operation o in csp().
  int variable(int o, int k) const;
};

/// What a generated instance looks like; exposed for tests and other families.
struct Blueprint {
  std::string name, family, description;
  std::vector<int> consumer;                  ///< per operation: consumer, -1 for the last (index order)
  std::vector<int> parts;                     ///< per operation: part inputs (after the fed ones)
  std::vector<std::vector<int>> part_types;   ///< per operation: types its parts may have (empty: {0})
  std::vector<std::vector<int>> fresh_types;  ///< per operation: types of its fed inputs' own keys (empty: {0})
  int values = 6;          ///< values per input
  int keys = 3;            ///< distinct own keys per input
  double density = 0.45;   ///< compatible fraction of the random pairs
  double match = 0.5;      ///< fraction of a fed input's values that take a key of its producer
  std::vector<int> team;   ///< empty: no limit
  /// Collision gadgets (p, o): the transfer from p into o and o's own
  /// output's transfer cannot both hold (o must have a consumer).
  std::vector<std::pair<int, int>> gadgets;
  std::vector<int> forced;                     ///< producers whose output's transfer the team rules out
  std::vector<std::pair<int, int>> team_pairs; ///< producers whose carriers cannot both wait
  std::uint64_t seed = 1;
  bool small = false;
};

/// Builds the instance (draws again, up to 200 times, until the planted plan
/// fits the team); throws std::logic_error when a certificate does not hold
/// by the blueprint's structure or the planted plan breaks a constraint.
Instance generate(const Blueprint& b);

std::vector<Instance> small_instances();
std::vector<Instance> bench_instances();

}  // namespace teamgrasp::instances
