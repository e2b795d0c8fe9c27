// The team limits: robots busy while they carry, robot types. 1,000 random
// tree CSPs with 1-3 robot types and small teams, solved by every algorithm
// and compared with a brute-force oracle that reads the generating
// instance (keys, types, the compatibility function), never the packed
// tables, and assigns robot identities operation by operation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <functional>
#include <random>

#include "planner/csp.hpp"
#include "planner/minizinc.hpp"
#include "planner/solver.hpp"
#include "testutil.hpp"

using namespace teamgrasp::planner;

namespace {

std::uint64_t hash5(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d, std::uint64_t e) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::uint64_t v : {a, b, c, d, e}) h = (h ^ v) * 1099511628211ULL, h ^= h >> 29;
  return h;
}

// The generating instance: what the oracle reads.
struct Input {
  int producer = -1;
  std::vector<std::uint32_t> key, type;  // per value
};
struct Instance {
  std::vector<std::vector<Input>> ops;
  std::vector<int> team;  // robots per type
  std::uint64_t seed = 0;
  double density = 0.5;
  bool compatible(int o, int a, std::uint32_t i, int b, std::uint32_t j) const {
    if (a > b) return compatible(o, b, j, a, i);
    return static_cast<double>(hash5(seed, o, a * 64 + i, b * 64 + j, 7) % 1000) < 1000 * density;
  }
};

Instance random_instance(std::uint64_t seed, bool chain) {
  std::mt19937_64 rng(seed);
  Instance in;
  in.seed = seed;
  in.density = 0.45 + 0.5 * std::uniform_real_distribution<>(0, 1)(rng);
  const int O = 2 + static_cast<int>(rng() % 5);  // 2-6 operations
  const int NT = 1 + static_cast<int>(rng() % 3);  // 1-3 robot types
  std::vector<int> consumer(O, -1);
  for (int i = 0; i + 1 < O; ++i) consumer[i] = chain ? i + 1 : i + 1 + static_cast<int>(rng() % (O - 1 - i));
  in.ops.resize(O);
  const int G = 4;  // grasp keys per type
  int widest = 0;
  for (int o = 0; o < O; ++o) {
    auto& op = in.ops[o];
    for (int p = 0; p < o; ++p)
      if (consumer[p] == o) op.push_back(Input{p, {}, {}});
    const int parts = std::max<int>(1, 1 + static_cast<int>(rng() % 3) - static_cast<int>(op.size()));
    for (int k = 0; k < parts && op.size() < 3; ++k) op.push_back(Input{-1, {}, {}});
    for (auto& x : op) {
      const int n = 2 + static_cast<int>(rng() % 2);
      std::vector<std::pair<std::uint32_t, std::uint32_t>> v;  // (key, type)
      for (int i = 0; i < n; ++i) {
        const auto t = static_cast<std::uint32_t>(rng() % NT);
        v.emplace_back(t * G + static_cast<std::uint32_t>(rng() % G), t);  // a key implies its type
      }
      std::sort(v.begin(), v.end());
      for (auto& [k, t] : v) {
        x.key.push_back(k);
        x.type.push_back(t);
      }
    }
    widest = std::max<int>(widest, static_cast<int>(op.size()));
  }
  // Teams from the minimum up: at least one robot per type, about as many
  // robots as the widest operation needs, sometimes fewer, sometimes more.
  in.team.assign(NT, 1);
  int total = NT;
  const int want = std::max(1, rng() % 8 == 0 ? widest - 1 : widest + static_cast<int>(rng() % 2));
  while (total < want) {
    ++in.team[rng() % NT];
    ++total;
  }
  return in;
}

Csp to_csp(const Instance& in) {
  Csp::Spec spec;
  spec.team = in.team;
  spec.ops.resize(in.ops.size());
  spec.types.resize(in.ops.size());
  for (std::size_t o = 0; o < in.ops.size(); ++o)
    for (const auto& x : in.ops[o]) {
      spec.ops[o].grasps.push_back(x.key);
      spec.ops[o].producer.push_back(x.producer);
      spec.types[o].push_back(x.type);
    }
  spec.compatible = [&in](int o, int a, std::uint32_t i, int b, std::uint32_t j) { return in.compatible(o, a, i, b, j); };
  return Csp::from_spec(spec);
}

