// The hard instances (known optima > 0, tight tables, team limits) against
// their brute-force oracle, which reads only the generating predicates, and
// every planner algorithm against both.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "hard.hpp"
#include "oracle.hpp"
#include "planner/solver.hpp"

using namespace teamgrasp;
using namespace teamgrasp::instances;

namespace {

std::vector<std::pair<int, int>> pairs(const planner::Plan& p) {
  std::vector<std::pair<int, int>> t;
  for (const auto& x : p.transfers) t.emplace_back(x.source, x.consumer);
  return t;
}

const std::vector<Instance>& small() {
  static const std::vector<Instance> v = small_instances();
  return v;
}

TEST(HardInstances, OracleFindsTheKnownOptimum) {
  int with_team = 0, collision = 0;
  for (const auto& in : small()) {
    ASSERT_TRUE(in.small);
    const auto r = brute_force(in);
    ASSERT_TRUE(r.finished) << in.name;
    EXPECT_GT(in.optimum, 0) << in.name;
    EXPECT_EQ(r.optimum, in.optimum) << in.name << " (" << r.nodes << " nodes)";
    // The oracle's own plan passes its own check.
    std::vector<std::int32_t> values;
    std::vector<std::pair<int, int>> transfers;
    for (int o = 0; o < in.operation_count(); ++o)
      for (std::size_t k = 0; k < in.ops[o].size(); ++k) {
        values.push_back(r.values[o][k]);
        const int p = in.ops[o][k].producer;
        if (p >= 0 && r.choice[p] >= 0) transfers.emplace_back(in.variable(p, r.choice[p]), in.variable(o, static_cast<int>(k)));
      }
    std::string why;
    EXPECT_TRUE(check(in, values, transfers, r.optimum, &why)) << in.name << ": " << why;
    with_team += in.certificates_team > 0;
    collision += in.certificates_collision > 0;
  }
  EXPECT_GE(small().size(), 20u);
  EXPECT_GE(with_team, 8);
  EXPECT_GE(collision, 20);
}

// The packed tables say what the generating predicate says (a packing bug
// would make the planners and the oracle disagree; this names it directly).
TEST(HardInstances, PackedTablesMatchThePredicate) {
  for (const auto& in : small()) {
    const auto csp = in.csp();
    ASSERT_EQ(csp.variable_count(), in.variable_count());
    for (int o = 0; o < in.operation_count(); ++o)
      for (std::size_t a = 0; a < in.ops[o].size(); ++a)
        for (std::size_t b = 0; b < in.ops[o].size(); ++b) {
          if (a == b) continue;
          const int va = in.variable(o, static_cast<int>(a)), vb = in.variable(o, static_cast<int>(b));
          for (std::uint32_t i = 0; i < in.ops[o][a].key.size(); ++i)
            for (std::uint32_t j = 0; j < in.ops[o][b].key.size(); ++j)
              ASSERT_EQ(csp.compatible(va, i, vb, j), in.compatible(o, static_cast<int>(a), i, static_cast<int>(b), j))
                  << in.name << " operation " << o;
        }
  }
}

TEST(HardInstances, EveryAlgorithmAgreesWithTheOracle) {
  int naive_finished = 0, anytime_optimal = 0;
  for (const auto& in : small()) {
    const auto csp = in.csp();
    const int optimum = in.optimum;
    planner::PlanOptions opt;
    opt.seed = 3;
    opt.time_limit = 2;
    opt.local.max_steps = 2000;
    opt.local.restarts = 1;
    const auto exact = planner::plan_exact(csp, opt);
    const auto naive = planner::plan_naive(csp, opt);
    planner::PlanOptions quick = opt;  // Alg. 1 runs to its limit once its sets are tried
    quick.time_limit = 0.1;
    const auto any = planner::plan_anytime(csp, quick);
    const auto port = planner::plan_portfolio(csp, opt);
    const auto all = planner::plan_all_regrasps(csp, opt);
    ASSERT_EQ(exact.status, planner::PlanStatus::Optimal) << in.name << ": " << exact.reason;
    EXPECT_EQ(exact.plan.regrasps, optimum) << in.name;
    ASSERT_EQ(port.status, planner::PlanStatus::Optimal) << in.name << ": " << port.reason;
    EXPECT_EQ(port.plan.regrasps, optimum) << in.name;
    if (naive.status == planner::PlanStatus::Optimal) {
      ++naive_finished;
      EXPECT_EQ(naive.plan.regrasps, optimum) << in.name;
    } else {
      EXPECT_EQ(naive.termination, "time limit") << in.name;
    }
    ASSERT_GE(any.time_to_first, 0) << in.name;
    EXPECT_GE(any.plan.regrasps, optimum) << in.name;
    anytime_optimal += any.plan.regrasps == optimum;
    EXPECT_EQ(all.plan.regrasps, in.transfer_count()) << in.name;
    for (const auto* r : {&exact, &naive, &any, &port, &all}) {
      if (r->time_to_first < 0) continue;
      std::string why;
      EXPECT_TRUE(check(in, r->plan.values, pairs(r->plan), r->plan.regrasps, &why)) << in.name << ": " << why;
      EXPECT_TRUE(planner::check_plan(csp, r->plan, &why)) << in.name << ": " << why;
    }
  }
  std::printf("hard small instances: %zu, naive finished %d, anytime reached the optimum on %d\n", small().size(),
              naive_finished, anytime_optimal);
  EXPECT_GE(naive_finished, static_cast<int>(small().size()) / 2);
}

TEST(HardInstances, TheCheckRefusesBrokenPlans) {
  const auto& in = small().front();
  std::vector<std::int32_t> values;
  std::vector<std::pair<int, int>> transfers;
  for (int o = 0; o < in.operation_count(); ++o)
    for (std::size_t k = 0; k < in.ops[o].size(); ++k) {
      values.push_back(in.planted_value[o][k]);
      const int s = in.planted_source[o][k];
      if (s >= 0) transfers.emplace_back(in.variable(in.ops[o][k].producer, s), in.variable(o, static_cast<int>(k)));
    }
  std::string why;
  ASSERT_TRUE(check(in, values, transfers, in.optimum, &why)) << why;
  EXPECT_FALSE(check(in, values, transfers, in.optimum + 1, &why));
  ASSERT_FALSE(transfers.empty());
  auto fewer = transfers;
  fewer.pop_back();
  EXPECT_TRUE(check(in, values, fewer, in.optimum + 1, &why)) << why;  // dropping a transfer is a regrasp
  // Every transfer imposed is infeasible: the all-kept plan the planted one
  // extends with its other transfers' sources fails somewhere.
  int broken = 0;
  for (std::size_t v = 0; v < values.size(); ++v) {
    auto w = values;
    for (int d = 1; d < 4; ++d) {
      const auto [o, k] = [&] {
        int vv = static_cast<int>(v);
        for (int q = 0; q < in.operation_count(); ++q) {
          if (vv < static_cast<int>(in.ops[q].size())) return std::pair<int, int>{q, vv};
          vv -= static_cast<int>(in.ops[q].size());
        }
        return std::pair<int, int>{-1, -1};
      }();
      w[v] = (values[v] + d) % static_cast<int>(in.ops[o][k].key.size());
      broken += !check(in, w, transfers, in.optimum);
    }
  }
  EXPECT_GT(broken, 0);
}

// The larger instances the benchmark runs: the planted plan holds (the
// generator checks it) and the exact search proves the known optimum.
TEST(HardInstances, ExactProvesTheKnownOptimumOnTheBenchInstances) {
  for (const auto& in : bench_instances()) {
    const auto csp = in.csp();
    planner::PlanOptions opt;
    opt.time_limit = 5;
    const auto r = planner::plan_exact(csp, opt);
    ASSERT_EQ(r.status, planner::PlanStatus::Optimal) << in.name << ": " << r.reason;
    EXPECT_EQ(r.plan.regrasps, in.optimum) << in.name;
    std::string why;
    EXPECT_TRUE(check(in, r.plan.values, pairs(r.plan), r.plan.regrasps, &why)) << in.name << ": " << why;
    std::printf("%-36s vars %3d transfers %2d optimum %d exact %.4f s\n", in.name.c_str(), in.variable_count(),
                in.transfer_count(), in.optimum, r.total);
  }
}

}  // namespace
