#include "planner/exact.hpp"

#include <algorithm>
#include <map>
#include <memory>
#include <queue>
#include <unordered_map>

#include "planner/complete.hpp"
#include "planner/team.hpp"

namespace teamgrasp::planner {

namespace {

using detail::kInf;

constexpr int kFree = -1;  // status of a transfer: free (the relaxation decides)
constexpr int kNone = -2;  // not kept (a regrasp); t >= 0: kept by a robot of type t

struct Witness {
  Assignment values;  // full-size, only this operation's variables set
  int source = -1;    // for a key witness: the variable holding that grasp
};

struct OpTable {
  int none = kInf;  // min regrasps in the subtree, output not transferred
  Witness none_witness;
  std::unordered_map<std::uint32_t, int> key;  // grasp key of the output's transfer -> min regrasps
  std::unordered_map<std::uint32_t, Witness> key_witness;
};

enum class DpOutcome { Solved, Infeasible, BudgetOut };

// The children of an operation (its variables fed by an earlier operation)
// and what their values cost in regrasps.
struct ChildCosts {
  std::vector<int> vars;
  std::vector<std::vector<int>> cost;  // per child variable: the cost of each of its values (kInf: not allowed)
  std::vector<int> cap;                // per child variable: the most regrasps worth allowing it
  int kmax = 0;                        // the sum of the caps
};

// The grasp keys that matter in an operation's table: those the consumer's
// variable can take (of the kept type). A flag per grasp id up to the
// largest the operation's variables hold (every variable's grasp ids are
// sorted), looked up at every value of the table's searches, when the ids
// are dense, as a cache's are (type-major, from 0); a sorted list when they
// are not (a Csp::Spec may use any 32-bit keys: the hard instances put the
// type in the top bits, and a flag array of 16 MB per table entry cost them
// milliseconds).
class RelevantKeys {
 public:
  RelevantKeys(const Csp& csp, const std::vector<int>& vars, int cv, const std::vector<int>& status) {
    std::uint32_t top = 0;
    std::size_t values = 0;
    for (int v : vars) {
      values += csp.variable(v).size;
      if (csp.variable(v).size) top = std::max(top, csp.variable(v).grasp[csp.variable(v).size - 1]);
    }
    dense_ = top <= 16 * values + 4096;
    flag_.assign(dense_ ? static_cast<std::size_t>(top) + 1 : 0, 0);
    if (cv >= 0 && status[cv] != kNone)
      for (std::uint32_t i = 0; i < csp.variable(cv).size; ++i)
        if (status[cv] == kFree || static_cast<int>(csp.variable(cv).type[i]) == status[cv]) {
          const auto g = csp.variable(cv).grasp[i];
          if (!dense_) list_.push_back(g);
          else if (g < flag_.size()) flag_[g] = 1;  // a larger id is no key of these variables
        }
    std::sort(list_.begin(), list_.end());
    list_.erase(std::unique(list_.begin(), list_.end()), list_.end());
  }

  bool operator()(std::uint32_t g) const {
    return dense_ ? g < flag_.size() && flag_[g] : std::binary_search(list_.begin(), list_.end(), g);
  }

 private:
  bool dense_ = false;
  std::vector<char> flag_;
  std::vector<std::uint32_t> list_;
};

// The distinct relevant keys of the variables: the table is complete once
// it has them all.
std::size_t count_open_keys(const Csp& csp, const std::vector<int>& vars, const RelevantKeys& relevant) {
  std::size_t open_keys = 0;
  for (int v : vars) {
    std::uint32_t prev = UINT32_MAX;
    for (std::uint32_t i = 0; i < csp.variable(v).size; ++i) {
      const auto g = csp.variable(v).grasp[i];
      if (g != prev && relevant(g)) ++open_keys;
      prev = g;
    }
  }
  return open_keys;
}

// The searches that fill one operation's table, level by level: at level k,
// every allocation of k regrasps to the children (within their caps) limits
// the children's domains, one search of the operation's variables gives a
// solution of k regrasps, and the relevant keys not yet reached are then
// sought one by one under the same domains.
class TableSearch {
 public:
  TableSearch(const Csp& csp, const std::vector<int>& vars, const ChildCosts& children, const RelevantKeys& relevant,
              const std::vector<CapacityGroup>& groups, const ValueOrders& orders, const Budget& budget,
              SearchStats& stats, OpTable& me)
      : csp_(csp), vars_(vars), children_(children), relevant_(relevant), groups_(groups), budget_(budget),
        stats_(stats), me_(me), searcher_(csp, vars, {}, orders, &groups), alloc_(children.vars.size(), 0) {}