// ---- the oracle ----------------------------------------------------------------
// A transfer choice per input fed by an earlier operation: -1 regrasp, else
// the index of the producer's input whose robot keeps its grasp.
struct Oracle {
  const Instance& in;
  int O;
  explicit Oracle(const Instance& i) : in(i), O(static_cast<int>(i.ops.size())) {}

  // Whether the robots can be given identities: operations in order, carriers
  // keep theirs, every other input tries every free robot of its type.
  // Operations [0, upto) only.
  bool robots_fit(const std::vector<std::vector<int>>& val, const std::vector<std::vector<int>>& choice, int upto = -1) const {
    if (upto < 0) upto = O;
    std::vector<int> first(in.team.size(), 0);
    for (std::size_t t = 1; t < in.team.size(); ++t) first[t] = first[t - 1] + in.team[t - 1];
    const int R = first.back() + in.team.back();
    // robot_of[o][k]; carried[r] = 16 * operation + input it carries into, or -1.
    std::vector<std::vector<int>> robot_of(O);
    std::vector<int> carried(R, -1);
    std::function<bool(int, int)> go = [&](int o, int k) -> bool {
      if (o == upto) return true;
      if (k == 0) robot_of[o].assign(in.ops[o].size(), -1);
      if (k == static_cast<int>(in.ops[o].size())) {
        // The next operation: carriers of this one's output become busy.
        std::vector<int> saved = carried;
        int consumer = -1, slot = -1;
        for (int c = o + 1; c < O; ++c)
          for (std::size_t j = 0; j < in.ops[c].size(); ++j)
            if (in.ops[c][j].producer == o) consumer = c, slot = static_cast<int>(j);
        if (consumer >= 0 && choice[consumer][slot] >= 0) carried[robot_of[o][choice[consumer][slot]]] = consumer * 16 + slot;
        const bool ok = go(o + 1, 0);
        carried = saved;
        return ok;
      }
      const Input& x = in.ops[o][k];
      const int t = static_cast<int>(x.type[val[o][k]]);
      if (x.producer >= 0 && choice[o][k] >= 0) {
        // The carrier arrives.
        int r = -1;
        for (int q = 0; q < R; ++q)
          if (carried[q] == o * 16 + k) r = q;
        if (r < 0 || r < first[t] || r >= first[t] + in.team[t]) return false;
        robot_of[o][k] = r;
        carried[r] = -1;
        const bool ok = go(o, k + 1);
        carried[r] = o;
        return ok;
      }
      // Robots of one type that hold nothing are interchangeable: trying the
      // first free one is as good as trying each.
      for (int r = first[t]; r < first[t] + in.team[t]; ++r) {
        if (carried[r] >= 0) continue;  // busy carrying (or arriving here for another input)
        if (std::find(robot_of[o].begin(), robot_of[o].end(), r) != robot_of[o].end()) continue;
        robot_of[o][k] = r;
        if (go(o, k + 1)) return true;
        robot_of[o][k] = -1;
        break;
      }
      return false;
    };
    return go(0, 0);
  }

  // Whether some assignment of values satisfies collisions, the transfers
  // of `choice` and the robots.
  bool sat(const std::vector<std::vector<int>>& choice) const {
    std::vector<std::vector<int>> val(O);
    for (int o = 0; o < O; ++o) val[o].assign(in.ops[o].size(), -1);
    std::function<bool(int, int)> go = [&](int o, int k) -> bool {
      if (o == O) return robots_fit(val, choice);
      if (k == static_cast<int>(in.ops[o].size())) return robots_fit(val, choice, o + 1) && go(o + 1, 0);
      const Input& x = in.ops[o][k];
      for (int i = 0; i < static_cast<int>(x.key.size()); ++i) {
        bool ok = true;
        for (int j = 0; j < k && ok; ++j) ok = in.compatible(o, j, val[o][j], k, i);
        if (ok && x.producer >= 0 && choice[o][k] >= 0)
          ok = in.ops[x.producer][choice[o][k]].key[val[x.producer][choice[o][k]]] == x.key[i];
        if (!ok) continue;
        val[o][k] = i;
        if (go(o, k + 1)) return true;
      }
      val[o][k] = -1;
      return false;
    };
    return go(0, 0);
  }

