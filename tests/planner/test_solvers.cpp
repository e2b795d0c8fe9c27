// The planner's searches on 1,000 random tree-structured CSPs against a
// brute-force oracle written independently of the bitset machinery.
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

Csp random_csp(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const int O = 2 + static_cast<int>(rng() % 4);  // 2-5 operations
  std::vector<int> consumer(O, -1);
  for (int i = 0; i + 1 < O; ++i) consumer[i] = i + 1 + static_cast<int>(rng() % (O - 1 - i));
  Csp::Spec spec;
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
    for (auto& g : op.grasps) {
      const int n = 2 + static_cast<int>(rng() % 3);
      for (int i = 0; i < n; ++i) g.push_back(static_cast<std::uint32_t>(rng() % G));
      std::sort(g.begin(), g.end());
    }
  }
  const double density = 0.3 + 0.6 * std::uniform_real_distribution<>(0, 1)(rng);
  spec.compatible = [seed, density](int o, int a, std::uint32_t i, int b, std::uint32_t j) {
    return static_cast<double>(hash5(seed, o, a * 64 + i, b * 64 + j, 7) % 1000) < 1000 * density;
  };
  return Csp::from_spec(spec);
}

// ---- the oracle: plain enumeration, no bitsets ----
bool brute_sat(const Csp& csp, const std::vector<int>& vars, const std::vector<TransferConstraint>& T) {
  std::vector<int> val(csp.variable_count(), -1);
  std::function<bool(std::size_t)> go = [&](std::size_t d) {
    if (d == vars.size()) return true;
    const int v = vars[d];
    for (std::uint32_t x = 0; x < csp.variable(v).size; ++x) {
      bool ok = true;
      for (std::size_t e = 0; e < d && ok; ++e) {
        const int u = vars[e];
        if (csp.linked(u, v)) ok = csp.compatible(u, val[u], v, x);
      }
      for (const auto& t : T) {
        if (!ok) break;
        if (t.consumer == v && val[t.source] >= 0) ok = csp.variable(t.source).grasp[val[t.source]] == csp.variable(v).grasp[x];
        if (t.source == v && val[t.consumer] >= 0) ok = csp.variable(t.consumer).grasp[val[t.consumer]] == csp.variable(v).grasp[x];
      }
      if (!ok) continue;
      val[v] = static_cast<int>(x);
      if (go(d + 1)) return true;
      val[v] = -1;
    }
    return false;
  };
  return go(0);
}

// Minimum regrasps, or -1 when some operation is infeasible.
int brute_optimum(const Csp& csp) {
  std::vector<int> all(csp.variable_count());
  for (int v = 0; v < csp.variable_count(); ++v) all[v] = v;
  const int K = static_cast<int>(csp.transfer_targets().size());
  // Every valid transfer set: per target, none or one source.
  std::vector<std::vector<TransferConstraint>> opts;
  for (int c : csp.transfer_targets()) opts.push_back(csp.transfer_options(c));
  int best = -1;
  std::vector<TransferConstraint> T;
  std::function<void(std::size_t)> go = [&](std::size_t i) {
    if (i == opts.size()) {
      const int r = K - static_cast<int>(T.size());
      if ((best < 0 || r < best) && brute_sat(csp, all, T)) best = r;
      return;
    }
    go(i + 1);
    for (const auto& t : opts[i]) {
      T.push_back(t);
      go(i + 1);
      T.pop_back();
    }
  };
  go(0);
  return best;
}

TEST(Solvers, ThousandRandomTreeCsps) {
  int feasible = 0, infeasible = 0, with_transfers = 0;
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) {
    const Csp csp = random_csp(seed);
    // Per operation: the complete search agrees with the oracle.
    bool all_ops = true;
    for (int o = 0; o < csp.operation_count(); ++o) {
      std::vector<int> vars;
      for (int k = 0; k < csp.operation(o).variable_count; ++k) vars.push_back(csp.operation(o).first_variable + k);
      Assignment a;
      const auto s = solve_complete(csp, vars, {}, nullptr, a, seed, Budget{});
      const bool oracle = brute_sat(csp, vars, {});
      ASSERT_EQ(s == SearchStatus::Solved, oracle) << "seed " << seed << " operation " << o;
      ASSERT_NE(s, SearchStatus::BudgetOut);
      all_ops = all_ops && oracle;
    }
    const int optimum = brute_optimum(csp);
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
    }
    // Anytime: never worse than the optimum's bound, never getting worse.
    EXPECT_GE(any.plan.regrasps, optimum);
    for (std::size_t i = 1; i < any.trace.size(); ++i) EXPECT_LT(any.trace[i].regrasps, any.trace[i - 1].regrasps);
    if (any.status == PlanStatus::Optimal) EXPECT_EQ(any.plan.regrasps, 0);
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
