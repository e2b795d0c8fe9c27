// teamgrasp-bench ik | collision | precompute: each building block
// against the library a user would otherwise pick, same inputs, one process.
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fcl/config.h>
#include <random>
#include <regex>

#include "bench.hpp"
#include "formats/cache.hpp"
#include "formats/problem.hpp"
#include "oracles.hpp"
#include "planner/csp.hpp"
#include "planner/solver.hpp"
#include "precompute/collision.hpp"
#include "precompute/ik.hpp"
#include "precompute/numeric_ik.hpp"
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include "precompute/kinematics.hpp"
#include "precompute/pairs.hpp"
#include "precompute/pipeline.hpp"
#include "precompute/regrasp.hpp"

namespace teamgrasp::bench {

using Clock = std::chrono::steady_clock;
using formats::Pose;

namespace {

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

const formats::Problem& chair() {
  static const formats::Problem pb = formats::load_problem(TEAMGRASP_SOURCE_DIR "/examples/chair/problem.json");
  return pb;
}

}  // namespace

namespace {

// The real-style youBot of tests/data/realstyle (tilted joint axes, meshes,
// package:// URIs), loaded as tests/precompute/test_kinematics.cpp loads it.
formats::RobotModel realstyle_robot() {
  formats::RobotSpec s;
  s.problem_file = "bench";
  s.urdf_path = TEAMGRASP_SOURCE_DIR "/tests/data/realstyle/youbot_description/urdf/youbot.urdf";
  s.base_link = "base_footprint";
  s.arm_root = "arm_link_0";
  s.arm_tip = "gripper_palm_link";
  s.tool_frame = formats::pose_from_xyzrpy({0.01, -0.02, 0.08, 0.1, 0.2, 0.3});
  s.package_path = {TEAMGRASP_SOURCE_DIR "/tests/data/realstyle"};
  return formats::load_robot(s);
}

double median_of(std::vector<double> v) { return summarize(std::move(v)).median; }
double mean_of(const std::vector<double>& v) { return summarize(v).mean; }

// One side's results over the repetitions: per repetition the success rate
// and the mean and median time per solve (over the poses).
struct IkSide {
  IkSide(std::string n, std::string c) : name(std::move(n)), config(std::move(c)) {}
  std::string name, config;
  std::vector<double> rate, mean_us, median_us, seeds;
  void add(const std::vector<double>& us, std::size_t ok, double mean_seeds = 0) {
    rate.push_back(static_cast<double>(ok) / us.size());
    mean_us.push_back(mean_of(us));
    median_us.push_back(median_of(us));
    seeds.push_back(mean_seeds);
  }
  nlohmann::json json() const {
    nlohmann::json j{{"configuration", config},
                     {"success_rate", to_json(summarize(rate))},
                     {"mean_us_per_solve", to_json(summarize(mean_us))},
                     {"median_us_per_solve", to_json(summarize(median_us))}};
    if (summarize(seeds).max > 0) j["mean_lma_solves_per_pose"] = to_json(summarize(seeds));
    return j;
  }
  void print() const {
    const Summary r = summarize(rate);
    std::printf("  %-44s %7.3f %% (%.3f..%.3f)  mean %s  median %s", name.c_str(), 100 * r.median, 100 * r.min,
                100 * r.max, show(summarize(mean_us), "us").c_str(), show(summarize(median_us), "us").c_str());
    if (summarize(seeds).max > 0) std::printf("  LMA solves/pose %.2f", summarize(seeds).median);
    std::printf("\n");
  }
};

}  // namespace

// TRAC-IK's protocol exactly (the table of record): N targets from KDL's FK of
// uniform random joint values within the limits; both sides seeded at the
// middle of the limits and restarted at random within them until success or
// the same hard 5 ms budget per pose; success = within 1e-5 m and 1e-5 rad by
// KDL's FK and every joint within its limits; mean time over the successes.
struct ProtocolSide {
  std::size_t ok = 0;
  double us_success = 0;  // summed over successes
  void add(bool success, double us) {
    ok += success;
    if (success) us_success += us;
  }
  nlohmann::json json(int n) const {
    return {{"success_within_budget", static_cast<double>(ok) / n},
            {"mean_us_success", ok ? us_success / static_cast<double>(ok) : 0.0}};
  }
};

nlohmann::json run_ik_protocol(const std::vector<std::pair<std::string, formats::RobotModel>>& models, int N,
                               std::uint64_t seed) {
  const double budget = 5e-3, tol = 1e-5;
  nlohmann::json out;
  std::printf("IK, TRAC-IK's protocol (the table of record): %d targets per model from KDL FK of uniform random joints "
              "within the limits; seed at the middle of the limits, random restarts within them, a hard %g ms budget "
              "per pose on both sides; success = KDL FK within %g m and %g rad and every joint within its limits\n",
              N, 1e3 * budget, tol, tol);
  std::printf("  KDL: ChainIkSolverPos_NR_JL (ChainIkSolverVel_pinv, 100 iterations, eps 1e-5), restarted until "
              "success or the budget; ours: precompute::NumericIk (damped least squares and an SQP racing, "
              "taking turns start by start, analytic Jacobian, 60 iterations a start), or the analytic solver where the "
              "chain is of its class\n");
  std::printf("  %-12s %5s  %-24s %-24s %s\n", "model", "dof", "ours: success, mean us", "KDL NR_JL: success, mean us",
              "KDL / ours (mean us)");
  for (const auto& [name, robot] : models) {
    const int n = robot.dof();
    const KDL::Chain chain = oracles::kdl_chain_with_tool(robot);
    KDL::JntArray qmin(n), qmax(n), qmid(n), q0(n), qk(n);
    for (int k = 0; k < n; ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      qmin(k) = j.lower, qmax(k) = j.upper, qmid(k) = 0.5 * (j.lower + j.upper);
    }
    KDL::ChainFkSolverPos_recursive kfk_solver(chain);
    KDL::ChainIkSolverVel_pinv vel(chain);
    KDL::ChainIkSolverPos_NR_JL nrjl(chain, qmin, qmax, kfk_solver, vel, 100, tol);
    oracles::KdlFk kfk(chain);
    const precompute::WholeBodyIk whole(robot);
    const precompute::NumericIk numeric(robot);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    auto valid = [&](const Pose& target, const double* q) {
      const Pose got = kfk(q);
      const double pe = (got.translation() - target.translation()).norm();
      const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
      return pe <= tol && re <= tol && robot.within_limits(q, 0);
    };
    ProtocolSide ours, ours_dls, ours_sqp, kdl;
    std::vector<double> q(n);
    auto run_ours = [&](const Pose& target, int i, precompute::IkMethod method, ProtocolSide& side) {
      const auto t0 = Clock::now();
      bool good = false;
      if (whole.analytic()) {
        std::vector<precompute::ArmConfig> sols;
        whole.solve_arm(target, sols, static_cast<std::uint64_t>(i), false);
        for (const auto& s : sols) good = good || valid(target, s.data());
      } else {
        for (int k = 0; k < n; ++k) q[k] = qmid(k);
        precompute::NumericIkOptions no;
        no.method = method;
        no.position_tolerance = no.rotation_tolerance = 0.5 * tol;
        no.restarts = 1 << 20;
        no.budget_s = budget;
        std::mt19937_64 stream(seed * 7919u + static_cast<std::uint64_t>(i));
        numeric.solve(target, q.data(), stream, no);
        good = valid(target, q.data());
      }
      const double us = 1e6 * secs(t0);
      side.add(good && us <= 1e6 * budget, us);
    };
    for (int i = 0; i < N; ++i) {
      for (int k = 0; k < n; ++k) q[k] = qmin(k) + (qmax(k) - qmin(k)) * U(rng);
      const Pose target = kfk(q.data());
      run_ours(target, i, precompute::IkMethod::Race, ours);
      if (!whole.analytic()) {  // each side of the race alone (extras)
        run_ours(target, i, precompute::IkMethod::Dls, ours_dls);
        run_ours(target, i, precompute::IkMethod::Sqp, ours_sqp);
      }
      // KDL NR_JL with restarts.
      {
        const auto t0 = Clock::now();
        const KDL::Frame F = oracles::to_kdl(target);
        std::mt19937_64 stream(seed * 104729u + static_cast<std::uint64_t>(i));
        bool good = false;
        for (int start = 0; !good && secs(t0) < budget; ++start) {
          for (int k = 0; k < n; ++k) q0(k) = start == 0 ? qmid(k) : qmin(k) + (qmax(k) - qmin(k)) * U(stream);
          nrjl.CartToJnt(q0, F, qk);
          for (int k = 0; k < n; ++k) q[k] = qk(k);
          good = valid(target, q.data());
        }
        const double us = 1e6 * secs(t0);
        kdl.add(good && us <= 1e6 * budget, us);
      }
    }
    const auto jo = ours.json(N), jk = kdl.json(N);
    std::printf("  %-12s %5d  %7.2f %%, %8.1f us     %7.2f %%, %8.1f us     %.2f\n", name.c_str(), n,
                100 * jo["success_within_budget"].get<double>(), jo["mean_us_success"].get<double>(),
                100 * jk["success_within_budget"].get<double>(), jk["mean_us_success"].get<double>(),
                jk["mean_us_success"].get<double>() / std::max(1e-9, jo["mean_us_success"].get<double>()));
    out[name] = {{"dof", n}, {"ours", jo}, {"kdl_nr_jl", jk}};
    if (!whole.analytic()) {
      const auto jd = ours_dls.json(N), js = ours_sqp.json(N);
      std::printf("  %-12s %5s  damped least squares alone: %7.2f %%, %8.1f us; SQP alone: %7.2f %%, %8.1f us\n", "", "",
                  100 * jd["success_within_budget"].get<double>(), jd["mean_us_success"].get<double>(),
                  100 * js["success_within_budget"].get<double>(), js["mean_us_success"].get<double>());
      out[name]["ours_dls_only"] = jd;
      out[name]["ours_sqp_only"] = js;
    }
  }
  return out;
}

int run_ik(const BlockArgs& a) {
  const int N = 10000;
  const double trac_budget = 5e-3;  // TRAC-IK's default time budget per pose
  struct Model {
    std::string name, source;
    formats::RobotModel robot;
  };
  std::vector<Model> models;
  models.push_back({"youbot", "examples/robots/youbot/youbot.urdf, as examples/chair/problem.json loads it (tool 0 0 0.08)",
                    chair().robot});
  models.push_back({"realstyle",
                    "tests/data/realstyle/youbot_description/urdf/youbot.urdf, as test_kinematics loads it "
                    "(tool 0.01 -0.02 0.08 rpy 0.1 0.2 0.3)",
                    realstyle_robot()});
  std::printf("IK, TRAC-IK's evaluation protocol: %d targets per model = KDL FK of uniform random joint values within "
              "the limits; success = KDL FK (ChainFkSolverPos_recursive) within 1e-4 m and 1e-3 rad of the target and "
              "every joint within its limits; each pose timed alone; %d repetitions, medians (min..max) over the "
              "repetitions of each repetition's rate, mean and median over the poses\n",
              N, a.repetitions);
  std::printf("  KDL side: %s\n", oracles::KdlRestartIk::describe().c_str());
  nlohmann::json out{{"bench", "ik"}, {"context", context()}, {"seed", a.seed}, {"poses", N},
                     {"protocol", "TRAC-IK: targets from FK of uniform random joints within limits; success = within "
                                  "1e-4 m / 1e-3 rad by KDL FK and within limits; per-pose time budget"},
                     {"kdl_configuration", oracles::KdlRestartIk::describe()}};
  for (auto& m : models) {
    if (a.protocol_only) break;
    const auto& robot = m.robot;
    const precompute::WholeBodyIk ik(robot);
    oracles::KdlRestartIk kdl(robot);
    oracles::KdlFk kfk(oracles::kdl_chain_with_tool(robot));
    std::mt19937_64 rng(a.seed);
    std::vector<Pose> poses;
    for (int i = 0; i < N; ++i) {
      precompute::ArmConfig q{};
      for (int k = 0; k < robot.dof(); ++k) {
        const auto& j = robot.joints[robot.arm_joints[k]];
        q[k] = std::uniform_real_distribution<>(j.lower, j.upper)(rng);
      }
      poses.push_back(kfk(q.data()));
    }
    const auto& o = ik.options();
    char ours_cfg[400];
    std::snprintf(ours_cfg, sizeof ours_cfg,
                  "WholeBodyIk::solve_arm: %s, every solution polished by Ceres (joint limits as bounds, %d "
                  "iterations, DENSE_QR), tolerances %g m / %g rad, no time budget",
                  ik.analytic() ? "every analytic branch (up to 4)"
                                : (std::to_string(o.sampled_seeds) + " seeds uniform within the limits").c_str(),
                  o.max_iterations, o.position_tolerance, o.rotation_tolerance);
    IkSide ours{"ours", ours_cfg}, ours5{"ours, success within 5 ms", std::string(ours_cfg) + "; counted only when done within 5 ms"};
    IkSide same{"KDL LMA restarts within ours' median time", "restarts until valid or ours' median time per solve of "
                                                              "the same repetition has passed (at least one solve)"};
    IkSide trac{"KDL LMA restarts within 5 ms (TRAC-IK)", "restarts until valid or 5 ms have passed"};
    IkSide eight{"KDL LMA up to 8 seeds", "up to 8 solves (zero, then 7 random), no time budget"};
    IkSide one{"KDL LMA 1 seed (zero)", "one solve from the zero configuration"};
    std::vector<double> budgets;
    std::size_t ours_solutions = 0, ours_invalid = 0;
    for (int rep = 0; rep < a.repetitions; ++rep) {
      std::vector<double> us(N), us_k(N);
      std::size_t ok = 0, ok5 = 0;
      std::vector<precompute::ArmConfig> sols;
      ours_solutions = ours_invalid = 0;
      for (int i = 0; i < N; ++i) {
        sols.clear();
        const auto t0 = Clock::now();
        ik.solve_arm(poses[i], sols, static_cast<std::uint64_t>(i));
        us[i] = 1e6 * secs(t0);
        bool good = false;
        for (const auto& s : sols) {
          const bool v = kdl.valid(poses[i], s.data());
          good = good || v;
          ours_invalid += !v;
        }
        ours_solutions += sols.size();
        ok += good;
        ok5 += good && us[i] <= 1e6 * trac_budget;
      }
      ours.add(us, ok);
      ours5.add(us, ok5);
      const double budget = 1e-6 * median_of(us);
      budgets.push_back(1e6 * budget);
      auto run_kdl = [&](IkSide& side, int max_seeds, double budget_s) {
        std::size_t good = 0, seeds = 0;
        for (int i = 0; i < N; ++i) {
          const auto t0 = Clock::now();
          const auto r = kdl.solve(poses[i], max_seeds, budget_s, a.seed * 1000003u + static_cast<std::uint64_t>(i));
          us_k[i] = 1e6 * secs(t0);
          good += r.success;
          seeds += r.seeds;
        }
        side.add(us_k, good, static_cast<double>(seeds) / N);
      };
      run_kdl(same, 0, budget);
      run_kdl(trac, 0, trac_budget);
      run_kdl(eight, 8, 0);
      run_kdl(one, 1, 0);
    }
    std::printf("model %s: %s; %d joints; %s\n", m.name.c_str(), m.source.c_str(), robot.dof(),
                ik.analytic() ? "analytic class" : "not of the analytic class (sampled seeds)");
    std::printf("  ours: %s\n", ours_cfg);
    std::printf("  %-44s %-27s  %-36s  %s\n", "", "success % (min..max)", "time per solve", "");
    for (const IkSide* s : {&ours, &ours5, &same, &trac, &eight, &one}) s->print();
    const double so = summarize(ours.mean_us).median;
    std::printf("  budget = ours' median time per solve: %s; ours returned %zu solutions, %zu of them not valid by KDL FK\n",
                show(summarize(budgets), "us").c_str(), ours_solutions, ours_invalid);
    std::printf("  ratios of mean time per solve, KDL / ours (medians): same budget %.2f, 5 ms %.2f, 8 seeds %.2f, 1 seed %.2f\n",
                summarize(same.mean_us).median / so, summarize(trac.mean_us).median / so,
                summarize(eight.mean_us).median / so, summarize(one.mean_us).median / so);
    out["models"][m.name] = {{"source", m.source},
                             {"dof", robot.dof()},
                             {"analytic", ik.analytic()},
                             {"budget_us_same", to_json(summarize(budgets))},
                             {"ours_solutions", ours_solutions},
                             {"ours_solutions_invalid_by_kdl_fk", ours_invalid},
                             {"ours", ours.json()},
                             {"ours_within_5ms", ours5.json()},
                             {"kdl_lma_same_budget", same.json()},
                             {"kdl_lma_5ms", trac.json()},
                             {"kdl_lma_8_seeds", eight.json()},
                             {"kdl_lma_1_seed", one.json()},
                             {"ratio_mean_time_kdl_same_budget_over_ours", summarize(same.mean_us).median / so},
                             {"ratio_mean_time_kdl_8_seeds_over_ours", summarize(eight.mean_us).median / so}};
  }
  {
    auto load = [](const std::string& file, const std::string& root) {
      formats::RobotSpec s;
      s.problem_file = "bench";
      s.urdf_path = TEAMGRASP_SOURCE_DIR "/examples/robots/panda_mobile/" + file;
      s.base_link = "base_footprint";
      s.arm_root = root;
      s.arm_tip = "panda_hand";
      s.tool_frame = formats::pose_from_xyzrpy({0, 0, 0.0934, 0, 0, 0});
      return formats::load_robot(s);
    };
    std::vector<std::pair<std::string, formats::RobotModel>> pm;
    pm.emplace_back("youbot", chair().robot);
    pm.emplace_back("realstyle", realstyle_robot());
    pm.emplace_back("panda", load("panda_mobile.urdf", "panda_link0"));
    pm.emplace_back("torso_panda", load("panda_torso.urdf", "base_link"));
    out["protocol_of_record"] = run_ik_protocol(pm, N, a.seed);
  }
  write_json(a.out + "/ik.json", out);
  return 0;
}

namespace {

// Verdicts of two sides on the same items: how often each says "colliding",
// and the disagreements in each direction.
struct Agreement {
  std::size_t items = 0, ours = 0, theirs = 0;
  std::size_t unsafe = 0;        ///< ours free, the reference colliding
  std::size_t conservative = 0;  ///< ours colliding, the reference free
  void add(bool o, bool t) {
    ++items;
    ours += o;
    theirs += t;
    unsafe += !o && t;
    conservative += o && !t;
  }
  nlohmann::json json() const {
    return {{"items", items}, {"ours_colliding", ours}, {"fcl_colliding", theirs},
            {"unsafe_ours_free_fcl_colliding", unsafe}, {"conservative_ours_colliding_fcl_free", conservative}};
  }
  std::string text() const {
    char b[200];
    std::snprintf(b, sizeof b, "colliding ours %zu, FCL %zu; ours free & FCL colliding %zu, ours colliding & FCL free %zu",
                  ours, theirs, unsafe, conservative);
    return b;
  }
};

}  // namespace

int run_collision(const BlockArgs& a) {
  const auto& pb = chair();
  const std::string cache = ensure_chair_cache(a.out, "", "default");
  const auto r = formats::CacheReader::open(cache);
  using S = formats::cache::Section;
  const auto vars = r.array<formats::cache::VariableRecord>(S::Variables);
  const auto base = r.array<double>(S::ValueBase);
  const auto joints = r.array<double>(S::ValueJoints);
  const auto opening = r.array<double>(S::ValueOpening);
  const std::size_t N = opening.size();
  const int va = 6, vb = 7;  // right_side_to_A2: A2 and right_side
  auto values_of = [&](int v) {
    precompute::VariableValues out;
    for (std::uint64_t i = vars[v].first_value; i < vars[v].first_value + vars[v].value_count; ++i) {
      out.part.push_back(0);
      out.grasp.push_back(0);
      out.x.push_back(base[i]);
      out.y.push_back(base[N + i]);
      out.yaw.push_back(base[2 * N + i]);
      for (int k = 0; k < 5; ++k) out.joints.push_back(joints[5 * i + k]);
      out.opening.push_back(opening[i]);
      out.quality.push_back(0);
    }
    return out;
  };
  const auto A = values_of(va), B = values_of(vb);
  const auto shapes = precompute::make_robot_shapes(pb.robot);
  const auto ga = precompute::make_value_geometry(pb.robot, shapes, A, 0), gb = precompute::make_value_geometry(pb.robot, shapes, B, 0);
  // FCL: every value's objects made once, outside the timed loops (as ours
  // are made once by make_value_geometry), one dynamic AABB tree per value;
  // geometry shared by every value.
  using oracles::FclShapes;
  const FclShapes kinds[2] = {FclShapes::OurBoxes, FclShapes::TrueShapes};
  std::vector<oracles::FclRobot> fa[2], fb[2];
  for (int k = 0; k < 2; ++k) {
    const auto geo = oracles::fcl_robot_geometry(pb.robot, shapes, kinds[k]);
    for (std::size_t i = 0; i < A.size(); ++i)
      fa[k].push_back(oracles::fcl_robot(geo, precompute::link_poses(pb.robot, A.x[i], A.y[i], A.yaw[i], &A.joints[5 * i], A.opening[i])));
    for (std::size_t i = 0; i < B.size(); ++i)
      fb[k].push_back(oracles::fcl_robot(geo, precompute::link_poses(pb.robot, B.x[i], B.y[i], B.yaw[i], &B.joints[5 * i], B.opening[i])));
  }
  std::mt19937_64 rng(a.seed);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (int k = 0; k < 100000; ++k) pairs.emplace_back(rng() % A.size(), rng() % B.size());
  std::vector<double> ours_rate, fcl_rate[2];
  Agreement pair_agree[2];
  for (int rep = 0; rep < a.repetitions; ++rep) {
    auto t0 = Clock::now();
    std::vector<char> mine(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) mine[k] = precompute::values_collide(ga, pairs[k].first, gb, pairs[k].second);
    ours_rate.push_back(pairs.size() / secs(t0));
    for (int s = 0; s < 2; ++s) {
      t0 = Clock::now();
      std::vector<char> theirs(pairs.size());
      for (std::size_t k = 0; k < pairs.size(); ++k) theirs[k] = fa[s][pairs[k].first].collides(fb[s][pairs[k].second]);
      fcl_rate[s].push_back(pairs.size() / secs(t0));
      pair_agree[s] = {};
      for (std::size_t k = 0; k < pairs.size(); ++k) pair_agree[s].add(mine[k], theirs[k]);
    }
  }
  // Unary filters on random configurations around the operations.
  std::vector<std::unique_ptr<precompute::PartsScene>> scenes;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) scenes.push_back(std::make_unique<precompute::PartsScene>(pb, o));
  const double env_res = 0.02, pad = 1e-3;
  const Eigen::Vector2d lo(-3, -3), hi(6, 3);
  const precompute::EnvironmentMap env(pb, env_res, lo, hi);
  oracles::FclUnary fu0(pb, shapes, FclShapes::OurBoxes, pad, env_res, lo, hi);
  oracles::FclUnary fu1(pb, shapes, FclShapes::TrueShapes, pad, env_res, lo, hi);
  oracles::FclUnary* fu[2] = {&fu0, &fu1};
  struct Config {
    int op, grasped;
    double x, y, yaw, q[5], opening;
  };
  std::vector<Config> cfgs;
  std::uniform_real_distribution<> U(0, 1);
  for (int i = 0; i < 5000; ++i) {
    Config c;
    c.op = static_cast<int>(rng() % pb.operations.size());
    const auto parts = pb.output_parts(c.op);
    c.grasped = parts[rng() % parts.size()].part;
    const auto ctr = pb.operations[c.op].pose.translation();
    const double rr = 0.25 + 0.6 * U(rng), aa = 2 * M_PI * U(rng);
    c.x = ctr.x() + rr * std::cos(aa);
    c.y = ctr.y() + rr * std::sin(aa);
    c.yaw = 2 * M_PI * U(rng);
    for (int k = 0; k < 5; ++k) {
      const auto& j = pb.robot.joints[pb.robot.arm_joints[k]];
      c.q[k] = j.lower + (j.upper - j.lower) * U(rng);
    }
    c.opening = pb.robot.opening_min + (pb.robot.opening_max - pb.robot.opening_min) * U(rng);
    cfgs.push_back(c);
  }
  std::vector<double> ours_unary, fcl_unary[2];
  std::size_t ours_free = 0, fcl_free[2] = {0, 0};
  for (int rep = 0; rep < a.repetitions; ++rep) {
    auto t0 = Clock::now();
    std::size_t free = 0;
    std::vector<precompute::Obb> placed;
    for (const auto& c : cfgs) {
      shapes.place(precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening), placed);
      free += !shapes.self_collides(placed) && !scenes[c.op]->collides(shapes, placed, c.grasped, pad) &&
              !env.collides(shapes, placed);
    }
    ours_unary.push_back(cfgs.size() / secs(t0));
    ours_free = free;
    for (int s = 0; s < 2; ++s) {
      t0 = Clock::now();
      std::size_t f = 0;
      for (const auto& c : cfgs)
        f += !fu[s]->collides(c.op, c.grasped, precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening)).any();
      fcl_unary[s].push_back(cfgs.size() / secs(t0));
      fcl_free[s] = f;
    }
  }
  // Untimed: every filter on both sides, compared filter by filter.
  Agreement un[2], un_self[2], un_parts[2], un_floor[2];
  {
    std::vector<precompute::Obb> placed;
    for (const auto& c : cfgs) {
      const auto T = precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening);
      shapes.place(T, placed);
      const bool os = shapes.self_collides(placed), op = scenes[c.op]->collides(shapes, placed, c.grasped, pad),
                 of = env.collides(shapes, placed);
      for (int s = 0; s < 2; ++s) {
        const auto v = fu[s]->collides(c.op, c.grasped, T, true);
        un[s].add(os || op || of, v.any());
        un_self[s].add(os, v.self);
        un_parts[s].add(op, v.parts);
        un_floor[s].add(of, v.floor);
      }
    }
  }
  const Summary so = summarize(ours_rate), uo = summarize(ours_unary);
  std::printf("collision, ours against FCL %s: FCL's objects made once outside the timed loops (per value for the pair "
              "tests; moved by setTransform + computeAABB for the unary filters), DynamicAABBTreeCollisionManager as the "
              "broad phase, default CollisionRequest (first contact, libccd GJK for primitives without a special case)\n",
              FCL_VERSION);
  std::printf("robot-robot pair tests: 100000 random pairs of the chair's A2 x right_side values (default cache), every "
              "shape of one robot against every shape of the other, fingers included; %d repetitions\n",
              a.repetitions);
  std::printf("  ours (whole-robot, group and box AABBs, then the 15-axis OBB test; cylinders as enclosing boxes): %s\n",
              show(so, "pairs/s").c_str());
  for (int s = 0; s < 2; ++s) {
    const Summary sf = summarize(fcl_rate[s]);
    std::printf("  FCL on %s: %s; ratio ours / FCL %.1f; %s\n", oracles::to_string(kinds[s]), show(sf, "pairs/s").c_str(),
                so.median / sf.median, pair_agree[s].text().c_str());
  }
  std::printf("unary filters: 5000 random configurations 0.25-0.85 m around the operations; self-collision on our pair "
              "policy (%zu shape pairs), the operation's parts (finger shapes against the grasped part shrunk by %g m "
              "on every side, on both sides), the floor as the %g m voxel layer under z = 0 (shapes on the base exempt, "
              "on both sides); %d repetitions\n",
              shapes.self_pairs.size(), pad, env_res, a.repetitions);
  std::printf("  ours (OBBs; parts in Embree as exact triangles of boxes and circumscribed 24-gon prisms of cylinders; "
              "floor in OctoMap): %s, %zu free\n",
              show(uo, "configs/s").c_str(), ours_free);
  for (int s = 0; s < 2; ++s) {
    const Summary uf = summarize(fcl_unary[s]);
    std::printf("  FCL on %s%s: %s, %zu free; ratio ours / FCL %.1f\n", oracles::to_string(kinds[s]),
                s == 0 ? " (robot: our OBBs; parts: boxes, cylinders as FCL convex 24-gon prisms, as ours)" : "",
                show(uf, "configs/s").c_str(), fcl_free[s], uo.median / uf.median);
    std::printf("    all filters: %s\n    self: %s\n    parts: %s\n    floor: %s\n", un[s].text().c_str(),
                un_self[s].text().c_str(), un_parts[s].text().c_str(), un_floor[s].text().c_str());
  }
  nlohmann::json j{{"bench", "collision"}, {"context", context()}, {"seed", a.seed}, {"cache", cache},
                   {"fcl", {{"version", FCL_VERSION},
                            {"configuration", "objects made once outside the timed loops; DynamicAABBTreeCollisionManager; "
                                              "default CollisionRequest"}}}};
  j["pairs"] = {{"items", pairs.size()}, {"ours_per_s", to_json(so)}};
  j["unary"] = {{"items", cfgs.size()}, {"ours_per_s", to_json(uo)}, {"ours_free", ours_free},
                {"pad_tolerance_m", pad}, {"floor", "voxel layer of " + std::to_string(env_res) + " m under z = 0 on both sides"}};
  for (int s = 0; s < 2; ++s) {
    const std::string key = s == 0 ? "fcl_our_boxes" : "fcl_true_shapes";
    j["pairs"][key] = {{"per_s", to_json(summarize(fcl_rate[s]))}, {"ratio", so.median / summarize(fcl_rate[s]).median},
                       {"agreement", pair_agree[s].json()}};
    j["unary"][key] = {{"per_s", to_json(summarize(fcl_unary[s]))}, {"ratio", uo.median / summarize(fcl_unary[s]).median},
                       {"free", fcl_free[s]}, {"agreement", un[s].json()}, {"self", un_self[s].json()},
                       {"parts", un_parts[s].json()}, {"floor", un_floor[s].json()}};
  }
  write_json(a.out + "/collision.json", j);
  return 0;
}

