#include "planner/solver.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <thread>
#include <unordered_map>

namespace teamgrasp::planner {

namespace {

constexpr int kInf = 1 << 29;

std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Budget budget_for(const PlanOptions& opt, Clock::time_point t0, const std::atomic<bool>* stop) {
  Budget b;
  if (opt.time_limit > 0 && opt.time_limit < 1e9)
    b.deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.time_limit));
  b.stop = stop;
  return b;
}

// ---- complete search ---------------------------------------------------------

struct Neighbor {
  int local;  // index in the search's variable list
  int kind;   // 0 collision, 1 transfer (the other end is the consumer), 2 transfer (the other end is the source)
};

class Complete {
 public:
  Complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
           const std::vector<Bitset>* domains, std::uint64_t seed, const Budget& budget, SearchStats& stats)
      : csp_(csp), vars_(vars), budget_(budget), stats_(stats) {
    const int n = static_cast<int>(vars.size());
    std::vector<int> local(csp.variable_count(), -1);
    for (int i = 0; i < n; ++i) local[vars[i]] = i;
    nbrs_.resize(n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (csp.linked(vars[i], vars[j])) nbrs_[i].push_back({j, 0});
    for (const auto& t : T) {
      const int s = local[t.source], c = local[t.consumer];
      if (s < 0 || c < 0) continue;
      nbrs_[s].push_back({c, 1});
      nbrs_[c].push_back({s, 2});
    }
    dom_.resize(n);
    order_.resize(n);
    std::mt19937_64 rng(seed);
    for (int i = 0; i < n; ++i) {
      const auto size = csp.variable(vars[i]).size;
      if (domains && (*domains)[vars[i]].size() != 0) dom_[i] = (*domains)[vars[i]];
      else dom_[i] = Bitset(size, true);
      order_[i].resize(size);
      std::iota(order_[i].begin(), order_[i].end(), 0u);
      std::shuffle(order_[i].begin(), order_[i].end(), rng);
    }
    value_.assign(n, -1);
  }

  SearchStatus run(Assignment& out) {
    for (const auto& d : dom_)
      if (d.none()) return SearchStatus::Infeasible;
    const SearchStatus s = dfs(0);
    if (s == SearchStatus::Solved)
      for (std::size_t i = 0; i < vars_.size(); ++i) out[vars_[i]] = value_[i];
    return s;
  }

 private:
  bool filter(int x, std::uint32_t i) {
    const int gx = vars_[x];
    for (const auto& nb : nbrs_[x]) {
      if (value_[nb.local] >= 0) continue;
      const int gy = vars_[nb.local];
      Bitset& d = dom_[nb.local];
      bool any;
      if (nb.kind == 0) {
        any = d.and_with(csp_.row(gx, gy, i));
      } else {
        const auto r = csp_.grasp_range(gy, csp_.variable(gx).grasp[i]);
        any = d.keep_range(r.first, r.second);
      }
      if (!any) return false;
    }
    return true;
  }

  SearchStatus dfs(std::size_t depth) {
    if (depth == vars_.size()) return SearchStatus::Solved;
    // MRV: the unassigned variable with the fewest values left.
    int x = -1;
    std::size_t best = SIZE_MAX;
    for (std::size_t i = 0; i < vars_.size(); ++i) {
      if (value_[i] >= 0) continue;
      const std::size_t c = dom_[i].count();
      if (c < best) {
        best = c;
        x = static_cast<int>(i);
      }
    }
    const std::vector<Bitset> saved = dom_;
    for (std::uint32_t i : order_[x]) {
      if (!saved[x].test(i)) continue;
      if (budget_.out(++stats_.nodes)) return SearchStatus::BudgetOut;
      value_[x] = static_cast<std::int32_t>(i);
      if (filter(x, i)) {
        const SearchStatus s = dfs(depth + 1);
        if (s != SearchStatus::Infeasible) return s;
      }
      dom_ = saved;
      value_[x] = -1;
    }
    return SearchStatus::Infeasible;
  }

  const Csp& csp_;
  const std::vector<int>& vars_;
  const Budget& budget_;
  SearchStats& stats_;
  std::vector<std::vector<Neighbor>> nbrs_;
  std::vector<std::vector<std::uint32_t>> order_;
  std::vector<Bitset> dom_;
  std::vector<std::int32_t> value_;
};

