// The planner's searches on 1,000 random tree-structured CSPs against a
// brute-force oracle written independently of the bitset machinery: it reads
// the generating instance (keys, producers, the compatibility function),
// never the Csp's packed tables, compatible() or transfer_options().
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <random>
#include <set>

#include "planner/csp.hpp"
#include "planner/solver.hpp"

using namespace teamgrasp::planner;

namespace {

std::uint64_t hash5(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d, std::uint64_t e) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::uint64_t v : {a, b, c, d, e}) h = (h ^ v) * 1099511628211ULL, h ^= h >> 29;
  return h;
}

// The generating instance: the spec and the compatibility function it was
// made from. The oracle reads these, never the Csp (its packed tables,
// compatible() or transfer_options()).
struct Generated {
  Csp::Spec spec;
  std::uint64_t seed = 0;
  double density = 0.5;
  bool compatible(int o, int a, std::uint32_t i, int b, std::uint32_t j) const {
    if (a > b) return compatible(o, b, j, a, i);
    return static_cast<double>(hash5(seed, o, a * 64 + i, b * 64 + j, 7) % 1000) < 1000 * density;
  }
};

Generated random_instance(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const int O = 2 + static_cast<int>(rng() % 4);  // 2-5 operations
  std::vector<int> consumer(O, -1);
  for (int i = 0; i + 1 < O; ++i) consumer[i] = i + 1 + static_cast<int>(rng() % (O - 1 - i));
  Generated g;
  Csp::Spec& spec = g.spec;
  spec.ops.resize(O);
  const int G = 6;  // grasp key pool
  for (int o = 0; o < O; ++o) {
    auto& op = spec.ops[o];
    for (int p = 0; p < o; ++p)
      if (consumer[p] == o) {
        op.producer.push_back(p);
        op.grasps.emplace_back();
      }
    const int parts = std::max<int>(1, 2 + static_cast<int>(rng() % 2) - static_cast<int>(op.producer.size()));
    for (int k = 0; k < parts && op.producer.size() < 4; ++k) {
      op.producer.push_back(-1);
      op.grasps.emplace_back();
    }
    for (auto& keys : op.grasps) {
      const int n = 2 + static_cast<int>(rng() % 3);
      for (int i = 0; i < n; ++i) keys.push_back(static_cast<std::uint32_t>(rng() % G));
      std::sort(keys.begin(), keys.end());
    }
  }
  g.seed = seed;
  g.density = 0.3 + 0.6 * std::uniform_real_distribution<>(0, 1)(rng);
  return g;
}

Csp to_csp(const Generated& g) {
  Csp::Spec spec = g.spec;
  spec.compatible = [&g](int o, int a, std::uint32_t i, int b, std::uint32_t j) { return g.compatible(o, a, i, b, j); };
  return Csp::from_spec(spec);
}

Csp random_csp(std::uint64_t seed) { return to_csp(random_instance(seed)); }

// ---- the oracle: plain enumeration over the generating instance ----
// Inputs are (operation, input); choice[o][k] is the input of the producer
// whose grasp input k of operation o keeps (-1: regrasp or a part).
using Choice = std::vector<std::vector<int>>;

bool brute_sat(const Generated& g, const std::vector<int>& ops, const Choice& choice) {
  const auto& spec = g.spec;
  std::vector<std::pair<int, int>> order;
  for (int o : ops)
    for (std::size_t k = 0; k < spec.ops[o].grasps.size(); ++k) order.emplace_back(o, static_cast<int>(k));
  std::vector<std::vector<int>> val(spec.ops.size());
  for (std::size_t o = 0; o < spec.ops.size(); ++o) val[o].assign(spec.ops[o].grasps.size(), -1);
  std::function<bool(std::size_t)> go = [&](std::size_t d) {
    if (d == order.size()) return true;
    const auto [o, k] = order[d];
    const auto& keys = spec.ops[o].grasps[k];
    for (std::uint32_t x = 0; x < keys.size(); ++x) {
      bool ok = true;
      for (int j = 0; j < k && ok; ++j) ok = g.compatible(o, j, val[o][j], k, x);
      const int p = spec.ops[o].producer[k];
      if (ok && p >= 0 && choice[o][k] >= 0) {
        const int s = choice[o][k];
        ok = val[p][s] >= 0 && spec.ops[p].grasps[s][val[p][s]] == keys[x];
      }
      if (!ok) continue;
      val[o][k] = static_cast<int>(x);
      if (go(d + 1)) return true;
      val[o][k] = -1;
    }
    return false;
  };
  return go(0);
}