int run_precompute(const BlockArgs& a) {
  const auto& pb = chair();
  nlohmann::json j{{"bench", "precompute"}, {"context", context()}, {"seed", a.seed}};
  std::map<int, Summary> totals;
  for (int threads : {1, 2}) {
    std::vector<double> total, grasps_s, ik_s, pairs_s;
    for (int rep = 0; rep < a.repetitions; ++rep) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      precompute::PrecomputeOptions opt;
      opt.seed = a.seed;
      opt.threads = threads;
      const auto t0 = Clock::now();
      const auto res = precompute::run_precompute(pb, opt);
      const auto t1 = Clock::now();
      const auto tables = precompute::build_pair_tables(pb, res, 0);
      const double tp = secs(t1);
      precompute::build_regrasp_graphs(pb, res, opt);
      total.push_back(secs(t0));
      std::size_t grasps = 0, bases = 0;
      for (const auto& g : res.grasps) grasps += g.size();
      for (const auto& s : res.stats) bases += s.base_candidates;
      std::uint64_t pairs = 0;
      for (const auto& t : tables) pairs += t.counters.pairs;
      grasps_s.push_back(grasps / res.grasp_seconds);
      ik_s.push_back(bases / res.values_seconds);
      pairs_s.push_back(pairs / tp);
    }
    totals[threads] = summarize(total);
    j["threads"][std::to_string(threads)] = {{"total_s", to_json(totals[threads])},
                                             {"grasps_per_s", to_json(summarize(grasps_s))},
                                             {"ik_attempts_per_s", to_json(summarize(ik_s))},
                                             {"pair_tests_per_s", to_json(summarize(pairs_s))}};
    std::printf("precompute, chair at the default resolution, %d thread(s), %d repetitions\n", threads, a.repetitions);
    std::printf("  total %s; grasps %s; IK attempts (base poses) %s; pair tests %s\n", show(totals[threads]).c_str(),
                show(summarize(grasps_s), "/s").c_str(), show(summarize(ik_s), "/s").c_str(),
                show(summarize(pairs_s), "/s").c_str());
  }
  j["speedup_2_over_1"] = totals[1].median / totals[2].median;
  std::printf("  speed-up 2 threads / 1 thread (median totals): %.2f\n", totals[1].median / totals[2].median);
  write_json(a.out + "/precompute.json", j);
  return 0;
}

}  // namespace teamgrasp::bench
