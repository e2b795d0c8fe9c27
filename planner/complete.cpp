#include "planner/complete.hpp"

#include <algorithm>
#include <memory>
#include <numeric>

namespace teamgrasp::planner {

namespace {

// SplitMix64: a seed is its whole state (no seeding cost), and the sequence is
// the same on every platform (std::shuffle's use of a URBG is not).
struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n) (Lemire's multiply-shift; the bias below 2^-32 for n < 2^32 does not matter for an order).
  std::uint32_t below(std::uint32_t n) {
    return static_cast<std::uint32_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }
};

void draw_order(std::vector<std::uint32_t>& order, std::uint32_t size, SplitMix64& rng) {
  order.resize(size);
  std::iota(order.begin(), order.end(), 0u);
  for (std::uint32_t i = size; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
}

struct Neighbor {
  int local;  // index in the search's variable list
  int kind;   // 0 collision, 1 transfer (the other end is the consumer), 2 transfer (the other end is the source)
};

class Complete {
 public:
  Complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
           std::uint64_t seed, const ValueOrders* orders, const std::vector<CapacityGroup>& groups)
      : csp_(csp), vars_(vars) {
    const int n = static_cast<int>(vars.size());
    std::vector<int> local(csp.variable_count(), -1);
    for (int i = 0; i < n; ++i) local[vars[i]] = i;
    nbrs_.resize(n);
    // Collision neighbours: the variables of the same operation (contiguous)
    // that are in the set, in the set's order.
    for (int i = 0; i < n; ++i) {
      const auto& op = csp.operation(csp.variable(vars[i]).operation);
      std::vector<int> js;
      for (int b = op.first_variable; b < op.first_variable + op.variable_count; ++b)
        if (b != vars[i] && local[b] >= 0) js.push_back(local[b]);
      std::sort(js.begin(), js.end());
      for (int j : js) nbrs_[i].push_back({j, 0});
    }
    for (const auto& t : T) {
      const int s = local[t.source], c = local[t.consumer];
      if (s < 0 || c < 0) continue;
      nbrs_[s].push_back({c, 1});
      nbrs_[c].push_back({s, 2});
    }
    dom_.resize(n);
    order_.resize(n);
    if (!orders) own_orders_.resize(n);
    SplitMix64 rng{seed};
    for (int i = 0; i < n; ++i) {
      const auto size = csp.variable(vars[i]).size;
      dom_[i] = Bitset(size, true);
      if (orders) {
        order_[i] = &(*orders)[vars[i]];
      } else {
        draw_order(own_orders_[i], size, rng);
        order_[i] = &own_orders_[i];
      }
    }
    rank_.resize(n);
    for (int i = 0; i < n; ++i) {
      rank_[i].resize(order_[i]->size());
      for (std::uint32_t k = 0; k < order_[i]->size(); ++k) rank_[i][(*order_[i])[k]] = k;
    }
    left_.resize(n);
    saved_.resize(n);  // per depth: a copy of the domains, its memory reused by every later node at that depth
    value_.assign(n, -1);
    // Team limits: groups in local indices.
    member_of_.resize(n);
    for (const auto& g : groups) {
      Group lg;
      lg.cap = g.cap;
      for (int v : g.vars)
        if (local[v] >= 0) lg.members.push_back(local[v]);
      if (lg.members.empty()) continue;
      // A type whose cap is already reached (or the members are too few to
      // reach it) matters from the start, or never.
      bool binding = false;
      for (int c : lg.cap) binding = binding || c < static_cast<int>(lg.members.size());
      if (!binding) continue;
      for (int m : lg.members) member_of_[m].push_back(static_cast<int>(groups_.size()));
      groups_.push_back(std::move(lg));
    }
    used_.assign(groups_.size() * csp.type_count(), 0);
  }

  /// Starts a search: every variable's domain from `domains` (indexed by
  /// variable; nullptr or an empty bitset: all values), nothing assigned.
  /// The memory of the last search is reused.
  void reset(const std::vector<Bitset>* domains) {
    for (std::size_t i = 0; i < vars_.size(); ++i) {
      const Bitset* d = domains && (*domains)[vars_[i]].size() != 0 ? &(*domains)[vars_[i]] : nullptr;
      if (d) dom_[i] = *d;  // same size: copies words only
      else dom_[i].set_all();
    }
    std::fill(value_.begin(), value_.end(), -1);
    std::fill(used_.begin(), used_.end(), 0);
    initially_empty_ = false;
    for (const auto& g : groups_)
      for (int t = 0; t < csp_.type_count(); ++t)
        if (g.cap[t] <= 0)
          for (int m : g.members) initially_empty_ = !dom_[m].and_not_with(csp_.type_mask(vars_[m], t)) || initially_empty_;
  }

  /// After reset: keeps only the values [first, last) of vars[i].
  void keep_range(int i, std::size_t first, std::size_t last) { dom_[i].keep_range(first, last); }

  SearchStatus run(Assignment& out, const Budget& budget, SearchStats& stats) {
    budget_ = &budget;
    stats_ = &stats;
    if (initially_empty_ || !pigeonholes_fit()) return SearchStatus::Infeasible;
    for (const auto& d : dom_)
      if (d.none()) return SearchStatus::Infeasible;
    const SearchStatus s = dfs(0);
    if (s == SearchStatus::Solved)
      for (std::size_t i = 0; i < vars_.size(); ++i) out[vars_[i]] = value_[i];
    return s;
  }

 private:
  struct Group {
    std::vector<int> members;
    std::vector<int> cap;
  };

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
    if (!groups_.empty()) {
      const int T = csp_.type_count();
      const int t = static_cast<int>(csp_.variable(gx).type[i]);
      for (int g : member_of_[x]) {
        const int u = used_[static_cast<std::size_t>(g) * T + t];
        if (u > groups_[g].cap[t]) return false;
        if (u == groups_[g].cap[t])
          for (int m : groups_[g].members)
            if (value_[m] < 0 && !dom_[m].and_not_with(csp_.type_mask(vars_[m], t))) return false;
      }
      if (!pigeonholes_fit()) return false;
    }
    return true;
  }

