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
  const auto nbrs = mc_neighbors(csp, T);
  const int V = csp.variable_count();
  const int NT = csp.type_count();
  const auto groups = binding_groups(csp, T);
  std::vector<std::vector<int>> groups_of(V);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (int v : groups[g].vars) groups_of[v].push_back(static_cast<int>(g));
  std::vector<int> used(groups.size() * NT, 0);
  auto count_used = [&]() {
    std::fill(used.begin(), used.end(), 0);
    for (std::size_t g = 0; g < groups.size(); ++g)
      for (int v : groups[g].vars) ++used[g * NT + csp.variable(v).type[a[v]]];
  };
  auto over = [&](int g, int t) { return used[static_cast<std::size_t>(g) * NT + t] > groups[g].cap[t]; };
  std::mt19937_64 rng(seed);
  const Assignment start = a;
  std::vector<int> conflicted;
  // Bit-sliced conflict counters (4 planes and a saturation plane: counts
  // up to 15, then 15 for anything more).
  std::vector<std::uint64_t> c0, c1, c2, c3, sat, inc;
  std::uint64_t steps = 0;
  if (stats) ++stats->searches;
  auto add = [&](std::size_t W) {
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
  };
  for (int attempt = 0; attempt <= opt.restarts; ++attempt) {
    if (attempt > 0) a = start;
    for (std::uint64_t s = 0; s < opt.max_steps; ++s) {
      if (!groups.empty()) count_used();
      conflicted.clear();
      for (int v = 0; v < V; ++v) {
        bool bad = false;
        for (const auto& nb : nbrs[v])
          if (!satisfied(csp, v, a[v], nb, a[nb.var])) {
            bad = true;
            break;
          }
        for (int g : groups_of[v])
          if (!bad && over(g, static_cast<int>(csp.variable(v).type[a[v]]))) bad = true;
        if (bad) conflicted.push_back(v);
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
      sat.assign(W, 0);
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
        add(W);
      }
      // Team limits: a value of type t costs one conflict per robot over the
      // cap of every group of v (counting v itself as of type t).
      const int cur = static_cast<int>(csp.variable(v).type[a[v]]);
      for (int g : groups_of[v])
        for (int t = 0; t < NT; ++t) {
          const int with_v = used[static_cast<std::size_t>(g) * NT + t] + (t == cur ? 0 : 1);
          const int excess = std::min(with_v - groups[g].cap[t], 16);
          if (excess <= 0) continue;
          const auto* m = csp.type_mask(v, t).words();
          for (std::size_t w = 0; w < W; ++w) inc[w] = m[w];
          for (int e = 0; e < excess; ++e) add(W);
        }
      if (n % 64) {
        const std::uint64_t valid = (std::uint64_t{1} << (n % 64)) - 1;
        // Padding values count as maximal conflicts.
        sat[W - 1] |= ~valid;
      }
      for (std::size_t w = 0; w < W; ++w) {
        c0[w] |= sat[w];
        c1[w] |= sat[w];
        c2[w] |= sat[w];
        c3[w] |= sat[w];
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

}  // namespace teamgrasp::planner