  // The fewest regrasps, or -1 when nothing is feasible.
  int optimum() const {
    std::vector<std::vector<int>> choice(O);
    std::vector<std::pair<int, int>> fed;
    for (int o = 0; o < O; ++o) {
      choice[o].assign(in.ops[o].size(), -1);
      for (std::size_t k = 0; k < in.ops[o].size(); ++k)
        if (in.ops[o][k].producer >= 0) fed.emplace_back(o, static_cast<int>(k));
    }
    // Nothing is feasible when even the plan without transfers is not (a
    // transfer only adds constraints).
    if (!sat(choice)) return -1;
    int best = static_cast<int>(fed.size());
    std::function<void(std::size_t, int)> go = [&](std::size_t i, int regrasps) {
      if (regrasps >= best) return;
      if (i == fed.size()) {
        if (sat(choice)) best = regrasps;
        return;
      }
      const auto [o, k] = fed[i];
      const int p = in.ops[o][k].producer;
      for (int s = 0; s < static_cast<int>(in.ops[p].size()); ++s) {
        choice[o][k] = s;
        go(i + 1, regrasps);
      }
      choice[o][k] = -1;
      go(i + 1, regrasps + 1);
    };
    go(0, 0);
    return best;
  }

  // The independent check of a planner's plan (variables in operation-major order).
  bool check(const Plan& plan, std::string& why) const {
    std::vector<std::vector<int>> val(O), choice(O);
    std::vector<std::pair<int, int>> where;
    for (int o = 0; o < O; ++o)
      for (std::size_t k = 0; k < in.ops[o].size(); ++k) where.emplace_back(o, static_cast<int>(k));
    if (plan.values.size() != where.size()) return why = "size", false;
    for (int o = 0; o < O; ++o) {
      val[o].assign(in.ops[o].size(), -1);
      choice[o].assign(in.ops[o].size(), -1);
    }
    for (std::size_t v = 0; v < where.size(); ++v) val[where[v].first][where[v].second] = plan.values[v];
    for (const auto& t : plan.transfers) {
      const auto [so, sk] = where.at(t.source);
      const auto [co, ck] = where.at(t.consumer);
      if (in.ops[co][ck].producer != so) return why = "transfer from the wrong operation", false;
      if (choice[co][ck] >= 0) return why = "two transfers into one input", false;
      choice[co][ck] = sk;
      if (in.ops[so][sk].key[val[so][sk]] != in.ops[co][ck].key[val[co][ck]]) return why = "transfer changes grasp", false;
    }
    int regrasps = 0;
    for (int o = 0; o < O; ++o)
      for (std::size_t k = 0; k < in.ops[o].size(); ++k) {
        regrasps += in.ops[o][k].producer >= 0 && choice[o][k] < 0;
        for (std::size_t j = 0; j < k; ++j)
          if (!in.compatible(o, static_cast<int>(j), val[o][j], static_cast<int>(k), val[o][k])) return why = "collision", false;
      }
    if (regrasps != plan.regrasps) return why = "regrasp count", false;
    if (!robots_fit(val, choice)) return why = "the team cannot carry it out", false;
    return true;
  }
};