std::vector<int> all_variables(const Csp& csp) {
  std::vector<int> v(csp.variable_count());
  std::iota(v.begin(), v.end(), 0);
  return v;
}

std::vector<int> operation_variables(const Csp& csp, int o) {
  std::vector<int> v;
  for (int k = 0; k < csp.operation(o).variable_count; ++k) v.push_back(csp.operation(o).first_variable + k);
  return v;
}

}  // namespace

SearchStatus solve_complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                            const std::vector<Bitset>* domains, Assignment& out, std::uint64_t seed,
                            const Budget& budget, SearchStats* stats) {
  SearchStats local;
  if (out.size() != static_cast<std::size_t>(csp.variable_count())) out.assign(csp.variable_count(), -1);
  Complete search(csp, vars, T, domains, seed, budget, stats ? *stats : local);
  return search.run(out);
}

// ---- min-conflicts -------------------------------------------------------------

namespace {

struct McNeighbor {
  int var;
  int kind;  // 0 collision, 1/2 transfer
};

std::vector<std::vector<McNeighbor>> mc_neighbors(const Csp& csp, const std::vector<TransferConstraint>& T) {
  std::vector<std::vector<McNeighbor>> n(csp.variable_count());
  for (int a = 0; a < csp.variable_count(); ++a)
    for (int b = 0; b < csp.variable_count(); ++b)
      if (csp.linked(a, b)) n[a].push_back({b, 0});
  for (const auto& t : T) {
    n[t.source].push_back({t.consumer, 1});
    n[t.consumer].push_back({t.source, 2});
  }
  return n;
}

bool satisfied(const Csp& csp, int v, std::uint32_t x, const McNeighbor& nb, std::uint32_t y) {
  if (nb.kind == 0) return csp.compatible(v, x, nb.var, y);
  return csp.variable(v).grasp[x] == csp.variable(nb.var).grasp[y];
}

}  // namespace

std::size_t violations(const Csp& csp, const std::vector<TransferConstraint>& T, const Assignment& a) {
  std::size_t n = 0;
  for (int u = 0; u < csp.variable_count(); ++u)
    for (int v = u + 1; v < csp.variable_count(); ++v)
      if (csp.linked(u, v) && !csp.compatible(u, a[u], v, a[v])) ++n;
  for (const auto& t : T)
    if (!csp.transfer_holds(t, a[t.source], a[t.consumer])) ++n;
  return n;
}

