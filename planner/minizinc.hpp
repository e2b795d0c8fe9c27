#pragma once
/// \file The CSP as a MiniZinc model (teamgrasp.mzn) and its data
/// (teamgrasp.dzn), for a general solver (Gecode through MiniZinc), and a
/// reader of the solver's output. Standard library only.
///
/// The model, one-based throughout (value i of a variable is cache value i-1):
///
///  - x[v] in 1..n[v]: the value of every variable;
///  - collision constraints: for every pair (a, b) of variables of one
///    operation, `table([x[a], x[b]], T<k>)` with the allowed pairs (a positive
///    table: domain consistent in Gecode);
///  - grasp keys: g[v] = G<v>[x[v]], the key of v's value (keys renumbered
///    1..NG in ascending order; element constraints, domain consistent);
///  - transfers: for every consumer variable c (k-th target) and every
///    variable s of its producing operation (option j), a 0/1 flag keep[j],
///    h[j] in 0..NG the key kept (0: none), and `transfer(g[s], g[c], h[j],
///    keep[j], S<j>, C<j>)`, the conjunction of `table([g[s], h[j], keep[j]],
///    S<j>)` and `table([g[c], h[j]], C<j>)`: S<j> holds (k, 0, 0) for every key k of s
///    and (k, k, 1) for every key s and c share, C<j> (k, 0) for every key of
///    c and (k, k) for the shared keys. keep[j] = 1 is removed as soon as the
///    two domains share no key, and once keep[j] = 1 both variables are
///    pruned to shared keys (hence values); x - g - h - g - x is a tree, so
///    this prunes as one table over (source value, consumer value, keep)
///    with every keep = 0 pair would, at tuples linear in the keys instead of
///    values x values (4 M per transfer option on the chair's default cache).
///    t[k] in 0..m is the option kept (0 = regrasp), keep[j] = (t[k] = i);
///  - the team (planner/team.hpp): y[v] = Y<v>[x[v]] the robot type of v's
///    value; w[k] = the type of the kept source of target k (0 when none);
///    at every operation o, `global_cardinality` over the types of o's inputs
///    and the w of the targets carried through o, at most team[r] of type r;
///  - regrasps = targets - sum(keep), minimised;
///  - search: the keep flags first, 1 before 0 (transfers before regrasps),
///    then x by first_fail, indomain_min.
///
/// Output lines: `regrasps=N`, `x=[...]`, `t=[...]` per solution; MiniZinc
/// prints `----------` after each solution and `==========` when the last
/// one is proven optimal.
#include <cstdint>
#include <functional>
#include <string>

#include "planner/csp.hpp"

namespace teamgrasp::planner {

struct MiniZincStats {
  int collision_tables = 0;            ///< linked variable pairs
  std::uint64_t collision_tuples = 0;  ///< allowed pairs over all collision tables
  int transfer_options = 0;            ///< keep flags
  std::uint64_t transfer_tuples = 0;   ///< tuples over all transfer tables
};

struct MiniZincExport {
  std::string model;  ///< teamgrasp.mzn
  std::string data;   ///< teamgrasp.dzn
  MiniZincStats stats;
};

/// The model and data of a CSP.
MiniZincExport minizinc_export(const Csp& csp);

/// Writes DIR/teamgrasp.mzn and DIR/teamgrasp.dzn, each through a temporary
/// file (formats::TemporaryFile) renamed into place once both are written.
/// Throws formats::WriteError (a std::runtime_error) when a file cannot be
/// written.
MiniZincStats write_minizinc(const Csp& csp, const std::string& dir);

/// What a MiniZinc run printed.
struct MiniZincOutcome {
  int solutions = 0;   ///< `----------` lines
  int regrasps = -1;   ///< the objective of the LAST solution printed (-1: none)
  bool optimal = false;       ///< `==========` printed: the last solution is a proven optimum
  bool unsatisfiable = false; ///< `=====UNSATISFIABLE=====` printed
};
MiniZincOutcome parse_minizinc_output(const std::string& output);
/// The same for any solver's stream of solutions (`----------` after each,
/// `==========` once the last is proven, `=====UNSATISFIABLE=====`):
/// `regrasps_of` reads the objective from one of a solution's lines, returning
/// false for lines that do not hold it (and -1 into `regrasps` when the line
/// holds it unreadably). `initial` is a solution's objective when none of its
/// lines hold one.
MiniZincOutcome parse_solutions(const std::string& output,
                                const std::function<bool(const std::string& line, int& regrasps)>& regrasps_of,
                                int initial = -1);

}  // namespace teamgrasp::planner
