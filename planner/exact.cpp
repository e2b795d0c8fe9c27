#include "planner/exact.hpp"

#include <algorithm>
#include <functional>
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
    std::vector<int> children;  // variables of o fed by an earlier operation
    for (int v : vars)
      if (csp_.variable(v).producer >= 0) children.push_back(v);
    // Per child variable: the cost of each of its values (kInf: not allowed).
    std::vector<std::vector<int>> cost(children.size());
    std::vector<int> cap(children.size());
    int kmax = 0;
    for (std::size_t c = 0; c < children.size(); ++c) {
      const int x = children[c];
      const OpTable& t = *tab[csp_.variable(x).producer];
      const int s = status[x];
      const int regrasp = t.none + 1;
      cost[c].assign(csp_.variable(x).size, kInf);
      cap[c] = s >= 0 ? 0 : regrasp;
      for (std::uint32_t i = 0; i < csp_.variable(x).size; ++i) {
        auto it = t.key.find(csp_.variable(x).grasp[i]);
        if (s == kNone) cost[c][i] = regrasp;
        else if (s == kFree) cost[c][i] = it == t.key.end() ? regrasp : std::min(regrasp, it->second);
        else if (it != t.key.end() && static_cast<int>(csp_.variable(x).type[i]) == s) cost[c][i] = it->second;
        if (s >= 0 && cost[c][i] < kInf) cap[c] = std::max(cap[c], cost[c][i]);
      }
      if (s >= 0 && cap[c] == 0 && std::none_of(cost[c].begin(), cost[c].end(), [](int v) { return v < kInf; }))
        return DpOutcome::Solved;  // the kept transfer has no matching value: infeasible (me.none stays kInf)
      kmax += cap[c];
    }
    // Keys that matter: those the consumer's variable can take (of the kept type).
    // A flag per grasp id up to the largest these variables hold (every
    // variable's grasp ids are sorted), looked up at every value below, when
    // the ids are dense, as a cache's are (type-major, from 0); a sorted list
    // when they are not (a Csp::Spec may use any 32-bit keys: the hard
    // instances put the type in the top bits, and a flag array of 16 MB per
    // table entry cost them milliseconds).
    const int cv = csp_.operation(o).consumer_variable;
    std::uint32_t top = 0;
    std::size_t values = 0;
    for (int v : vars) {
      values += csp_.variable(v).size;
      if (csp_.variable(v).size) top = std::max(top, csp_.variable(v).grasp[csp_.variable(v).size - 1]);
    }
    const bool dense = top <= 16 * values + 4096;
    std::vector<char> relevant_flag(dense ? static_cast<std::size_t>(top) + 1 : 0, 0);
    std::vector<std::uint32_t> relevant_list;
    auto relevant = [&](std::uint32_t g) {
      return dense ? g < relevant_flag.size() && relevant_flag[g]
                   : std::binary_search(relevant_list.begin(), relevant_list.end(), g);
    };
    if (cv >= 0 && status[cv] != kNone)
      for (std::uint32_t i = 0; i < csp_.variable(cv).size; ++i)
        if (status[cv] == kFree || static_cast<int>(csp_.variable(cv).type[i]) == status[cv]) {
          const auto g = csp_.variable(cv).grasp[i];
          if (!dense) relevant_list.push_back(g);
          else if (g < relevant_flag.size()) relevant_flag[g] = 1;  // a larger id is no key of these variables
        }
    std::sort(relevant_list.begin(), relevant_list.end());
    relevant_list.erase(std::unique(relevant_list.begin(), relevant_list.end()), relevant_list.end());
    std::size_t open_keys = 0;
    for (int v : vars) {
      std::uint32_t prev = UINT32_MAX;
      for (std::uint32_t i = 0; i < csp_.variable(v).size; ++i) {
        const auto g = csp_.variable(v).grasp[i];
        if (g != prev && relevant(g)) ++open_keys;
        prev = g;
      }
    }
    const auto groups = capacity_groups(csp_, vars, {}, &reserved);
    for (const auto& g : groups)
      for (int c : g.cap)
        if (c < 0) return DpOutcome::Solved;  // more carriers than robots: infeasible
    auto mark = [&](const Assignment& A, int level) {
      for (int v : vars) {
        const auto g = csp_.variable(v).grasp[A[v]];
        if (!relevant(g) || me.key.count(g)) continue;
        me.key[g] = level;
        me.key_witness[g] = Witness{A, v};
      }
    };
    // One searcher for this operation's variables: the many searches below
    // differ only in their domains.
    CompleteSearch searcher(csp_, vars, {}, orders_, &groups);
    auto solve = [&](const std::vector<Bitset>& dom, Assignment& A) { return searcher.solve(&dom, A, budget_, &stats_); };
    std::vector<int> alloc(children.size(), 0);
    // The loops below may run many small searches that each stop before their
    // own clock check (every 256 nodes): they look at the budget themselves.
    std::uint64_t ticks = 0;
    auto expired = [&] { return (++ticks & 15) == 0 ? budget_.expired() : false; };
    for (int k = 0; k <= kmax; ++k) {
      if (budget_.expired()) return DpOutcome::BudgetOut;
      // Every allocation of k regrasps to the children (within their caps).
      std::function<void(std::size_t, int)> each;
      bool out_of_budget = false;
      each = [&](std::size_t c, int left) {
        if (out_of_budget) return;
        if (expired()) {
          out_of_budget = true;
          return;
        }
        if (c == children.size()) {
          if (left != 0) return;
          std::vector<Bitset> dom(csp_.variable_count());
          for (std::size_t j = 0; j < children.size(); ++j) {
            const int x = children[j];
            dom[x] = Bitset(csp_.variable(x).size);
            for (std::uint32_t i = 0; i < csp_.variable(x).size; ++i)
              if (cost[j][i] <= alloc[j]) dom[x].set(i);
            if (dom[x].none()) return;
          }
          Assignment A;
          const auto s = solve(dom, A);
          if (s == SearchStatus::BudgetOut) {
            out_of_budget = true;
            return;
          }
          if (s == SearchStatus::Infeasible) return;
          if (me.none == kInf) {
            me.none = k;
            me.none_witness = Witness{A, -1};
          }
          mark(A, k);
          // Keys not yet reached: ask for them one by one (one assignment
          // reused: a search writes every one of vars when it solves). Most
          // are reached by changing one value of a solution already found
          // with these domains (`base`): u takes a value of the key that
          // every other value and the team caps accept, checked bit by bit
          // (on the chair's default cache 3,388 of 3,651 keys, each a search
          // of about 3 nodes before); only the others are searched.
          Assignment B;
          std::vector<Assignment> bases{A};  // the newest solutions found with these domains, at most kBases
          constexpr std::size_t kBases = 8;
          auto repaired_from = [&](const Assignment& base, int u, std::uint32_t first, std::uint32_t last) {
            for (std::uint32_t val = first; val < last; ++val) {
              if (dom[u].size() != 0 && !dom[u].test(val)) continue;
              bool ok = true;
              for (int w : vars)
                if (w != u && !csp_.compatible(u, val, w, static_cast<std::uint32_t>(base[w]))) {
                  ok = false;
                  break;
                }
              if (!ok) continue;
              const int t = static_cast<int>(csp_.variable(u).type[val]);
              const int was = static_cast<int>(csp_.variable(u).type[static_cast<std::uint32_t>(base[u])]);
              for (const auto& grp : groups) {
                if (t == was || std::find(grp.vars.begin(), grp.vars.end(), u) == grp.vars.end()) continue;
                int used = 0;  // values of type t in the group once u takes val
                for (int m : grp.vars)
                  if (m == u || static_cast<int>(csp_.variable(m).type[static_cast<std::uint32_t>(base[m])]) == t) ++used;
                if (used > grp.cap[t]) {
                  ok = false;
                  break;
                }
              }
              if (!ok) continue;
              B = base;
              B[u] = static_cast<std::int32_t>(val);
              return true;
            }
            return false;
          };
          auto repaired = [&](int u, std::uint32_t first, std::uint32_t last) {
            for (auto it = bases.rbegin(); it != bases.rend(); ++it)
              if (repaired_from(*it, u, first, last)) return true;
            return false;
          };
          for (int u : vars) {
            const auto& var = csp_.variable(u);
            std::uint32_t i = 0;
            while (i < var.size) {
              const auto g = var.grasp[i];
              const std::uint32_t first = i;
              while (i < var.size && var.grasp[i] == g) ++i;  // the values of grasp g: [first, i)
              const std::pair<std::uint32_t, std::uint32_t> r{first, i};
              if (!relevant(g) || me.key.count(g)) continue;
              if (budget_.expired()) {
                out_of_budget = true;
                return;
              }
              if (dom[u].size() != 0 && dom[u].find_next(r.first) >= r.second) continue;
              if (repaired(u, r.first, r.second)) {
                me.key[g] = k;
                me.key_witness[g] = Witness{B, u};
                mark(B, k);
                continue;
              }
              const auto s2 = searcher.solve(&dom, B, budget_, &stats_, u, r.first, r.second);
              if (s2 == SearchStatus::BudgetOut) {
                out_of_budget = true;
                return;
              }
              if (s2 == SearchStatus::Solved) {
                me.key[g] = k;
                me.key_witness[g] = Witness{B, u};
                mark(B, k);
                // The next repairs start from the newest solutions.
                if (bases.size() == kBases) bases.erase(bases.begin());
                bases.push_back(B);
              }
            }
          }
          return;
        }
        for (int b = 0; b <= std::min(left, cap[c]); ++b) {
          alloc[c] = b;
          each(c + 1, left - b);
        }
      };
      each(0, k);
      if (out_of_budget) return DpOutcome::BudgetOut;
      if (me.none != kInf && me.key.size() == open_keys) break;
    }
    return DpOutcome::Solved;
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

}  // namespace