// Minimum regrasps, or -1 when some operation is infeasible.
int brute_optimum(const Generated& g) {
  const auto& spec = g.spec;
  const int O = static_cast<int>(spec.ops.size());
  std::vector<int> all(O);
  Choice choice(O);
  std::vector<std::pair<int, int>> fed;  // every input fed by an operation
  for (int o = 0; o < O; ++o) {
    all[o] = o;
    choice[o].assign(spec.ops[o].grasps.size(), -1);
    for (std::size_t k = 0; k < spec.ops[o].grasps.size(); ++k)
      if (spec.ops[o].producer[k] >= 0) fed.emplace_back(o, static_cast<int>(k));
  }
  const int K = static_cast<int>(fed.size());
  int best = -1;
  // Every valid transfer set: per fed input, none or one input of its producer.
  std::function<void(std::size_t, int)> go = [&](std::size_t i, int kept) {
    if (i == fed.size()) {
      const int r = K - kept;
      if ((best < 0 || r < best) && brute_sat(g, all, choice)) best = r;
      return;
    }
    go(i + 1, kept);
    const auto [o, k] = fed[i];
    const int p = spec.ops[o].producer[k];
    for (int s = 0; s < static_cast<int>(spec.ops[p].grasps.size()); ++s) {
      choice[o][k] = s;
      go(i + 1, kept + 1);
    }
    choice[o][k] = -1;
  };
  go(0, 0);
  return best;
}

// A planner's plan against the generating instance (variables operation-major).
bool brute_check(const Generated& g, const Plan& plan, std::string& why) {
  const auto& spec = g.spec;
  std::vector<std::pair<int, int>> where;
  for (std::size_t o = 0; o < spec.ops.size(); ++o)
    for (std::size_t k = 0; k < spec.ops[o].grasps.size(); ++k) where.emplace_back(static_cast<int>(o), static_cast<int>(k));
  if (plan.values.size() != where.size()) return why = "size", false;
  auto key = [&](int v) { return spec.ops[where[v].first].grasps[where[v].second].at(plan.values[v]); };
  std::set<int> fed_kept;
  for (const auto& t : plan.transfers) {
    const auto [co, ck] = where.at(t.consumer);
    if (spec.ops[co].producer[ck] != where.at(t.source).first) return why = "transfer from the wrong operation", false;
    if (!fed_kept.insert(t.consumer).second) return why = "two transfers into one input", false;
    if (key(t.source) != key(t.consumer)) return why = "transfer changes the grasp", false;
  }
  int fed = 0;
  for (std::size_t v = 0; v < where.size(); ++v) {
    const auto [o, k] = where[v];
    fed += spec.ops[o].producer[k] >= 0;
    for (std::size_t u = 0; u < v; ++u)
      if (where[u].first == o && !g.compatible(o, where[u].second, plan.values[u], k, plan.values[v])) return why = "collision", false;
  }
  if (fed - static_cast<int>(plan.transfers.size()) != plan.regrasps) return why = "regrasp count", false;
  return true;
}