bool min_conflicts(const Csp& csp, const std::vector<TransferConstraint>& T, Assignment& a, std::uint64_t seed,
                   const MinConflictsOptions& opt, const Budget& budget, SearchStats* stats) {
  const auto nbrs = mc_neighbors(csp, T);
  const int V = csp.variable_count();
  std::mt19937_64 rng(seed);
  const Assignment start = a;
  std::vector<int> conflicted;
  // Bit-sliced conflict counters (4 planes: up to 15 conflicts per value).
  std::vector<std::uint64_t> c0, c1, c2, c3, inc;
  std::uint64_t steps = 0;
  for (int attempt = 0; attempt <= opt.restarts; ++attempt) {
    if (attempt > 0) a = start;
    for (std::uint64_t s = 0; s < opt.max_steps; ++s) {
      conflicted.clear();
      for (int v = 0; v < V; ++v)
        for (const auto& nb : nbrs[v])
          if (!satisfied(csp, v, a[v], nb, a[nb.var])) {
            conflicted.push_back(v);
            break;
          }
      if (conflicted.empty()) {
        if (stats) stats->steps += steps;
        return true;
      }
      if (budget.out(++steps)) {
        if (stats) stats->steps += steps;
        return false;
      }
      const int v = conflicted[rng() % conflicted.size()];
      const std::uint32_t n = csp.variable(v).size;
      const std::size_t W = (n + 63) / 64;
      c0.assign(W, 0);
      c1.assign(W, 0);
      c2.assign(W, 0);
      c3.assign(W, 0);
      inc.resize(W);
      for (const auto& nb : nbrs[v]) {
        // inc = values of v that violate the constraint with nb's current value.
        if (nb.kind == 0) {
          const std::uint64_t* row = csp.row(nb.var, v, static_cast<std::uint32_t>(a[nb.var]));
          for (std::size_t w = 0; w < W; ++w) inc[w] = ~row[w];
        } else {
          const auto r = csp.grasp_range(v, csp.variable(nb.var).grasp[a[nb.var]]);
          for (std::size_t w = 0; w < W; ++w) {
            std::uint64_t keep = 0;
            const std::size_t lo = w * 64, hi = lo + 64;
            if (r.first < hi && r.second > lo) {
              const std::size_t f = std::max<std::size_t>(r.first, lo) - lo, l = std::min<std::size_t>(r.second, hi) - lo;
              keep = (l == 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << l) - 1)) & (~std::uint64_t{0} << f);
            }
            inc[w] = ~keep;
          }
        }
        for (std::size_t w = 0; w < W; ++w) {
          const std::uint64_t k1 = c0[w] & inc[w];
          c0[w] ^= inc[w];
          const std::uint64_t k2 = c1[w] & k1;
          c1[w] ^= k1;
          const std::uint64_t k3 = c2[w] & k2;
          c2[w] ^= k2;
          c3[w] |= k3;  // saturates at 8+
        }
      }
      if (n % 64) {
        const std::uint64_t valid = (std::uint64_t{1} << (n % 64)) - 1;
        // Padding values count as maximal conflicts.
        c3[W - 1] |= ~valid;
      }
      // The values with the fewest conflicts, ties at random.
      std::size_t zero = 0;
      for (std::size_t w = 0; w < W; ++w)
        zero += static_cast<std::size_t>(std::popcount(~(c0[w] | c1[w] | c2[w] | c3[w])));
      std::uint32_t pick = 0;
      if (zero > 0) {
        std::size_t k = rng() % zero;
        for (std::size_t w = 0; w < W; ++w) {
          std::uint64_t m = ~(c0[w] | c1[w] | c2[w] | c3[w]);
          const auto c = static_cast<std::size_t>(std::popcount(m));
          if (k < c) {
            for (std::size_t i = 0; i < k; ++i) m &= m - 1;
            pick = static_cast<std::uint32_t>(w * 64 + std::countr_zero(m));
            break;
          }
          k -= c;
        }
      } else {
        int best = 99;
        std::uint32_t ties = 0;
        for (std::uint32_t x = 0; x < n; ++x) {
          const std::size_t w = x / 64, b = x % 64;
          const int c = static_cast<int>(((c0[w] >> b) & 1) + 2 * ((c1[w] >> b) & 1) + 4 * ((c2[w] >> b) & 1) +
                                         8 * ((c3[w] >> b) & 1));
          if (c < best) {
            best = c;
            ties = 1;
            pick = x;
          } else if (c == best && rng() % ++ties == 0) {
            pick = x;  // reservoir sampling among ties
          }
        }
      }
      a[v] = static_cast<std::int32_t>(pick);
    }
  }
  if (stats) stats->steps += steps;
  return false;
}

// ---- plans ---------------------------------------------------------------------

bool check_plan(const Csp& csp, const Plan& plan, std::string* why) {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (plan.values.size() != static_cast<std::size_t>(csp.variable_count())) return fail("wrong number of values");
  for (int v = 0; v < csp.variable_count(); ++v)
    if (plan.values[v] < 0 || static_cast<std::uint32_t>(plan.values[v]) >= csp.variable(v).size)
      return fail("variable " + csp.variable(v).name + " has no valid value");
  for (int u = 0; u < csp.variable_count(); ++u)
    for (int v = u + 1; v < csp.variable_count(); ++v)
      if (csp.linked(u, v) && !csp.compatible(u, plan.values[u], v, plan.values[v]))
        return fail("robots of " + csp.variable(u).name + " and " + csp.variable(v).name + " collide");
  std::vector<int> per_target(csp.variable_count(), 0);
  for (const auto& t : plan.transfers) {
    if (csp.variable(t.consumer).producer != csp.variable(t.source).operation)
      return fail("transfer from " + csp.variable(t.source).name + " to " + csp.variable(t.consumer).name + " is not possible");
    if (++per_target[t.consumer] > 1) return fail("two transfers into " + csp.variable(t.consumer).name);
    if (!csp.transfer_holds(t, plan.values[t.source], plan.values[t.consumer]))
      return fail("transfer " + csp.variable(t.source).name + " -> " + csp.variable(t.consumer).name + " changes the grasp");
  }
  if (plan.regrasps != static_cast<int>(csp.transfer_targets().size() - plan.transfers.size()))
    return fail("regrasp count does not match the transfers");
  return true;
}