TEST(Team, ThousandRandomCspsWithTeamsAgreeWithBruteForce) {
  int feasible = 0, infeasible = 0, team_binds = 0, typed = 0;
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) {
    const bool chain = seed % 4 == 0;
    const Instance in = random_instance(seed * 7 + 3, chain);
    const Csp csp = to_csp(in);
    const Oracle oracle(in);
    const int optimum = oracle.optimum();
    PlanOptions opt;
    opt.seed = seed;
    opt.time_limit = 10;
    opt.local.max_steps = 300;
    opt.local.restarts = 1;
    const auto exact = plan_exact(csp, opt);
    const auto naive = plan_naive(csp, opt);
    const auto any = plan_anytime(csp, opt);
    const auto port = plan_portfolio(csp, opt);
    const auto all = plan_all_regrasps(csp, opt);
    typed += in.team.size() > 1;
    if (optimum < 0) {
      ++infeasible;
      for (const auto* r : {&exact, &naive, &any, &port, &all}) {
        EXPECT_EQ(r->status, PlanStatus::Infeasible) << "seed " << seed;
        EXPECT_GE(r->infeasible_operation, 0) << "seed " << seed;
        EXPECT_FALSE(r->reason.empty());
      }
      continue;
    }
    ++feasible;
    // The same instance without team limits: does the team change the optimum?
    {
      Instance free = in;
      for (auto& c : free.team) c = 16;
      if (Oracle(free).optimum() != optimum) ++team_binds;
    }
    ASSERT_EQ(exact.status, PlanStatus::Optimal) << "seed " << seed << ": " << exact.reason;
    EXPECT_EQ(exact.plan.regrasps, optimum) << "seed " << seed;
    ASSERT_EQ(naive.status, PlanStatus::Optimal) << "seed " << seed;
    EXPECT_EQ(naive.plan.regrasps, optimum) << "seed " << seed;
    ASSERT_EQ(port.status, PlanStatus::Optimal) << "seed " << seed;
    EXPECT_EQ(port.plan.regrasps, optimum) << "seed " << seed;
    EXPECT_GE(any.plan.regrasps, optimum) << "seed " << seed;
    for (const auto* r : {&exact, &naive, &any, &port, &all}) {
      std::string why;
      EXPECT_TRUE(oracle.check(r->plan, why)) << "seed " << seed << ": " << why;
      EXPECT_TRUE(check_plan(csp, r->plan, &why)) << "seed " << seed << ": " << why;
      RobotAssignment ra;
      EXPECT_TRUE(assign_robots(csp, r->plan, ra, &why)) << "seed " << seed << ": " << why;
    }
  }
  std::printf("team CSPs: %d feasible (%d where the team changes the optimum), %d infeasible, %d with several types\n",
              feasible, team_binds, infeasible, typed);
  EXPECT_GT(feasible, 400);
  EXPECT_GT(infeasible, 20);
  EXPECT_GT(team_binds, 30);
  EXPECT_GT(typed, 500);
}

// A tree whose full-transfer plan needs one robot more than the team has:
// two sub-assemblies built apart, then joined. Operation 0 makes A (2
// inputs), operation 1 makes B (3 inputs) while A's robot waits, operation 2
// joins A and B. With 3 robots, keeping A's grasp through operation 1 needs
// 4: the optimum is one regrasp.
static Csp::Spec one_robot_short_tree() {
  Csp::Spec spec;
  spec.team = {3};
  spec.ops.resize(3);
  spec.ops[0].grasps = {{0, 1}, {2, 3}};
  spec.ops[0].producer = {-1, -1};
  spec.ops[1].grasps = {{10, 11}, {12}, {13}};
  spec.ops[1].producer = {-1, -1, -1};
  spec.ops[2].grasps = {{0, 1, 2}, {10, 11, 12}};
  spec.ops[2].producer = {0, 1};
  spec.compatible = [](int, int, std::uint32_t, int, std::uint32_t) { return true; };
  return spec;
}