  // Levels k = 0 .. kmax, until the table has its `none` entry and every key.
  DpOutcome run(std::size_t open_keys) {
    for (int k = 0; k <= children_.kmax; ++k) {
      if (budget_.expired()) return DpOutcome::BudgetOut;
      out_of_budget_ = false;
      each_allocation(0, k, k);
      if (out_of_budget_) return DpOutcome::BudgetOut;
      if (me_.none != kInf && me_.key.size() == open_keys) break;
    }
    return DpOutcome::Solved;
  }

 private:
  // The newest solutions found with one allocation's domains that key
  // repairs start from: at most this many.
  static constexpr std::size_t kBases = 8;

  // Many small searches may each stop before their own clock check (every
  // 256 nodes): the loops look at the budget themselves.
  bool expired() { return (++ticks_ & 15) == 0 ? budget_.expired() : false; }

  // Every allocation of `left` more regrasps to the children from c on
  // (within their caps), each searched at level k.
  void each_allocation(std::size_t c, int left, int k) {
    if (out_of_budget_) return;
    if (expired()) {
      out_of_budget_ = true;
      return;
    }
    if (c == children_.vars.size()) {
      if (left == 0) solve_allocation(k);
      return;
    }
    for (int b = 0; b <= std::min(left, children_.cap[c]); ++b) {
      alloc_[c] = b;
      each_allocation(c + 1, left - b, k);
    }
  }

  // One allocation: the children's values within it, a search of the
  // operation's variables, then the keys not yet reached.
  void solve_allocation(int k) {
    std::vector<Bitset> dom(csp_.variable_count());
    for (std::size_t j = 0; j < children_.vars.size(); ++j) {
      const int x = children_.vars[j];
      dom[x] = Bitset(csp_.variable(x).size);
      for (std::uint32_t i = 0; i < csp_.variable(x).size; ++i)
        if (children_.cost[j][i] <= alloc_[j]) dom[x].set(i);
      if (dom[x].none()) return;
    }
    Assignment A;
    const auto s = searcher_.solve(&dom, A, budget_, &stats_);
    if (s == SearchStatus::BudgetOut) {
      out_of_budget_ = true;
      return;
    }
    if (s == SearchStatus::Infeasible) return;
    if (me_.none == kInf) {
      me_.none = k;
      me_.none_witness = Witness{A, -1};
    }
    mark(A, k);
    reach_keys(dom, A, k);
  }

  // Keys not yet reached: ask for them one by one (one assignment reused: a
  // search writes every one of vars when it solves). Most are reached by
  // changing one value of a solution already found with these domains
  // (`bases`, from A on): u takes a value of the key that every other value
  // and the team caps accept, checked bit by bit (on the chair's default
  // cache 3,388 of 3,651 keys, each a search of about 3 nodes before); only
  // the others are searched.
  void reach_keys(const std::vector<Bitset>& dom, const Assignment& A, int k) {
    Assignment B;
    std::vector<Assignment> bases{A};  // the newest solutions found with these domains, at most kBases
    for (int u : vars_) {
      const auto& var = csp_.variable(u);
      std::uint32_t i = 0;
      while (i < var.size) {
        const auto g = var.grasp[i];
        const std::uint32_t first = i;
        while (i < var.size && var.grasp[i] == g) ++i;  // the values of grasp g: [first, i)
        const std::uint32_t last = i;
        if (!relevant_(g) || me_.key.count(g)) continue;
        if (budget_.expired()) {
          out_of_budget_ = true;
          return;
        }
        if (dom[u].size() != 0 && dom[u].find_next(first) >= last) continue;
        if (repaired(bases, dom, u, first, last, B)) {
          reach(g, B, u, k);
          continue;
        }
        const auto s = searcher_.solve(&dom, B, budget_, &stats_, u, first, last);
        if (s == SearchStatus::BudgetOut) {
          out_of_budget_ = true;
          return;
        }
        if (s == SearchStatus::Solved) {
          reach(g, B, u, k);
          // The next repairs start from the newest solutions.
          if (bases.size() == kBases) bases.erase(bases.begin());
          bases.push_back(B);
        }
      }
    }
  }