bool for_each_transfer_combination(const Csp& csp, int n,
                                   const std::function<bool(const std::vector<TransferConstraint>&)>& each) {
  const auto& targets = csp.transfer_targets();
  const int K = static_cast<int>(targets.size());
  if (n < 0 || n > K) return true;
  std::vector<int> pick(n);
  std::iota(pick.begin(), pick.end(), 0);
  std::vector<TransferConstraint> T(n);
  while (true) {
    // Every choice of source for the chosen targets.
    std::vector<std::vector<TransferConstraint>> opts;
    bool empty = false;
    for (int i : pick) {
      opts.push_back(csp.transfer_options(targets[i]));
      empty = empty || opts.back().empty();
    }
    std::vector<std::size_t> idx(n, 0);
    while (!empty) {
      for (int k = 0; k < n; ++k) T[k] = opts[k][idx[k]];
      if (!each(T)) return false;
      int k = n - 1;
      while (k >= 0 && ++idx[k] == opts[k].size()) idx[k--] = 0;
      if (k < 0) break;
    }
    int i = n - 1;
    while (i >= 0 && pick[i] == K - n + i) --i;
    if (i < 0) break;
    ++pick[i];
    for (int j = i + 1; j < n; ++j) pick[j] = pick[j - 1] + 1;
  }
  return true;
}

std::vector<std::vector<TransferConstraint>> transfer_combinations(const Csp& csp, int n) {
  std::vector<std::vector<TransferConstraint>> out;
  for_each_transfer_combination(csp, n, [&](const std::vector<TransferConstraint>& T) {
    out.push_back(T);
    return true;
  });
  return out;
}

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::Optimal: return "optimal";
    case PlanStatus::BestFound: return "best_found";
    case PlanStatus::Infeasible: return "infeasible";
    case PlanStatus::NoPlan: return "no_plan";
  }
  return "?";
}

namespace {

// Shared incumbent and trace (the portfolio's threads report into one).
struct Recorder {
  Clock::time_point t0;
  const PlanOptions* opt;
  std::mutex mu;
  PlanResult* result;
  std::atomic<bool>* stop_at_zero = nullptr;  // a plan without regrasps is optimal: stop everyone
  bool record(const Plan& p, const std::string& algorithm) {
    std::lock_guard<std::mutex> lock(mu);
    if (p.regrasps == 0 && stop_at_zero) stop_at_zero->store(true);
    if (result->time_to_first >= 0 && p.regrasps >= result->plan.regrasps) return false;
    result->plan = p;
    const double t = since(t0);
    if (result->time_to_first < 0) result->time_to_first = t;
    result->time_to_best = t;
    Improvement imp{t, p.regrasps, static_cast<int>(p.transfers.size()), algorithm};
    result->trace.push_back(imp);
    if (opt->on_improvement) opt->on_improvement(imp);
    return true;
  }
  int best() {
    std::lock_guard<std::mutex> lock(mu);
    return result->time_to_first < 0 ? kInf : result->plan.regrasps;
  }
};

// All regrasps: each operation alone. Returns false (and fills res) when an
// operation is infeasible or the budget runs out.
bool all_regrasps(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res,
                  Plan& out, const char* tag) {
  out.values.assign(csp.variable_count(), -1);
  out.transfers.clear();
  for (int o = 0; o < csp.operation_count(); ++o) {
    const auto vars = operation_variables(csp, o);
    const auto s = solve_complete(csp, vars, {}, nullptr, out.values, mix(opt.seed ^ (0x51ull * (o + 1))), budget, &res.stats);
    if (s == SearchStatus::Infeasible) {
      res.status = PlanStatus::Infeasible;
      res.infeasible_operation = o;
      res.reason = "operation \"" + csp.operation(o).name +
                   "\" has no collision-free assignment (proven by exhaustive search)";
      return false;
    }
    if (s == SearchStatus::BudgetOut) {
      res.status = PlanStatus::NoPlan;
      res.reason = "time limit before the all-regrasps plan";
      return false;
    }
  }
  out.regrasps = static_cast<int>(csp.transfer_targets().size());
  rec.record(out, tag);
  return true;
}

void anytime_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res) {
  Plan best;
  if (!all_regrasps(csp, opt, budget, rec, res, best, "anytime")) return;
  res.status = PlanStatus::BestFound;
  const int K = static_cast<int>(csp.transfer_targets().size());
  std::uint64_t round = 0;
  for (int n = 1; n <= K; ++n) {
    bool stopped = false;
    for_each_transfer_combination(csp, n, [&](const std::vector<TransferConstraint>& T) {
      if ((budget.stop && budget.stop->load()) || Clock::now() >= budget.deadline) {
        stopped = true;
        return false;
      }
      Assignment a = best.values;
      if (min_conflicts(csp, T, a, mix(opt.seed * 7919 + ++round), opt.local, budget, &res.stats)) {
        best = Plan{a, T, K - n};
        rec.record(best, "anytime");
        return false;  // line 11: on to n + 1
      }
      return true;
    });
    if (stopped) return;
  }
}