TEST(Team, TreeOneRobotShortProvesOneRegrasp) {
  Csp::Spec spec = one_robot_short_tree();
  const Csp csp = Csp::from_spec(spec);
  ASSERT_EQ(csp.spanning(1).size(), 1u);
  PlanOptions opt;
  for (const char* alg : {"exact", "naive", "portfolio", "anytime"}) {
    const auto r = plan(csp, alg, opt);
    EXPECT_EQ(r.plan.regrasps, 1) << alg;
    std::string why;
    EXPECT_TRUE(check_plan(csp, r.plan, &why)) << alg << ": " << why;
    if (std::string(alg) != "anytime") {
      EXPECT_EQ(r.status, PlanStatus::Optimal) << alg;
    }
    // The transfer kept is B's (operation 1 -> 2), which needs no carrier.
    ASSERT_EQ(r.plan.transfers.size(), 1u) << alg;
    EXPECT_EQ(csp.variable(r.plan.transfers[0].source).operation, 1) << alg;
  }
  // With 4 robots both transfers fit.
  spec.team = {4};
  const Csp roomy = Csp::from_spec(spec);
  EXPECT_EQ(plan_exact(roomy, opt).plan.regrasps, 0);
  const auto r = plan_exact(roomy, opt);
  RobotAssignment ra;
  ASSERT_TRUE(assign_robots(roomy, r.plan, ra));
  ASSERT_EQ(ra.carries.size(), 2u);
  // A's carrier waits through operation 1 and keeps its robot.
  bool waited = false;
  for (const auto& c : ra.carries)
    if (c.from_operation == 0) {
      EXPECT_EQ(c.through, std::vector<int>{1});
      EXPECT_EQ(ra.robot_of[c.target], c.robot);
      waited = true;
    }
  EXPECT_TRUE(waited);
}

TEST(Team, TeamTooSmallForAnOperationIsInfeasibleNamingIt) {
  Csp::Spec spec;
  spec.team = {2};
  spec.ops.resize(1);
  spec.ops[0].grasps = {{0}, {1}, {2}};
  spec.ops[0].producer = {-1, -1, -1};
  spec.compatible = [](int, int, std::uint32_t, int, std::uint32_t) { return true; };
  const Csp csp = Csp::from_spec(spec);
  for (const char* alg : {"exact", "naive", "portfolio", "anytime", "all-regrasps"}) {
    const auto r = plan(csp, alg, PlanOptions{});
    EXPECT_EQ(r.status, PlanStatus::Infeasible) << alg;
    EXPECT_EQ(r.infeasible_operation, 0) << alg;
    EXPECT_NE(r.reason.find("needs 3 robots"), std::string::npos) << alg << ": " << r.reason;
    EXPECT_NE(r.reason.find("the team has 2"), std::string::npos) << alg << ": " << r.reason;
  }
}

// Three sub-assemblies then one joining them, with 3 strong robots and 1
// weak one that can hold nothing: keeping every grasp needs 4 strong robots
// while the third is built (two carriers and its two inputs), although the
// team has 4 robots. The naive search must rule such transfer sets out fast
// (forward checking counts the inputs that only one type can hold): one that
// thrashes does not prove the optimum within the time limit, and the status
// says so (no node count of today's search is asserted).
TEST(Team, NaiveRulesOutSetsThatBreakATypeLimitFast) {
  Csp::Spec spec;
  spec.team = {3, 1};
  spec.ops.resize(4);
  const int n = 40;
  auto values = [&](std::uint32_t base) {
    std::vector<std::uint32_t> k;
    for (int i = 0; i < n; ++i) k.push_back(base + static_cast<std::uint32_t>(i));
    return k;
  };
  for (int o = 0; o < 3; ++o) {
    spec.ops[o].grasps = {values(100 * o), values(100 * o + 50)};
    spec.ops[o].producer = {-1, -1};
  }
  spec.ops[3].grasps = {values(0), values(100), values(200)};
  spec.ops[3].producer = {0, 1, 2};
  spec.types.resize(4);
  for (int o = 0; o < 4; ++o)
    for (const auto& g : spec.ops[o].grasps) spec.types[o].emplace_back(g.size(), 0u);
  spec.compatible = [](int, int, std::uint32_t, int, std::uint32_t) { return true; };
  const Csp csp = Csp::from_spec(spec);
  PlanOptions opt;
  opt.time_limit = 20;
  for (const char* alg : {"naive", "exact", "portfolio"}) {
    const auto r = plan(csp, alg, opt);
    EXPECT_EQ(r.status, PlanStatus::Optimal) << alg << ": " << r.reason;
    EXPECT_EQ(r.plan.regrasps, 1) << alg;
    std::string why;
    EXPECT_TRUE(check_plan(csp, r.plan, &why)) << alg << ": " << why;
  }
}