  // Whether u can take a value in [first, last) in one of the bases, the
  // newest first; B is that base with u's value changed.
  bool repaired(const std::vector<Assignment>& bases, const std::vector<Bitset>& dom, int u, std::uint32_t first,
                std::uint32_t last, Assignment& B) const {
    for (auto it = bases.rbegin(); it != bases.rend(); ++it)
      if (repaired_from(*it, dom, u, first, last, B)) return true;
    return false;
  }

  bool repaired_from(const Assignment& base, const std::vector<Bitset>& dom, int u, std::uint32_t first,
                     std::uint32_t last, Assignment& B) const {
    for (std::uint32_t val = first; val < last; ++val) {
      if (dom[u].size() != 0 && !dom[u].test(val)) continue;
      if (!compatible_with(base, u, val) || !within_caps(base, u, val)) continue;
      B = base;
      B[u] = static_cast<std::int32_t>(val);
      return true;
    }
    return false;
  }

  // Whether u = val is compatible with every other value of base.
  bool compatible_with(const Assignment& base, int u, std::uint32_t val) const {
    for (int w : vars_)
      if (w != u && !csp_.compatible(u, val, w, static_cast<std::uint32_t>(base[w]))) return false;
    return true;
  }

  // Whether u = val keeps every group of u within its team caps, the other
  // values those of base.
  bool within_caps(const Assignment& base, int u, std::uint32_t val) const {
    const int t = static_cast<int>(csp_.variable(u).type[val]);
    const int was = static_cast<int>(csp_.variable(u).type[static_cast<std::uint32_t>(base[u])]);
    for (const auto& grp : groups_) {
      if (t == was || std::find(grp.vars.begin(), grp.vars.end(), u) == grp.vars.end()) continue;
      int used = 0;  // values of type t in the group once u takes val
      for (int m : grp.vars)
        if (m == u || static_cast<int>(csp_.variable(m).type[static_cast<std::uint32_t>(base[m])]) == t) ++used;
      if (used > grp.cap[t]) return false;
    }
    return true;
  }

  // Key g reached at level k by B, through u's value.
  void reach(std::uint32_t g, const Assignment& B, int u, int k) {
    me_.key[g] = k;
    me_.key_witness[g] = Witness{B, u};
    mark(B, k);
  }

  // Every relevant key of A's values not yet in the table: reached at `level`.
  void mark(const Assignment& A, int level) {
    for (int v : vars_) {
      const auto g = csp_.variable(v).grasp[A[v]];
      if (!relevant_(g) || me_.key.count(g)) continue;
      me_.key[g] = level;
      me_.key_witness[g] = Witness{A, v};
    }
  }

  const Csp& csp_;
  const std::vector<int>& vars_;
  const ChildCosts& children_;
  const RelevantKeys& relevant_;
  const std::vector<CapacityGroup>& groups_;
  const Budget& budget_;
  SearchStats& stats_;
  OpTable& me_;
  // One searcher for the operation's variables: the many searches differ
  // only in their domains.
  CompleteSearch searcher_;
  std::vector<int> alloc_;  // per child: the regrasps of the allocation being built
  std::uint64_t ticks_ = 0;
  bool out_of_budget_ = false;
};

// The dynamic program over the assembly tree for one branch-and-bound node:
// statuses of the transfers (per consumer variable) and the robots of each
// type reserved at each operation by the transfers kept.
class TreeDp {
 public:
  TreeDp(const Csp& csp, const PlanOptions& opt, const Budget& budget, SearchStats& stats)
      : csp_(csp), opt_(opt), budget_(budget), stats_(stats), orders_(draw_value_orders(csp, opt.seed)),
        memo_(csp.operation_count()) {
    const int O = csp.operation_count();
    // Per operation: the operations of its subtree and the consumer variables inside it.
    subtree_ops_.resize(O);
    subtree_targets_.resize(O);
    for (int o = 0; o < O; ++o) {
      subtree_ops_[o].push_back(o);
      for (int k = 0; k < csp.operation(o).variable_count; ++k) {
        const int x = csp.operation(o).first_variable + k;
        const int p = csp.variable(x).producer;
        if (p < 0) continue;
        subtree_targets_[o].push_back(x);
        subtree_ops_[o].insert(subtree_ops_[o].end(), subtree_ops_[p].begin(), subtree_ops_[p].end());
        subtree_targets_[o].insert(subtree_targets_[o].end(), subtree_targets_[p].begin(), subtree_targets_[p].end());
      }
    }
  }