namespace detail {

void exact_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res) {
  const int O = csp.operation_count(), NT = csp.type_count();
  const int team = csp.team_size();
  TreeDp dp(csp, opt, budget, res.stats);
  std::uint64_t created = 0;

  // Propagates a node's statuses: robots reserved by kept transfers; free
  // transfers through an operation already full become "not kept". Returns
  // false when the kept transfers alone overfill an operation.
  auto propagate = [&](std::vector<int>& status, std::vector<std::vector<int>>& reserved) {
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
  };
  // Evaluates a node; false when it is infeasible (or the budget ran out: `out`).
  bool out = false;
  int root_infeasible = -1;
  auto evaluate = [&](Node& n, bool root) {
    std::vector<std::vector<int>> reserved;
    if (!propagate(n.status, reserved)) return false;
    int bad = -1;
    const DpOutcome r = dp.run(n.status, reserved, n.plan, bad);
    ++res.stats.subproblems;
    if (r == DpOutcome::BudgetOut) {
      out = true;
      return false;
    }
    if (r == DpOutcome::Infeasible) {
      if (root) root_infeasible = bad;
      return false;
    }
    n.bound = n.plan.regrasps;
    n.order = created++;
    return true;
  };

  for (int o = 0; o < O; ++o)
    if (csp.operation(o).variable_count > team) {
      explain_infeasible(csp, o, res);
      return;
    }
  std::priority_queue<std::shared_ptr<Node>, std::vector<std::shared_ptr<Node>>, NodeOrder> open;
  auto root = std::make_shared<Node>();
  root->status.assign(csp.variable_count(), kFree);
  if (evaluate(*root, true)) open.push(root);
  if (out) {
    res.reason = "time limit before the optimum was proven";
    res.termination = "time limit";
    return;
  }
  if (root_infeasible >= 0) {
    explain_infeasible(csp, root_infeasible, res);
    return;
  }
  while (!open.empty()) {
    if (budget.expired()) {
      res.reason = "time limit before the optimum was proven (lower bound " + std::to_string(open.top()->bound) +
                   " regrasps)";
      res.termination = "time limit";
      return;
    }
    auto n = open.top();
    open.pop();
    const auto use = team_usage(csp, n->plan.values, n->plan.transfers);
    // The first overfilled operation and type, and a free kept transfer whose carrier is there.
    int branch = -1;
    for (int o = 0; o < O && branch < 0; ++o)
      for (int t = 0; t < NT && branch < 0; ++t) {
        if (use[o][t] <= csp.team_type(t).count) continue;
        for (const auto& tr : n->plan.transfers) {
          const int x = tr.consumer;
          if (n->status[x] == kFree && csp.variable(x).producer < o && o < csp.variable(x).operation &&
              static_cast<int>(csp.variable(tr.source).type[n->plan.values[tr.source]]) == t) {
            branch = x;
            break;
          }
        }
      }
    if (branch < 0) {
      // The relaxation's optimum fits the team: optimal (no open node has a lower bound).
      rec.record(n->plan, "exact");
      res.plan = n->plan;
      res.status = PlanStatus::Optimal;
      res.termination = "optimum proven";
      return;
    }
    for (int s = kNone; s < NT; ++s) {
      if (s == kFree) continue;
      auto child = std::make_shared<Node>();
      child->status = n->status;
      child->status[branch] = s;
      if (evaluate(*child, false)) open.push(child);
      if (out) {
        res.reason = "time limit before the optimum was proven";
        res.termination = "time limit";
        return;
      }
    }
  }
  // Every node infeasible below a feasible root cannot happen (not keeping
  // every transfer is the all-regrasps plan); kept for safety.
  res.status = PlanStatus::NoPlan;
  res.reason = "internal: the branch and bound closed every node";
  res.termination = "exhausted";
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
