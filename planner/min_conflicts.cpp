#include "planner/min_conflicts.hpp"

#include <algorithm>
#include <bit>
#include <random>

namespace teamgrasp::planner {

namespace {

struct McNeighbor {
  int var;
  int kind;  // 0 collision, 1/2 transfer
};

std::vector<std::vector<McNeighbor>> mc_neighbors(const Csp& csp, const std::vector<TransferConstraint>& T) {
  std::vector<std::vector<McNeighbor>> n(csp.variable_count());
  for (int a = 0; a < csp.variable_count(); ++a) {
    const auto& op = csp.operation(csp.variable(a).operation);  // its variables are contiguous
    for (int b = op.first_variable; b < op.first_variable + op.variable_count; ++b)
      if (b != a) n[a].push_back({b, 0});
  }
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

// Groups that can bind (fewer robots of some type than members).
std::vector<CapacityGroup> binding_groups(const Csp& csp, const std::vector<TransferConstraint>& T) {
  std::vector<CapacityGroup> out;
  for (auto& g : capacity_groups(csp, detail::all_variables(csp), T)) {
    bool binding = false;
    for (int c : g.cap) binding = binding || c < static_cast<int>(g.vars.size());
    if (binding) out.push_back(std::move(g));
  }
  return out;
}

// Bit-sliced conflict counters over the values of one variable (4 planes
// and a saturation plane: counts up to 15, then 15 for anything more).
struct ConflictCounts {
  std::vector<std::uint64_t> c0, c1, c2, c3, sat;
  std::vector<std::uint64_t> inc;  // the values to count once more, by add()

  void clear(std::size_t W) {
    c0.assign(W, 0);
    c1.assign(W, 0);
    c2.assign(W, 0);
    c3.assign(W, 0);
    sat.assign(W, 0);
    inc.resize(W);
  }

  // One more conflict for every value in inc.
  void add(std::size_t W) {
    for (std::size_t w = 0; w < W; ++w) {
      const std::uint64_t k1 = c0[w] & inc[w];
      c0[w] ^= inc[w];
      const std::uint64_t k2 = c1[w] & k1;
      c1[w] ^= k1;
      const std::uint64_t k3 = c2[w] & k2;
      c2[w] ^= k2;
      sat[w] |= c3[w] & k3;  // past 15
      c3[w] ^= k3;
    }
  }

  // The values of a word without a conflict.
  std::uint64_t conflict_free(std::size_t w) const { return ~(c0[w] | c1[w] | c2[w] | c3[w]); }

  int count(std::uint32_t x) const {
    const std::size_t w = x / 64, b = x % 64;
    return static_cast<int>(((c0[w] >> b) & 1) + 2 * ((c1[w] >> b) & 1) + 4 * ((c2[w] >> b) & 1) +
                            8 * ((c3[w] >> b) & 1));
  }
};

// The search of min_conflicts: its neighbours, groups and counters, made
// once and reused at every step of every try.
class MinConflicts {
 public:
  MinConflicts(const Csp& csp, const std::vector<TransferConstraint>& T, Assignment& a, std::uint64_t seed)
      : csp_(csp), a_(a), nbrs_(mc_neighbors(csp, T)), V_(csp.variable_count()), NT_(csp.type_count()),
        groups_(binding_groups(csp, T)), groups_of_(V_), used_(groups_.size() * NT_, 0), rng_(seed) {
    for (std::size_t g = 0; g < groups_.size(); ++g)
      for (int v : groups_[g].vars) groups_of_[v].push_back(static_cast<int>(g));
  }

  bool run(const MinConflictsOptions& opt, const Budget& budget, SearchStats* stats) {
    const Assignment start = a_;
    std::uint64_t steps = 0;
    if (stats) ++stats->searches;
    for (int attempt = 0; attempt <= opt.restarts; ++attempt) {
      if (attempt > 0) a_ = start;
      for (std::uint64_t s = 0; s < opt.max_steps; ++s) {
        if (!groups_.empty()) count_used();
        collect_conflicted();
        if (conflicted_.empty()) {
          if (stats) stats->steps += steps;
          return true;
        }
        if (budget.out(++steps)) {
          if (stats) stats->steps += steps;
          return false;
        }
        const int v = conflicted_[rng_() % conflicted_.size()];
        count_conflicts(v);
        a_[v] = static_cast<std::int32_t>(pick_value(csp_.variable(v).size));
      }
    }
    if (stats) stats->steps += steps;
    return false;
  }

 private:
  void count_used() {
    std::fill(used_.begin(), used_.end(), 0);
    for (std::size_t g = 0; g < groups_.size(); ++g)
      for (int v : groups_[g].vars) ++used_[g * NT_ + csp_.variable(v).type[a_[v]]];
  }

  bool over(int g, int t) const { return used_[static_cast<std::size_t>(g) * NT_ + t] > groups_[g].cap[t]; }

  // The variables that break a constraint or sit in a group over its cap.
  void collect_conflicted() {
    // Locals for the members the neighbour loop reads, which the compiler
    // then keeps in registers (read through `this`, min-conflicts ran about
    // 7% slower on the hard instances).
    const Csp& csp = csp_;
    const Assignment& a = a_;
    conflicted_.clear();
    for (int v = 0; v < V_; ++v) {
      bool bad = false;
      for (const auto& nb : nbrs_[v])
        if (!satisfied(csp, v, a[v], nb, a[nb.var])) {
          bad = true;
          break;
        }
      for (int g : groups_of_[v])
        if (!bad && over(g, static_cast<int>(csp.variable(v).type[a[v]]))) bad = true;
      if (bad) conflicted_.push_back(v);
    }
  }

  // The conflicts of every value of v with the others' current values.
  void count_conflicts(int v) {
    const std::uint32_t n = csp_.variable(v).size;
    const std::size_t W = (n + 63) / 64;
    counts_.clear(W);
    for (const auto& nb : nbrs_[v]) {
      violating_values(v, nb, W);
      counts_.add(W);
    }
    add_team_conflicts(v, W);
    if (n % 64) {
      const std::uint64_t valid = (std::uint64_t{1} << (n % 64)) - 1;
      // Padding values count as maximal conflicts.
      counts_.sat[W - 1] |= ~valid;
    }
    for (std::size_t w = 0; w < W; ++w) {
      counts_.c0[w] |= counts_.sat[w];
      counts_.c1[w] |= counts_.sat[w];
      counts_.c2[w] |= counts_.sat[w];
      counts_.c3[w] |= counts_.sat[w];
    }
  }

  // inc = values of v that violate the constraint with nb's current value.
  void violating_values(int v, const McNeighbor& nb, std::size_t W) {
    std::vector<std::uint64_t>& inc = counts_.inc;
    if (nb.kind == 0) {
      const std::uint64_t* row = csp_.row(nb.var, v, static_cast<std::uint32_t>(a_[nb.var]));
      for (std::size_t w = 0; w < W; ++w) inc[w] = ~row[w];
      return;
    }
    const auto r = csp_.grasp_range(v, csp_.variable(nb.var).grasp[a_[nb.var]]);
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

  // Team limits: a value of type t costs one conflict per robot over the
  // cap of every group of v (counting v itself as of type t).
  void add_team_conflicts(int v, std::size_t W) {
    const int cur = static_cast<int>(csp_.variable(v).type[a_[v]]);
    for (int g : groups_of_[v])
      for (int t = 0; t < NT_; ++t) {
        const int with_v = used_[static_cast<std::size_t>(g) * NT_ + t] + (t == cur ? 0 : 1);
        const int excess = std::min(with_v - groups_[g].cap[t], 16);
        if (excess <= 0) continue;
        const auto* m = csp_.type_mask(v, t).words();
        for (std::size_t w = 0; w < W; ++w) counts_.inc[w] = m[w];
        for (int e = 0; e < excess; ++e) counts_.add(W);
      }
  }

  // The values with the fewest conflicts, ties at random.
  std::uint32_t pick_value(std::uint32_t n) {
    const std::size_t W = (n + 63) / 64;
    std::size_t zero = 0;
    for (std::size_t w = 0; w < W; ++w) zero += static_cast<std::size_t>(std::popcount(counts_.conflict_free(w)));
    if (zero > 0) {
      std::size_t k = rng_() % zero;
      for (std::size_t w = 0; w < W; ++w) {
        std::uint64_t m = counts_.conflict_free(w);
        const auto c = static_cast<std::size_t>(std::popcount(m));
        if (k < c) {
          for (std::size_t i = 0; i < k; ++i) m &= m - 1;
          return static_cast<std::uint32_t>(w * 64 + std::countr_zero(m));
        }
        k -= c;
      }
      return 0;
    }
    int best = 99;
    std::uint32_t ties = 0, pick = 0;
    for (std::uint32_t x = 0; x < n; ++x) {
      const int c = counts_.count(x);
      if (c < best) {
        best = c;
        ties = 1;
        pick = x;
      } else if (c == best && rng_() % ++ties == 0) {
        pick = x;  // reservoir sampling among ties
      }
    }
    return pick;
  }

  const Csp& csp_;
  Assignment& a_;
  const std::vector<std::vector<McNeighbor>> nbrs_;
  const int V_;
  const int NT_;
  const std::vector<CapacityGroup> groups_;
  std::vector<std::vector<int>> groups_of_;
  std::vector<int> used_;  // per group and type: the values of that type
  std::mt19937_64 rng_;
  std::vector<int> conflicted_;
  ConflictCounts counts_;
};

}  // namespace

std::size_t violations(const Csp& csp, const std::vector<TransferConstraint>& T, const Assignment& a) {
  std::size_t n = 0;
  for (int u = 0; u < csp.variable_count(); ++u)
    for (int v = u + 1; v < csp.variable_count() && csp.linked(u, v); ++v)
      if (!csp.compatible(u, a[u], v, a[v])) ++n;
  for (const auto& t : T)
    if (!csp.transfer_holds(t, a[t.source], a[t.consumer])) ++n;
  for (const auto& g : binding_groups(csp, T)) {
    std::vector<int> used(csp.type_count(), 0);
    for (int v : g.vars) ++used[csp.variable(v).type[a[v]]];
    for (int t = 0; t < csp.type_count(); ++t) n += static_cast<std::size_t>(std::max(0, used[t] - g.cap[t]));
  }
  return n;
}

bool min_conflicts(const Csp& csp, const std::vector<TransferConstraint>& T, Assignment& a, std::uint64_t seed,
                   const MinConflictsOptions& opt, const Budget& budget, SearchStats* stats) {
  return MinConflicts(csp, T, a, seed).run(opt, budget, stats);
}

}  // namespace teamgrasp::planner