  DpOutcome run(const std::vector<int>& status, const std::vector<std::vector<int>>& reserved, Plan& plan,
                int& infeasible_op) {
    const int O = csp_.operation_count();
    std::vector<const OpTable*> tab(O, nullptr);
    for (int o = 0; o < O; ++o) {
      const std::string key = memo_key(o, status, reserved);
      auto it = memo_[o].find(key);
      if (it == memo_[o].end()) {
        auto t = std::make_unique<OpTable>();
        const DpOutcome r = build(o, status, reserved, tab, *t);
        if (r == DpOutcome::BudgetOut) return r;
        it = memo_[o].emplace(key, std::move(t)).first;
      }
      tab[o] = it->second.get();
      if (tab[o]->none == kInf) {
        infeasible_op = o;
        return DpOutcome::Infeasible;
      }
    }
    plan.values.assign(csp_.variable_count(), -1);
    plan.transfers.clear();
    for (int o = O - 1; o >= 0; --o)
      if (csp_.operation(o).consumer < 0) reconstruct(tab, status, o, -1, plan);
    std::sort(plan.transfers.begin(), plan.transfers.end(),
              [](const TransferConstraint& a, const TransferConstraint& b) { return a.consumer < b.consumer; });
    plan.regrasps = static_cast<int>(csp_.transfer_targets().size() - plan.transfers.size());
    return DpOutcome::Solved;
  }

 private:
  std::string memo_key(int o, const std::vector<int>& status, const std::vector<std::vector<int>>& reserved) const {
    std::string k;
    auto put = [&](int v) { k.append(reinterpret_cast<const char*>(&v), sizeof v); };
    for (int q : subtree_ops_[o])
      for (int r : reserved[q]) put(r);
    for (int x : subtree_targets_[o]) put(status[x]);
    const int cv = csp_.operation(o).consumer_variable;
    put(cv >= 0 ? status[cv] : kNone);
    return k;
  }

  DpOutcome build(int o, const std::vector<int>& status, const std::vector<std::vector<int>>& reserved,
                  const std::vector<const OpTable*>& tab, OpTable& me) {
    const auto vars = detail::operation_variables(csp_, o);
    ChildCosts children;
    if (!child_costs(vars, status, tab, children))
      return DpOutcome::Solved;  // the kept transfer has no matching value: infeasible (me.none stays kInf)
    const RelevantKeys relevant(csp_, vars, csp_.operation(o).consumer_variable, status);
    const std::size_t open_keys = count_open_keys(csp_, vars, relevant);
    const auto groups = capacity_groups(csp_, vars, {}, &reserved);
    for (const auto& g : groups)
      for (int c : g.cap)
        if (c < 0) return DpOutcome::Solved;  // more carriers than robots: infeasible
    TableSearch search(csp_, vars, children, relevant, groups, orders_, budget_, stats_, me);
    return search.run(open_keys);
  }

  // The children among vars, with the cost of each of their values from
  // their producers' tables and their transfers' statuses. False when a
  // kept transfer has no matching value.
  bool child_costs(const std::vector<int>& vars, const std::vector<int>& status, const std::vector<const OpTable*>& tab,
                   ChildCosts& out) const {
    for (int v : vars)
      if (csp_.variable(v).producer >= 0) out.vars.push_back(v);
    out.cost.resize(out.vars.size());
    out.cap.resize(out.vars.size());
    for (std::size_t c = 0; c < out.vars.size(); ++c) {
      const int x = out.vars[c];
      const OpTable& t = *tab[csp_.variable(x).producer];
      const int s = status[x];
      const int regrasp = t.none + 1;
      std::vector<int>& cost = out.cost[c];
      int& cap = out.cap[c];
      cost.assign(csp_.variable(x).size, kInf);
      cap = s >= 0 ? 0 : regrasp;
      for (std::uint32_t i = 0; i < csp_.variable(x).size; ++i) {
        auto it = t.key.find(csp_.variable(x).grasp[i]);
        if (s == kNone) cost[i] = regrasp;
        else if (s == kFree) cost[i] = it == t.key.end() ? regrasp : std::min(regrasp, it->second);
        else if (it != t.key.end() && static_cast<int>(csp_.variable(x).type[i]) == s) cost[i] = it->second;
        if (s >= 0 && cost[i] < kInf) cap = std::max(cap, cost[i]);
      }
      if (s >= 0 && cap == 0 && std::none_of(cost.begin(), cost.end(), [](int v) { return v < kInf; })) return false;
      out.kmax += cap;
    }
    return true;
  }

