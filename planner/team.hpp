#pragma once
/// \file The team in the CSP: robot availability and robot identities.
///
/// Operations run one at a time in the problem's order. A robot that keeps
/// its grasp on the output of operation p for its consumer c is busy from p
/// until c: it carries through every operation strictly between them and can
/// take no input there. At every operation o and for every robot type t,
///
///     (inputs of o held by type t) + (carriers of type t passing through o) <= count(t).
///
/// A carrier's type is the type of the value of its transfer's source (a
/// transfer keeps grasp, hence robot and type). The limit is a constraint of
/// the CSP: capacity groups (an operation's inputs plus the sources of the
/// transfers that pass through it) with a cap per type, which the complete
/// search filters forward and min-conflicts counts as conflicts.
#include <string>
#include <vector>

#include "planner/search.hpp"

namespace teamgrasp::planner {

/// At most cap[t] of `vars` may take a value of type t.
struct CapacityGroup {
  int operation = -1;     ///< the operation whose robots these are
  std::vector<int> vars;  ///< its inputs, then the sources carried through it
  std::vector<int> cap;   ///< per type
};

/// The groups of a search over `vars` with the transfer constraints T: one
/// per operation that has a variable in `vars`, holding those variables and
/// the sources (in `vars`) of the transfers of T that pass through it. The
/// caps are the team's counts less `reserved[o][t]` (robots of type t taken
/// at o by carriers outside the search), when given.
std::vector<CapacityGroup> capacity_groups(const Csp& csp, const std::vector<int>& vars,
                                           const std::vector<TransferConstraint>& T,
                                           const std::vector<std::vector<int>>* reserved = nullptr);

/// Robots of each type in use at each operation: usage[o][t].
std::vector<std::vector<int>> team_usage(const Csp& csp, const Assignment& values,
                                         const std::vector<TransferConstraint>& transfers);

/// Whether the team can carry out the plan (no operation needs more robots
/// of a type than the team has); `why` names the first operation that does.
bool team_fits(const Csp& csp, const Assignment& values, const std::vector<TransferConstraint>& transfers,
               std::string* why = nullptr);

/// Whether the transfers alone, whatever the types, already need more robots
/// than the team has at some operation (inputs + carriers > team size).
bool transfers_exceed_team(const Csp& csp, const std::vector<TransferConstraint>& transfers);

/// Team-wide robot index -> (type, number within the type) and its name
/// ("<type>_<number>"). With robots unavailable (Csp::restricted) the
/// indices of the CSP's team skip them, while numbers, names and
/// cache_index stay those of the cache's whole team.
struct RobotId {
  int team_index = -1, type = -1, index = -1;
  int cache_index = -1;  ///< team-wide index in the cache's team (what plan files hold)
  std::string name;
};
RobotId robot_id(const Csp& csp, int team_index);

/// What a carrying robot does between two operations.
struct Carry {
  int robot = -1;          ///< team-wide index
  int target = -1;         ///< the consumer variable it will hold
  int from_operation = -1, to_operation = -1;
  std::vector<int> through;  ///< the operations it waits through (strictly between)
};

/// Robot identities for a plan: a transfer keeps its robot; every other input
/// takes the lowest free robot of its value's type. A robot carrying an
/// assembly is busy until its consumer.
struct RobotAssignment {
  std::vector<int> robot_of;  ///< per variable: team-wide index
  std::vector<Carry> carries;
};

/// Assigns robots; returns false (with `why` naming the operation and the
/// type) when the team is too small for the plan, which never happens for a
/// plan that satisfies team_fits.
bool assign_robots(const Csp& csp, const Plan& plan, RobotAssignment& out, std::string* why = nullptr);

}  // namespace teamgrasp::planner