TEST(Solvers, ThousandRandomTreeCsps) {
  int feasible = 0, infeasible = 0, with_transfers = 0;
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) {
    const Generated gen = random_instance(seed);
    const Csp csp = to_csp(gen);
    // Per operation: the complete search agrees with the oracle.
    bool all_ops = true;
    Choice none(gen.spec.ops.size());
    for (std::size_t o = 0; o < gen.spec.ops.size(); ++o) none[o].assign(gen.spec.ops[o].grasps.size(), -1);
    for (int o = 0; o < csp.operation_count(); ++o) {
      std::vector<int> vars;
      for (int k = 0; k < csp.operation(o).variable_count; ++k) vars.push_back(csp.operation(o).first_variable + k);
      Assignment a;
      const auto s = solve_complete(csp, vars, {}, nullptr, a, seed, Budget{});
      const bool oracle = brute_sat(gen, {o}, none);
      ASSERT_EQ(s == SearchStatus::Solved, oracle) << "seed " << seed << " operation " << o;
      ASSERT_NE(s, SearchStatus::BudgetOut);
      all_ops = all_ops && oracle;
    }
    const int optimum = brute_optimum(gen);
    ASSERT_EQ(optimum >= 0, all_ops) << "seed " << seed;
    PlanOptions opt;
    opt.seed = seed;
    opt.time_limit = 10;
    opt.local.max_steps = 500;
    opt.local.restarts = 2;
    const auto exact = plan_exact(csp, opt);
    const auto naive = plan_naive(csp, opt);
    const auto any = plan_anytime(csp, opt);
    const auto port = plan_portfolio(csp, opt);
    if (optimum < 0) {
      ++infeasible;
      EXPECT_EQ(exact.status, PlanStatus::Infeasible) << "seed " << seed;
      EXPECT_EQ(naive.status, PlanStatus::Infeasible) << "seed " << seed;
      EXPECT_EQ(any.status, PlanStatus::Infeasible) << "seed " << seed;
      EXPECT_EQ(port.status, PlanStatus::Infeasible) << "seed " << seed;
      EXPECT_GE(exact.infeasible_operation, 0);
      continue;
    }
    ++feasible;
    with_transfers += optimum < static_cast<int>(csp.transfer_targets().size());
    ASSERT_EQ(exact.status, PlanStatus::Optimal) << "seed " << seed;
    EXPECT_EQ(exact.plan.regrasps, optimum) << "seed " << seed;
    ASSERT_EQ(naive.status, PlanStatus::Optimal) << "seed " << seed;
    EXPECT_EQ(naive.plan.regrasps, optimum) << "seed " << seed;
    ASSERT_EQ(port.status, PlanStatus::Optimal) << "seed " << seed;
    EXPECT_EQ(port.plan.regrasps, optimum) << "seed " << seed;
    for (const auto* r : {&exact, &naive, &any, &port}) {
      std::string why;
      EXPECT_TRUE(check_plan(csp, r->plan, &why)) << "seed " << seed << ": " << why;
      EXPECT_TRUE(brute_check(gen, r->plan, why)) << "seed " << seed << ": " << why;
    }
    // Anytime: never worse than the optimum's bound, never getting worse.
    EXPECT_GE(any.plan.regrasps, optimum);
    for (std::size_t i = 1; i < any.trace.size(); ++i) EXPECT_LT(any.trace[i].regrasps, any.trace[i - 1].regrasps);
    if (any.status == PlanStatus::Optimal) {
      EXPECT_EQ(any.plan.regrasps, 0);
    }
  }
  std::printf("random CSPs: %d feasible (%d keep at least one transfer), %d with an infeasible operation\n", feasible,
              with_transfers, infeasible);
  EXPECT_GT(feasible, 200);
  EXPECT_GT(infeasible, 20);
  EXPECT_GT(with_transfers, 100);
}

TEST(Solvers, MinConflictsClaimsOnlyConsistentAssignments) {
  int solved = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    const Csp csp = random_csp(seed * 17);
    Assignment a(csp.variable_count(), 0);
    for (const auto& T : transfer_combinations(csp, static_cast<int>(csp.transfer_targets().size()))) {
      Assignment b = a;
      if (min_conflicts(csp, T, b, seed, MinConflictsOptions{300, 1}, Budget{})) {
        ++solved;
        EXPECT_EQ(violations(csp, T, b), 0u);
      }
    }
  }
  EXPECT_GT(solved, 10);
}

TEST(Solvers, TransferCombinationsAreValid) {
  const Csp csp = random_csp(4242);
  const int K = static_cast<int>(csp.transfer_targets().size());
  std::size_t total = 0;
  for (int n = 0; n <= K; ++n) {
    const auto combos = transfer_combinations(csp, n);
    std::set<std::vector<std::pair<int, int>>> seen;
    for (const auto& T : combos) {
      EXPECT_EQ(static_cast<int>(T.size()), n);
      std::set<int> targets;
      std::vector<std::pair<int, int>> key;
      for (const auto& t : T) {
        EXPECT_TRUE(targets.insert(t.consumer).second);
        EXPECT_EQ(csp.variable(t.source).operation, csp.variable(t.consumer).producer);
        key.emplace_back(t.source, t.consumer);
      }
      EXPECT_TRUE(seen.insert(key).second);
    }
    total += combos.size();
  }
  // Sum over subsets of the product of source counts = prod (1 + sources).
  std::size_t expect = 1;
  for (int c : csp.transfer_targets()) expect *= 1 + csp.transfer_options(c).size();
  EXPECT_EQ(total, expect);
}

TEST(Solvers, BudgetStopsTheSearch) {
  const Csp csp = random_csp(99);
  Budget b;
  b.max_nodes = 1;
  std::vector<int> all(csp.variable_count());
  for (int v = 0; v < csp.variable_count(); ++v) all[v] = v;
  Assignment a;
  EXPECT_EQ(solve_complete(csp, all, {}, nullptr, a, 1, b), SearchStatus::BudgetOut);
}

}  // namespace