// ---- exact optimum over the assembly tree ---------------------------------------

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

// Returns false when the budget ran out.
bool exact_tables(const Csp& csp, const PlanOptions& opt, const Budget& budget, PlanResult& res,
                  std::vector<OpTable>& tab) {
  const int O = csp.operation_count();
  tab.assign(O, OpTable{});
  std::uint64_t calls = 0;
  for (int o = 0; o < O; ++o) {
    const auto vars = operation_variables(csp, o);
    std::vector<int> children;  // variables of o fed by an earlier operation
    for (int v : vars)
      if (csp.variable(v).producer >= 0) children.push_back(v);
    // Per child variable: the cost of each of its values.
    std::vector<std::vector<int>> cost(children.size());
    std::vector<int> cap(children.size());
    int kmax = 0;
    for (std::size_t c = 0; c < children.size(); ++c) {
      const int x = children[c];
      const OpTable& t = tab[csp.variable(x).producer];
      cap[c] = t.none + 1;
      kmax += cap[c];
      cost[c].resize(csp.variable(x).size);
      for (std::uint32_t i = 0; i < csp.variable(x).size; ++i) {
        auto it = t.key.find(csp.variable(x).grasp[i]);
        cost[c][i] = it == t.key.end() ? cap[c] : std::min(cap[c], it->second);
      }
    }
    // Keys that matter: those the consumer's variable can take.
    std::unordered_map<std::uint32_t, char> relevant;
    const int cv = csp.operation(o).consumer_variable;
    if (cv >= 0)
      for (std::uint32_t i = 0; i < csp.variable(cv).size; ++i) relevant[csp.variable(cv).grasp[i]] = 1;
    std::size_t open_keys = 0;
    for (int v : vars) {
      std::uint32_t prev = UINT32_MAX;
      for (std::uint32_t i = 0; i < csp.variable(v).size; ++i) {
        const auto g = csp.variable(v).grasp[i];
        if (g != prev && relevant.count(g)) ++open_keys;
        prev = g;
      }
    }
    OpTable& me = tab[o];
    auto mark = [&](const Assignment& A, int level) {
      for (int v : vars) {
        const auto g = csp.variable(v).grasp[A[v]];
        if (!relevant.count(g) || me.key.count(g)) continue;
        me.key[g] = level;
        me.key_witness[g] = Witness{A, v};
      }
    };
    std::vector<int> alloc(children.size(), 0);
    for (int k = 0; k <= kmax; ++k) {
      // Every allocation of k regrasps to the children (within their caps).
      std::function<void(std::size_t, int)> each;
      bool out_of_budget = false;
      each = [&](std::size_t c, int left) {
        if (out_of_budget) return;
        if (c == children.size()) {
          if (left != 0) return;
          std::vector<Bitset> dom(csp.variable_count());
          for (std::size_t j = 0; j < children.size(); ++j) {
            const int x = children[j];
            dom[x] = Bitset(csp.variable(x).size);
            for (std::uint32_t i = 0; i < csp.variable(x).size; ++i)
              if (cost[j][i] <= alloc[j]) dom[x].set(i);
            if (dom[x].none()) return;
          }
          Assignment A;
          const auto s = solve_complete(csp, vars, {}, &dom, A, mix(opt.seed + 31 * ++calls), budget, &res.stats);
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
          // Keys not yet reached: ask for them one by one.
          for (int u : vars) {
            const auto& var = csp.variable(u);
            std::uint32_t i = 0;
            while (i < var.size) {
              const auto g = var.grasp[i];
              const auto r = csp.grasp_range(u, g);
              i = r.second;
              if (!relevant.count(g) || me.key.count(g)) continue;
              std::vector<Bitset> d2 = dom;
              if (d2[u].size() == 0) d2[u] = Bitset(var.size, true);
              if (!d2[u].keep_range(r.first, r.second)) continue;
              Assignment B;
              const auto s2 = solve_complete(csp, vars, {}, &d2, B, mix(opt.seed + 31 * ++calls), budget, &res.stats);
              if (s2 == SearchStatus::BudgetOut) {
                out_of_budget = true;
                return;
              }
              if (s2 == SearchStatus::Solved) {
                me.key[g] = k;
                me.key_witness[g] = Witness{B, u};
                mark(B, k);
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
      if (out_of_budget) return false;
      if (me.none != kInf && me.key.size() == open_keys) break;
    }
    if (me.none == kInf) {
      res.status = PlanStatus::Infeasible;
      res.infeasible_operation = o;
      res.reason = "operation \"" + csp.operation(o).name +
                   "\" has no collision-free assignment (proven by exhaustive search)";
      return true;
    }
  }
  return true;
}

void exact_reconstruct(const Csp& csp, const std::vector<OpTable>& tab, int o, int key, Plan& plan) {
  const OpTable& t = tab[o];
  const Witness& w = key < 0 ? t.none_witness : t.key_witness.at(static_cast<std::uint32_t>(key));
  for (int k = 0; k < csp.operation(o).variable_count; ++k) {
    const int v = csp.operation(o).first_variable + k;
    plan.values[v] = w.values[v];
  }
  for (int k = 0; k < csp.operation(o).variable_count; ++k) {
    const int x = csp.operation(o).first_variable + k;
    const int p = csp.variable(x).producer;
    if (p < 0) continue;
    const auto g = csp.variable(x).grasp[w.values[x]];
    auto it = tab[p].key.find(g);
    if (it != tab[p].key.end() && it->second <= tab[p].none + 1) {
      plan.transfers.push_back({tab[p].key_witness.at(g).source, x});
      exact_reconstruct(csp, tab, p, static_cast<int>(g), plan);
    } else {
      exact_reconstruct(csp, tab, p, -1, plan);
    }
  }
}

void exact_into(const Csp& csp, const PlanOptions& opt, const Budget& budget, Recorder& rec, PlanResult& res) {
  std::vector<OpTable> tab;
  if (!exact_tables(csp, opt, budget, res, tab)) {
    if (res.status != PlanStatus::Infeasible) res.reason = "time limit before the optimum was proven";
    return;
  }
  if (res.status == PlanStatus::Infeasible) return;
  Plan plan;
  plan.values.assign(csp.variable_count(), -1);
  // The roots of the assembly tree (the last operation) and, below them, everything.
  for (int o = csp.operation_count() - 1; o >= 0; --o)
    if (csp.operation(o).consumer < 0) exact_reconstruct(csp, tab, o, -1, plan);
  std::sort(plan.transfers.begin(), plan.transfers.end(),
            [](const TransferConstraint& a, const TransferConstraint& b) { return a.consumer < b.consumer; });
  plan.regrasps = static_cast<int>(csp.transfer_targets().size() - plan.transfers.size());
  rec.record(plan, "exact");
  res.plan = plan;
  res.status = PlanStatus::Optimal;
}

PlanResult finish(PlanResult r, Clock::time_point t0) {
  r.total = since(t0);
  return r;
}

}  // namespace

PlanResult plan_all_regrasps(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  Recorder rec{t0, &opt, {}, &res};
  Plan p;
  if (all_regrasps(csp, opt, budget_for(opt, t0, nullptr), rec, res, p, "all-regrasps"))
    res.status = csp.transfer_targets().empty() ? PlanStatus::Optimal : PlanStatus::BestFound;
  return finish(std::move(res), t0);
}

PlanResult plan_anytime(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  Recorder rec{t0, &opt, {}, &res};
  anytime_into(csp, opt, budget_for(opt, t0, nullptr), rec, res);
  if (res.status == PlanStatus::BestFound && res.plan.regrasps == 0) res.status = PlanStatus::Optimal;
  return finish(std::move(res), t0);
}

PlanResult plan_naive(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  Recorder rec{t0, &opt, {}, &res};
  const Budget budget = budget_for(opt, t0, nullptr);
  const int K = static_cast<int>(csp.transfer_targets().size());
  const auto vars = all_variables(csp);
  std::uint64_t round = 0;
  for (int n = K; n >= 0; --n) {
    bool done = false;
    for_each_transfer_combination(csp, n, [&](const std::vector<TransferConstraint>& T) {
      Assignment a;
      const auto s = solve_complete(csp, vars, T, nullptr, a, mix(opt.seed * 104729 + ++round), budget, &res.stats);
      if (s == SearchStatus::BudgetOut) {
        res.status = PlanStatus::NoPlan;
        res.reason = "time limit before the naive search found a plan";
        done = true;
      } else if (s == SearchStatus::Solved) {
        rec.record(Plan{a, T, K - n}, "naive");
        res.status = PlanStatus::Optimal;
        done = true;
      }
      return !done;
    });
    if (done) return finish(std::move(res), t0);
  }
  // No plan even without transfers: some operation is infeasible; name it.
  Plan p;
  PlanResult probe;
  Recorder rp{t0, &opt, {}, &probe};
  all_regrasps(csp, opt, budget, rp, probe, p, "naive");
  res.status = PlanStatus::Infeasible;
  res.infeasible_operation = probe.infeasible_operation;
  res.reason = probe.reason.empty() ? "no plan" : probe.reason;
  return finish(std::move(res), t0);
}

PlanResult plan_exact(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  Recorder rec{t0, &opt, {}, &res};
  exact_into(csp, opt, budget_for(opt, t0, nullptr), rec, res);
  return finish(std::move(res), t0);
}

PlanResult plan_portfolio(const Csp& csp, const PlanOptions& opt) {
  const auto t0 = Clock::now();
  PlanResult res;
  std::atomic<bool> stop{false};
  Recorder rec{t0, &opt, {}, &res};
  const Budget budget = budget_for(opt, t0, &stop);
  PlanResult any_res, exact_res;
  if (opt.threads >= 2) {
    // The exact search is not stopped by the anytime one, so that the plan
    // returned (the exact search's) is the same at any thread count.
    std::thread anytime([&] { anytime_into(csp, opt, budget, rec, any_res); });
    exact_into(csp, opt, budget_for(opt, t0, nullptr), rec, exact_res);
    if (exact_res.status == PlanStatus::Optimal || exact_res.status == PlanStatus::Infeasible) stop = true;
    anytime.join();
  } else {
    // One thread: the all-regrasps plan first, then the exact search.
    Plan p;
    if (all_regrasps(csp, opt, budget, rec, any_res, p, "anytime")) exact_into(csp, opt, budget, rec, exact_res);
  }
  res.stats.nodes = any_res.stats.nodes + exact_res.stats.nodes;
  res.stats.steps = any_res.stats.steps + exact_res.stats.steps;
  if (exact_res.status == PlanStatus::Infeasible || any_res.status == PlanStatus::Infeasible) {
    const PlanResult& inf = exact_res.status == PlanStatus::Infeasible ? exact_res : any_res;
    res.status = PlanStatus::Infeasible;
    res.infeasible_operation = inf.infeasible_operation;
    res.reason = inf.reason;
  } else if (exact_res.status == PlanStatus::Optimal) {
    res.status = PlanStatus::Optimal;
    res.plan = exact_res.plan;  // the same plan at any thread count
  } else if (res.time_to_first >= 0) {
    res.status = res.plan.regrasps == 0 ? PlanStatus::Optimal : PlanStatus::BestFound;
    if (res.status == PlanStatus::BestFound) res.reason = exact_res.reason;
  } else {
    res.status = PlanStatus::NoPlan;
    res.reason = any_res.reason.empty() ? exact_res.reason : any_res.reason;
  }
  return finish(std::move(res), t0);
}

PlanResult plan(const Csp& csp, const std::string& algorithm, const PlanOptions& opt) {
  if (algorithm == "anytime") return plan_anytime(csp, opt);
  if (algorithm == "exact") return plan_exact(csp, opt);
  if (algorithm == "naive") return plan_naive(csp, opt);
  if (algorithm == "portfolio") return plan_portfolio(csp, opt);
  if (algorithm == "all-regrasps") return plan_all_regrasps(csp, opt);
  throw std::invalid_argument("unknown algorithm \"" + algorithm + "\"");
}

}  // namespace teamgrasp::planner