  // Whether the transfer into x needs a carrier through some operation.
  bool spans(int x) const { return csp_.variable(x).operation > csp_.variable(x).producer + 1; }

  void reconstruct(const std::vector<const OpTable*>& tab, const std::vector<int>& status, int o, int key,
                   Plan& plan) const {
    const OpTable& t = *tab[o];
    const Witness& w = key < 0 ? t.none_witness : t.key_witness.at(static_cast<std::uint32_t>(key));
    for (int k = 0; k < csp_.operation(o).variable_count; ++k) {
      const int v = csp_.operation(o).first_variable + k;
      plan.values[v] = w.values[v];
    }
    for (int k = 0; k < csp_.operation(o).variable_count; ++k) {
      const int x = csp_.operation(o).first_variable + k;
      const int p = csp_.variable(x).producer;
      if (p < 0) continue;
      const auto g = csp_.variable(x).grasp[w.values[x]];
      const OpTable& tp = *tab[p];
      auto it = tp.key.find(g);
      bool keep = false;
      if (status[x] >= 0) keep = true;
      else if (status[x] == kFree && it != tp.key.end())
        // Ties between keeping and regrasping go to the regrasp when keeping
        // would need a carrier (the relaxation ignores free carriers).
        keep = spans(x) ? it->second < tp.none + 1 : it->second <= tp.none + 1;
      if (keep) {
        plan.transfers.push_back({tp.key_witness.at(g).source, x});
        reconstruct(tab, status, p, static_cast<int>(g), plan);
      } else {
        reconstruct(tab, status, p, -1, plan);
      }
    }
  }

  const Csp& csp_;
  const PlanOptions& opt_;
  const Budget& budget_;
  SearchStats& stats_;
  // Drawn once from the seed: the many small searches share them.
  const ValueOrders orders_;
  std::vector<std::vector<int>> subtree_ops_, subtree_targets_;
  std::vector<std::map<std::string, std::unique_ptr<OpTable>>> memo_;
};

struct Node {
  std::vector<int> status;  // per variable (consumer variables only matter)
  Plan plan;                // the relaxation's optimum
  int bound = 0;
  std::uint64_t order = 0;  // creation order, for a deterministic queue
};

struct NodeOrder {
  bool operator()(const std::shared_ptr<Node>& a, const std::shared_ptr<Node>& b) const {
    if (a->bound != b->bound) return a->bound > b->bound;
    return a->order < b->order;  // newest first among equal bounds (depth first)
  }
};

// Propagates a node's statuses: robots reserved by kept transfers; free
// transfers through an operation already full become "not kept". Returns
// false when the kept transfers alone overfill an operation.
bool propagate(const Csp& csp, int team, std::vector<int>& status, std::vector<std::vector<int>>& reserved) {
  const int O = csp.operation_count(), NT = csp.type_count();
  reserved.assign(O, std::vector<int>(NT, 0));
  for (int x : csp.transfer_targets())
    if (status[x] >= 0)
      for (int o = csp.variable(x).producer + 1; o < csp.variable(x).operation; ++o) ++reserved[o][status[x]];
  std::vector<int> busy(O, 0);
  for (int o = 0; o < O; ++o) {
    for (int t = 0; t < NT; ++t) {
      if (reserved[o][t] > csp.team_type(t).count) return false;
      busy[o] += reserved[o][t];
    }
    if (csp.operation(o).variable_count + busy[o] > team) return false;
  }
  for (int x : csp.transfer_targets()) {
    if (status[x] != kFree) continue;
    for (int o = csp.variable(x).producer + 1; o < csp.variable(x).operation; ++o)
      if (csp.operation(o).variable_count + busy[o] + 1 > team) {
        status[x] = kNone;
        break;
      }
  }
  return true;
}

// The first overfilled operation and type of a node's plan, and a free kept
// transfer whose carrier is there: its consumer variable, or -1 when the plan
// fits the team.
int branch_variable(const Csp& csp, const Node& n) {
  const int O = csp.operation_count(), NT = csp.type_count();
  const auto use = team_usage(csp, n.plan.values, n.plan.transfers);
  for (int o = 0; o < O; ++o)
    for (int t = 0; t < NT; ++t) {
      if (use[o][t] <= csp.team_type(t).count) continue;
      for (const auto& tr : n.plan.transfers) {
        const int x = tr.consumer;
        if (n.status[x] == kFree && csp.variable(x).producer < o && o < csp.variable(x).operation &&
            static_cast<int>(csp.variable(tr.source).type[n.plan.values[tr.source]]) == t)
          return x;
      }
    }
  return -1;
}

void stop_at_time_limit(PlanResult& res) {
  res.reason = "time limit before the optimum was proven";
  res.termination = "time limit";
}

// The best-first branch and bound over the statuses of the transfers
// (exact.hpp), each node's bound the tree's dynamic program.
class BranchAndBound {
 public:
  BranchAndBound(const Csp& csp, const PlanOptions& opt, const Budget& budget, detail::Recorder& rec, PlanResult& res)
      : csp_(csp), budget_(budget), rec_(rec), res_(res), team_(csp.team_size()), dp_(csp, opt, budget, res.stats) {}