  // Per group and type: the robots already used plus the unassigned members
  // that can only take that type must fit the cap (and, over all types, the
  // unassigned members must fit what is left).
  bool pigeonholes_fit() const {
    const int T = csp_.type_count();
    std::vector<int> only(T);
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      int left = 0, open = 0;
      std::fill(only.begin(), only.end(), 0);
      for (int t = 0; t < T; ++t) left += std::max(0, groups_[g].cap[t] - used_[g * T + t]);
      for (int m : groups_[g].members) {
        if (value_[m] >= 0) continue;
        ++open;
        if (T == 1) continue;
        int kind = -1, kinds = 0;
        for (int t = 0; t < T && kinds < 2; ++t)
          if (dom_[m].intersects(csp_.type_mask(vars_[m], t))) {
            kind = t;
            ++kinds;
          }
        if (kinds == 1) ++only[kind];
      }
      if (open > left) return false;
      for (int t = 0; t < T; ++t)
        if (used_[g * T + t] + only[t] > groups_[g].cap[t]) return false;
    }
    return true;
  }

  void use(int x, std::uint32_t i, int delta) {
    if (member_of_[x].empty()) return;
    const int T = csp_.type_count();
    const int t = static_cast<int>(csp_.variable(vars_[x]).type[i]);
    for (int g : member_of_[x]) used_[static_cast<std::size_t>(g) * T + t] += delta;
  }

  SearchStatus dfs(std::size_t depth) {
    if (depth == vars_.size()) return SearchStatus::Solved;
    // MRV: the unassigned variable with the fewest values left.
    int x = -1;
    std::size_t best = SIZE_MAX;
    for (std::size_t i = 0; i < vars_.size(); ++i) {
      if (value_[i] >= 0) continue;
      const std::size_t c = dom_[i].count_below(best);
      if (c < best) {
        best = c;
        x = static_cast<int>(i);
      }
    }
    std::vector<Bitset>& saved = saved_[depth];
    saved = dom_;  // same sizes: copies words into the memory held from the last visit
    auto attempt = [&](std::uint32_t i, SearchStatus& s) {
      if (budget_->out(++stats_->nodes)) {
        s = SearchStatus::BudgetOut;
        return true;
      }
      value_[x] = static_cast<std::int32_t>(i);
      use(x, i, +1);
      if (filter(x, i)) {
        s = dfs(depth + 1);
        if (s != SearchStatus::Infeasible) return true;
      }
      use(x, i, -1);
      dom_ = saved;
      value_[x] = -1;
      return false;
    };
    SearchStatus s = SearchStatus::Infeasible;
    const auto& order = *order_[x];
    if (best * 16 < order.size()) {
      // Few values left: their set bits, sorted by their place in the order
      // (the same values in the same order as the scan below, without
      // visiting every value of the domain).
      auto& left = left_[depth];
      left.clear();
      const Bitset& d = saved[x];
      for (std::size_t i = d.find_first(); i < d.size(); i = d.find_next(i + 1)) left.push_back(static_cast<std::uint32_t>(i));
      const auto& rank = rank_[x];
      std::sort(left.begin(), left.end(), [&rank](std::uint32_t a, std::uint32_t b) { return rank[a] < rank[b]; });
      for (std::uint32_t i : left)
        if (attempt(i, s)) return s;
      return SearchStatus::Infeasible;
    }
    for (std::uint32_t i : order) {
      if (!saved[x].test(i)) continue;
      if (attempt(i, s)) return s;
    }
    return SearchStatus::Infeasible;
  }

  const Csp& csp_;
  const std::vector<int>& vars_;
  const Budget* budget_ = nullptr;
  SearchStats* stats_ = nullptr;
  std::vector<std::vector<Neighbor>> nbrs_;
  std::vector<const std::vector<std::uint32_t>*> order_;
  std::vector<std::vector<std::uint32_t>> own_orders_;
  std::vector<Bitset> dom_;
  std::vector<std::vector<Bitset>> saved_;
  std::vector<std::vector<std::uint32_t>> rank_;  // per variable: value -> place in its order
  std::vector<std::vector<std::uint32_t>> left_;  // per depth: the values left, in order
  std::vector<std::int32_t> value_;
  std::vector<Group> groups_;
  std::vector<std::vector<int>> member_of_;
  std::vector<int> used_;  // groups x types
  bool initially_empty_ = false;
};

}  // namespace