TEST(Team, TypesLimitAnOperation) {
  // Two inputs that only type 0 can hold, one robot of type 0: infeasible.
  Csp::Spec spec;
  spec.team = {1, 3};
  spec.ops.resize(1);
  spec.ops[0].grasps = {{0}, {1}, {9}};
  spec.ops[0].producer = {-1, -1, -1};
  spec.types = {{{0}, {0}, {1}}};
  spec.compatible = [](int, int, std::uint32_t, int, std::uint32_t) { return true; };
  const auto r = plan_exact(Csp::from_spec(spec), PlanOptions{});
  EXPECT_EQ(r.status, PlanStatus::Infeasible);
  EXPECT_NE(r.reason.find("type \"type0\""), std::string::npos) << r.reason;
}

// The MiniZinc export (planner/minizinc.hpp) solved by Gecode gives the same
// optimum as plan_exact and the brute-force oracle: on the one-robot-short
// tree (optimum 1, from the team limit alone) and on random CSPs with teams
// and types, the infeasible ones included (MiniZinc proves them
// unsatisfiable). Skipped when minizinc is not installed.
std::string run_minizinc(const Csp& csp, const std::string& dir) {
  write_minizinc(csp, dir);
  const std::string out = dir + "/out.txt";
  const std::string cmd = "minizinc --solver gecode " + dir + "/teamgrasp.mzn " + dir + "/teamgrasp.dzn > " + out + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(Team, MiniZincGecodeOptimumEqualsExact) {
  if (std::system("command -v minizinc > /dev/null 2>&1") != 0) GTEST_SKIP() << "minizinc is not installed";
  const std::string dir = teamgrasp::test::make_temp_dir("team-mzn");
  {
    Csp::Spec spec = one_robot_short_tree();
    const Csp csp = Csp::from_spec(spec);
    const auto text = run_minizinc(csp, dir);
    const auto got = parse_minizinc_output(text);
    EXPECT_TRUE(got.optimal) << text;
    EXPECT_EQ(got.regrasps, 1) << text;
    EXPECT_EQ(plan_exact(csp, PlanOptions{}).plan.regrasps, 1);
    // With a fourth robot A's carrier fits: no regrasp.
    spec.team = {4};
    const auto four = parse_minizinc_output(run_minizinc(Csp::from_spec(spec), dir));
    EXPECT_TRUE(four.optimal);
    EXPECT_EQ(four.regrasps, 0);
  }
  int positive = 0, infeasible = 0, typed = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const Instance in = random_instance(seed * 7 + 3, seed % 4 == 0);
    const Csp csp = to_csp(in);
    const int optimum = Oracle(in).optimum();
    PlanOptions opt;
    opt.seed = seed;
    opt.time_limit = 10;
    const auto exact = plan_exact(csp, opt);
    const auto text = run_minizinc(csp, dir);
    const auto got = parse_minizinc_output(text);
    typed += in.team.size() > 1;
    if (optimum < 0) {
      ++infeasible;
      EXPECT_EQ(exact.status, PlanStatus::Infeasible) << "seed " << seed;
      EXPECT_TRUE(got.unsatisfiable) << "seed " << seed << "\n" << text;
      continue;
    }
    positive += optimum > 0;
    ASSERT_EQ(exact.status, PlanStatus::Optimal) << "seed " << seed;
    EXPECT_EQ(exact.plan.regrasps, optimum) << "seed " << seed;
    EXPECT_TRUE(got.optimal) << "seed " << seed << "\n" << text;
    EXPECT_EQ(got.regrasps, optimum) << "seed " << seed << "\n" << text;
  }
  std::printf("MiniZinc + Gecode on 40 random team CSPs: %d with optimum > 0, %d infeasible, %d with several types\n",
              positive, infeasible, typed);
  EXPECT_GT(positive, 5);
  EXPECT_GT(infeasible, 0);
  EXPECT_GT(typed, 10);
}

}  // namespace