  void run() {
    for (int o = 0; o < csp_.operation_count(); ++o)
      if (csp_.operation(o).variable_count > team_) {
        detail::explain_infeasible(csp_, o, res_);
        return;
      }
    if (!open_root()) return;
    while (!open_.empty()) {
      if (budget_.expired()) {
        res_.reason = "time limit before the optimum was proven (lower bound " + std::to_string(open_.top()->bound) +
                      " regrasps)";
        res_.termination = "time limit";
        return;
      }
      auto n = open_.top();
      open_.pop();
      const int branch = branch_variable(csp_, *n);
      if (branch < 0) {
        // The relaxation's optimum fits the team: optimal (no open node has a lower bound).
        rec_.record(n->plan, "exact");
        res_.plan = n->plan;
        res_.status = PlanStatus::Optimal;
        res_.termination = "optimum proven";
        return;
      }
      if (!branch_on(*n, branch)) return;
    }
    // Every node infeasible below a feasible root cannot happen (not keeping
    // every transfer is the all-regrasps plan); kept for safety.
    res_.status = PlanStatus::NoPlan;
    res_.reason = "internal: the branch and bound closed every node";
    res_.termination = "exhausted";
  }

 private:
  // The root, every transfer free. False when the search ends there (the
  // result says why).
  bool open_root() {
    auto root = std::make_shared<Node>();
    root->status.assign(csp_.variable_count(), kFree);
    if (evaluate(*root, true)) open_.push(root);
    if (out_) {
      stop_at_time_limit(res_);
      return false;
    }
    if (root_infeasible_ >= 0) {
      detail::explain_infeasible(csp_, root_infeasible_, res_);
      return false;
    }
    return true;
  }

  // The children of n: the transfer into `branch` not kept, or kept by a
  // robot of each type. False when the budget ran out.
  bool branch_on(const Node& n, int branch) {
    for (int s = kNone; s < csp_.type_count(); ++s) {
      if (s == kFree) continue;
      auto child = std::make_shared<Node>();
      child->status = n.status;
      child->status[branch] = s;
      if (evaluate(*child, false)) open_.push(child);
      if (out_) {
        stop_at_time_limit(res_);
        return false;
      }
    }
    return true;
  }

  // Evaluates a node; false when it is infeasible (or the budget ran out: `out_`).
  bool evaluate(Node& n, bool root) {
    std::vector<std::vector<int>> reserved;
    if (!propagate(csp_, team_, n.status, reserved)) return false;
    int bad = -1;
    const DpOutcome r = dp_.run(n.status, reserved, n.plan, bad);
    ++res_.stats.subproblems;
    if (r == DpOutcome::BudgetOut) {
      out_ = true;
      return false;
    }
    if (r == DpOutcome::Infeasible) {
      if (root) root_infeasible_ = bad;
      return false;
    }
    n.bound = n.plan.regrasps;
    n.order = created_++;
    return true;
  }

  const Csp& csp_;
  const Budget& budget_;
  detail::Recorder& rec_;
  PlanResult& res_;
  const int team_;
  TreeDp dp_;
  std::priority_queue<std::shared_ptr<Node>, std::vector<std::shared_ptr<Node>>, NodeOrder> open_;
  std::uint64_t created_ = 0;
  bool out_ = false;
  int root_infeasible_ = -1;
};

}  // namespace

namespace detail {

void exact_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res) {
  BranchAndBound(csp, opt, budget, rec, res).run();
}

}  // namespace detail

PlanResult plan_exact(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  detail::Recorder rec{t0, &opt, &res};
  detail::exact_into(csp, opt, detail::budget_for(opt, t0, nullptr), rec, res);
  res.threads.push_back({"exact", res.termination, res.stats, detail::since(t0)});
  return detail::finish(std::move(res), t0);
}

}  // namespace teamgrasp::planner