namespace {
// One search, its value orders drawn from `seed` or taken from `orders`.
SearchStatus solve_once(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                        const std::vector<Bitset>* domains, Assignment& out, std::uint64_t seed,
                        const ValueOrders* orders, const Budget& budget, SearchStats* stats,
                        const std::vector<CapacityGroup>* groups) {
  SearchStats local;
  SearchStats& st = stats ? *stats : local;
  ++st.searches;
  if (out.size() != static_cast<std::size_t>(csp.variable_count())) out.assign(csp.variable_count(), -1);
  const std::vector<CapacityGroup> own = groups ? std::vector<CapacityGroup>{} : capacity_groups(csp, vars, T);
  Complete search(csp, vars, T, seed, orders, groups ? *groups : own);
  search.reset(domains);
  return search.run(out, budget, st);
}
}  // namespace

SearchStatus solve_complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                            const std::vector<Bitset>* domains, Assignment& out, std::uint64_t seed,
                            const Budget& budget, SearchStats* stats, const std::vector<CapacityGroup>* groups) {
  return solve_once(csp, vars, T, domains, out, seed, nullptr, budget, stats, groups);
}

ValueOrders draw_value_orders(const Csp& csp, std::uint64_t seed) {
  ValueOrders orders(csp.variable_count());
  SplitMix64 rng{seed};
  for (int v = 0; v < csp.variable_count(); ++v) draw_order(orders[v], csp.variable(v).size, rng);
  return orders;
}

SearchStatus solve_complete(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                            const std::vector<Bitset>* domains, Assignment& out, const ValueOrders& orders,
                            const Budget& budget, SearchStats* stats, const std::vector<CapacityGroup>* groups) {
  return solve_once(csp, vars, T, domains, out, 0, &orders, budget, stats, groups);
}

struct CompleteSearch::Impl {
  std::vector<int> vars;
  std::vector<int> local;  // variable -> index in vars, or -1
  Complete search;
  Impl(const Csp& csp, const std::vector<int>& v, const std::vector<TransferConstraint>& T, const ValueOrders& orders,
       const std::vector<CapacityGroup>& groups)
      : vars(v), local(csp.variable_count(), -1), search(csp, vars, T, 0, &orders, groups) {
    for (std::size_t i = 0; i < vars.size(); ++i) local[vars[i]] = static_cast<int>(i);
  }
};

CompleteSearch::CompleteSearch(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T,
                               const ValueOrders& orders, const std::vector<CapacityGroup>* groups)
    : impl_(std::make_unique<Impl>(csp, vars, T, orders, groups ? *groups : capacity_groups(csp, vars, T))) {}

CompleteSearch::~CompleteSearch() = default;

SearchStatus CompleteSearch::solve(const std::vector<Bitset>* domains, Assignment& out, const Budget& budget,
                                   SearchStats* stats, int restrict_variable, std::size_t first, std::size_t last) {
  SearchStats local;
  SearchStats& st = stats ? *stats : local;
  ++st.searches;
  if (out.size() != impl_->local.size()) out.assign(impl_->local.size(), -1);
  impl_->search.reset(domains);
  if (restrict_variable >= 0 && impl_->local[restrict_variable] >= 0)
    impl_->search.keep_range(impl_->local[restrict_variable], first, last);
  return impl_->search.run(out, budget, st);
}

}  // namespace teamgrasp::planner
