#pragma once
/// \file The exact optimum under the team limits.
///
/// Without team limits the problem decomposes over the assembly tree: each
/// operation is a clique, and a transfer links an operation only to its
/// consumer. A dynamic program over the tree computes, for every operation o,
/// the fewest regrasps in o's subtree when o's output is not transferred and
/// when it is held by each grasp key (a key implies the robot type); each
/// entry comes from complete searches of o alone with its children's values
/// restricted by a budget of regrasps (the operation tables of exact.cpp).
///
/// Team limits couple the subtrees in time: a robot that carries the output
/// of p to its consumer c is busy at every operation between them, which may
/// belong to any subtree. The exact search is a best-first branch and bound
/// over the status of each transfer (free, not kept, kept by a robot of type
/// t). A node fixes some statuses; its bound is the dynamic program with
/// every operation's caps reduced by the carriers its fixed transfers put
/// there, and the free transfers' carriers ignored (a relaxation, so the bound
/// is a true lower bound). When the node's optimal plan fits the team, it is
/// optimal (best-first: no open node has a lower bound); otherwise the search
/// branches on a free transfer whose carrier overfills an operation: not
/// kept, or kept by each type. Propagation first marks "not kept" every free
/// transfer that passes through an operation already full with its inputs
/// and fixed carriers.
///
/// Cost: one dynamic program per node, O(operations) complete searches per
/// regrasp level (memoised per operation on the statuses and caps of its
/// subtree); nodes: at most the product over the transfers branched on of
/// (1 + types) — exponential only in the number of outputs carried at once
/// through operations the relaxation overfills; a chain, or a team that
/// always has a robot to spare, needs one node. Within a table entry, each
/// grasp key of the output is first sought by changing one value of one of
/// the last solutions found (bit tests against the rows and the team caps),
/// and searched for only when that fails: on the chair's default cache 330
/// complete searches instead of 3,655.
#include "planner/search.hpp"

namespace teamgrasp::planner {

/// Termination: "optimum proven", "time limit" or "infeasible".
PlanResult plan_exact(const Csp& csp, const PlanOptions& opt);

namespace detail {
void exact_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res);
}  // namespace detail

}  // namespace teamgrasp::planner
