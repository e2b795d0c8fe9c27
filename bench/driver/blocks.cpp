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

namespace {

constexpr double kProtocolBudget = 5e-3;  // the hard budget per pose, both sides (s)
constexpr double kProtocolTol = 1e-5;     // position (m) and rotation (rad) tolerance

void print_protocol_header(int N) {
  std::printf("IK, TRAC-IK's protocol (the table of record): %d targets per model from KDL FK of uniform random joints "
              "within the limits; seed at the middle of the limits, random restarts within them, a hard %g ms budget "
              "per pose on both sides; success = KDL FK within %g m and %g rad and every joint within its limits\n",
              N, 1e3 * kProtocolBudget, kProtocolTol, kProtocolTol);
  std::printf("  KDL: ChainIkSolverPos_NR_JL (ChainIkSolverVel_pinv, 100 iterations, eps 1e-5), restarted until "
              "success or the budget; ours: precompute::NumericIk (damped least squares and an SQP racing, "
              "taking turns start by start, analytic Jacobian, 60 iterations a start), or the analytic solver where the "
              "chain is of its class\n");
  std::printf("  %-12s %5s  %-24s %-24s %s\n", "model", "dof", "ours: success, mean us", "KDL NR_JL: success, mean us",
              "KDL / ours (mean us)");
}

// The arm's joint limits and their middles, in KDL's arrays.
struct ProtocolLimits {
  KDL::JntArray qmin, qmax, qmid;
  explicit ProtocolLimits(const formats::RobotModel& robot)
      : qmin(robot.dof()), qmax(robot.dof()), qmid(robot.dof()) {
    for (int k = 0; k < robot.dof(); ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      qmin(k) = j.lower, qmax(k) = j.upper, qmid(k) = 0.5 * (j.lower + j.upper);
    }
  }
};

// One model's solvers on both sides of the protocol, made once, and the
// random targets. Not copyable: KDL's solvers keep references to the chain.
class ProtocolSolvers {
 public:
  ProtocolSolvers(const formats::RobotModel& robot, std::uint64_t seed)
      : robot_(robot), n_(robot.dof()), seed_(seed), chain_(oracles::kdl_chain_with_tool(robot)), lim_(robot),
        q0_(n_), qk_(n_), kfk_solver_(chain_), vel_(chain_),
        nrjl_(chain_, lim_.qmin, lim_.qmax, kfk_solver_, vel_, 100, kProtocolTol), kfk_(chain_), whole_(robot),
        numeric_(robot), rng_(seed), q_(n_) {}
  ProtocolSolvers(const ProtocolSolvers&) = delete;
  ProtocolSolvers& operator=(const ProtocolSolvers&) = delete;

  int dof() const { return n_; }
  bool analytic() const { return whole_.analytic(); }

  // KDL FK of uniform random joint values within the limits.
  Pose random_target() {
    for (int k = 0; k < n_; ++k) q_[k] = lim_.qmin(k) + (lim_.qmax(k) - lim_.qmin(k)) * U_(rng_);
    return kfk_(q_.data());
  }

  // Ours on target i: the analytic solver, or NumericIk by `method` from the
  // middle of the limits with restarts within the budget; timed with its check.
  void ours(const Pose& target, int i, precompute::IkMethod method, ProtocolSide& side) {
    const auto t0 = Clock::now();
    bool good = false;
    if (whole_.analytic()) {
      std::vector<precompute::ArmConfig> sols;
      whole_.solve_arm(target, sols, static_cast<std::uint64_t>(i), false);
      for (const auto& s : sols) good = good || valid(target, s.data());
    } else {
      for (int k = 0; k < n_; ++k) q_[k] = lim_.qmid(k);
      precompute::NumericIkOptions no;
      no.method = method;
      no.position_tolerance = no.rotation_tolerance = 0.5 * kProtocolTol;
      no.restarts = 1 << 20;
      no.budget_s = kProtocolBudget;
      std::mt19937_64 stream(seed_ * 7919u + static_cast<std::uint64_t>(i));
      numeric_.solve(target, q_.data(), stream, no);
      good = valid(target, q_.data());
    }
    const double us = 1e6 * secs(t0);
    side.add(good && us <= 1e6 * kProtocolBudget, us);
  }

  // KDL NR_JL on target i, from the middle of the limits, then random restarts
  // within them until valid or the budget has passed.
  void kdl(const Pose& target, int i, ProtocolSide& side) {
    const auto t0 = Clock::now();
    const KDL::Frame F = oracles::to_kdl(target);
    std::mt19937_64 stream(seed_ * 104729u + static_cast<std::uint64_t>(i));
    bool good = false;
    for (int start = 0; !good && secs(t0) < kProtocolBudget; ++start) {
      for (int k = 0; k < n_; ++k)
        q0_(k) = start == 0 ? lim_.qmid(k) : lim_.qmin(k) + (lim_.qmax(k) - lim_.qmin(k)) * U_(stream);
      nrjl_.CartToJnt(q0_, F, qk_);
      for (int k = 0; k < n_; ++k) q_[k] = qk_(k);
      good = valid(target, q_.data());
    }
    const double us = 1e6 * secs(t0);
    side.add(good && us <= 1e6 * kProtocolBudget, us);
  }

 private:
  // Within the tolerances of the target by KDL's FK, every joint within its limits.
  bool valid(const Pose& target, const double* q) {
    const Pose got = kfk_(q);
    const double pe = (got.translation() - target.translation()).norm();
    const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
    return pe <= kProtocolTol && re <= kProtocolTol && robot_.within_limits(q, 0);
  }

  const formats::RobotModel& robot_;
  const int n_;
  const std::uint64_t seed_;
  const KDL::Chain chain_;
  const ProtocolLimits lim_;
  KDL::JntArray q0_, qk_;
  KDL::ChainFkSolverPos_recursive kfk_solver_;
  KDL::ChainIkSolverVel_pinv vel_;
  KDL::ChainIkSolverPos_NR_JL nrjl_;
  oracles::KdlFk kfk_;
  const precompute::WholeBodyIk whole_;
  const precompute::NumericIk numeric_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> U_{0, 1};
  std::vector<double> q_;
};

struct ProtocolSides {
  ProtocolSide ours, ours_dls, ours_sqp, kdl;
};

// N targets, each solved by ours (the race; each side of it alone as extras
// where the chain is not analytic), then by KDL NR_JL with restarts.
ProtocolSides protocol_poses(ProtocolSolvers& solvers, int N) {
  ProtocolSides r;
  for (int i = 0; i < N; ++i) {
    const Pose target = solvers.random_target();
    solvers.ours(target, i, precompute::IkMethod::Race, r.ours);
    if (!solvers.analytic()) {  // each side of the race alone (extras)
      solvers.ours(target, i, precompute::IkMethod::Dls, r.ours_dls);
      solvers.ours(target, i, precompute::IkMethod::Sqp, r.ours_sqp);
    }
    solvers.kdl(target, i, r.kdl);
  }
  return r;
}

// One model's row of the table (and the extras' line), and its JSON.
nlohmann::json protocol_report(const std::string& name, int n, bool analytic, const ProtocolSides& r, int N) {
  const auto jo = r.ours.json(N), jk = r.kdl.json(N);
  std::printf("  %-12s %5d  %7.2f %%, %8.1f us     %7.2f %%, %8.1f us     %.2f\n", name.c_str(), n,
              100 * jo["success_within_budget"].get<double>(), jo["mean_us_success"].get<double>(),
              100 * jk["success_within_budget"].get<double>(), jk["mean_us_success"].get<double>(),
              jk["mean_us_success"].get<double>() / std::max(1e-9, jo["mean_us_success"].get<double>()));
  nlohmann::json out = {{"dof", n}, {"ours", jo}, {"kdl_nr_jl", jk}};
  if (!analytic) {
    const auto jd = r.ours_dls.json(N), js = r.ours_sqp.json(N);
    std::printf("  %-12s %5s  damped least squares alone: %7.2f %%, %8.1f us; SQP alone: %7.2f %%, %8.1f us\n", "", "",
                100 * jd["success_within_budget"].get<double>(), jd["mean_us_success"].get<double>(),
                100 * js["success_within_budget"].get<double>(), js["mean_us_success"].get<double>());
    out["ours_dls_only"] = jd;
    out["ours_sqp_only"] = js;
  }
  return out;
}

}  // namespace

nlohmann::json run_ik_protocol(const std::vector<std::pair<std::string, formats::RobotModel>>& models, int N,
                               std::uint64_t seed) {
  nlohmann::json out;
  print_protocol_header(N);
  for (const auto& [name, robot] : models) {
    ProtocolSolvers solvers(robot, seed);
    const ProtocolSides sides = protocol_poses(solvers, N);
    out[name] = protocol_report(name, solvers.dof(), solvers.analytic(), sides, N);
  }
  return out;
}

namespace {

constexpr double kTracBudget = 5e-3;  // TRAC-IK's default time budget per pose

struct IkModel {
  std::string name, source;
  formats::RobotModel robot;
};

// The models of the LMA extras.
std::vector<IkModel> lma_models() {
  std::vector<IkModel> models;
  models.push_back({"youbot", "examples/robots/youbot/youbot.urdf, as examples/chair/problem.json loads it (tool 0 0 0.08)",
                    chair().robot});
  models.push_back({"realstyle",
                    "tests/data/realstyle/youbot_description/urdf/youbot.urdf, as test_kinematics loads it "
                    "(tool 0.01 -0.02 0.08 rpy 0.1 0.2 0.3)",
                    realstyle_robot()});
  return models;
}

void print_ik_header(int N, int repetitions) {
  std::printf("IK, TRAC-IK's evaluation protocol: %d targets per model = KDL FK of uniform random joint values within "
              "the limits; success = KDL FK (ChainFkSolverPos_recursive) within 1e-4 m and 1e-3 rad of the target and "
              "every joint within its limits; each pose timed alone; %d repetitions, medians (min..max) over the "
              "repetitions of each repetition's rate, mean and median over the poses\n",
              N, repetitions);
  std::printf("  KDL side: %s\n", oracles::KdlRestartIk::describe().c_str());
}

nlohmann::json ik_json(const BlockArgs& a, int N) {
  return {{"bench", "ik"}, {"context", context()}, {"seed", a.seed}, {"poses", N},
          {"protocol", "TRAC-IK: targets from FK of uniform random joints within limits; success = within "
                       "1e-4 m / 1e-3 rad by KDL FK and within limits; per-pose time budget"},
          {"kdl_configuration", oracles::KdlRestartIk::describe()}};
}

// N reachable poses: KDL FK of uniform random joint values within the limits.
std::vector<Pose> reachable_poses(const formats::RobotModel& robot, oracles::KdlFk& kfk, std::uint64_t seed, int N) {
  std::mt19937_64 rng(seed);
  std::vector<Pose> poses;
  for (int i = 0; i < N; ++i) {
    precompute::ArmConfig q{};
    for (int k = 0; k < robot.dof(); ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      q[k] = std::uniform_real_distribution<>(j.lower, j.upper)(rng);
    }
    poses.push_back(kfk(q.data()));
  }
  return poses;
}

std::string ours_configuration(const precompute::WholeBodyIk& ik) {
  const auto& o = ik.options();
  char ours_cfg[480];
  if (ik.analytic())
    std::snprintf(ours_cfg, sizeof ours_cfg,
                  "WholeBodyIk::solve_arm: every analytic branch (up to 4), every solution polished by Ceres (joint "
                  "limits as bounds, %d iterations, DENSE_QR), tolerances %g m / %g rad, no time budget",
                  o.max_iterations, o.position_tolerance, o.rotation_tolerance);
  else
    std::snprintf(ours_cfg, sizeof ours_cfg,
                  "WholeBodyIk::solve_arm: precompute::NumericIk (the SQP and damped least squares racing, analytic "
                  "Jacobian, 60 iterations a start), a first solve from up to %d random starts within the limits, "
                  "then %d single starts for other solutions; tolerances %g m / %g rad, no time budget",
                  o.first_starts, o.sampled_seeds - 1, o.position_tolerance, o.rotation_tolerance);
  return ours_cfg;
}

// Every side of the LMA extras on one model, over the repetitions.
struct LmaSides {
  explicit LmaSides(const std::string& ours_cfg)
      : ours{"ours", ours_cfg}, ours5{"ours, success within 5 ms", ours_cfg + "; counted only when done within 5 ms"} {}
  IkSide ours, ours5;
  IkSide same{"KDL LMA restarts within ours' median time", "restarts until valid or ours' median time per solve of "
                                                           "the same repetition has passed (at least one solve)"};
  IkSide trac{"KDL LMA restarts within 5 ms (TRAC-IK)", "restarts until valid or 5 ms have passed"};
  IkSide eight{"KDL LMA up to 8 seeds", "up to 8 solves (zero, then 7 random), no time budget"};
  IkSide one{"KDL LMA 1 seed (zero)", "one solve from the zero configuration"};
  std::vector<double> budgets;
  std::size_t ours_solutions = 0, ours_invalid = 0;  ///< of the last repetition
};

// Ours on every pose, each solve timed alone (us[i]); its solutions checked by KDL FK, untimed.
void time_ours(const precompute::WholeBodyIk& ik, oracles::KdlRestartIk& kdl, const std::vector<Pose>& poses,
               std::vector<double>& us, LmaSides& s) {
  const int N = static_cast<int>(poses.size());
  std::size_t ok = 0, ok5 = 0;
  std::vector<precompute::ArmConfig> sols;
  s.ours_solutions = s.ours_invalid = 0;
  for (int i = 0; i < N; ++i) {
    sols.clear();
    const auto t0 = Clock::now();
    ik.solve_arm(poses[i], sols, static_cast<std::uint64_t>(i));
    us[i] = 1e6 * secs(t0);
    bool good = false;
    for (const auto& sol : sols) {
      const bool v = kdl.valid(poses[i], sol.data());
      good = good || v;
      s.ours_invalid += !v;
    }
    s.ours_solutions += sols.size();
    ok += good;
    ok5 += good && us[i] <= 1e6 * kTracBudget;
  }
  s.ours.add(us, ok);
  s.ours5.add(us, ok5);
}

// KDL's LMA with restarts on every pose, each timed alone (us_k[i]).
void time_kdl(oracles::KdlRestartIk& kdl, const std::vector<Pose>& poses, std::uint64_t seed, IkSide& side,
              int max_seeds, double budget_s, std::vector<double>& us_k) {
  const int N = static_cast<int>(poses.size());
  std::size_t good = 0, seeds = 0;
  for (int i = 0; i < N; ++i) {
    const auto t0 = Clock::now();
    const auto r = kdl.solve(poses[i], max_seeds, budget_s, seed * 1000003u + static_cast<std::uint64_t>(i));
    us_k[i] = 1e6 * secs(t0);
    good += r.success;
    seeds += r.seeds;
  }
  side.add(us_k, good, static_cast<double>(seeds) / N);
}

// One repetition: ours, then KDL within ours' median time, within 5 ms, up to 8 seeds and 1 seed.
void lma_repetition(const precompute::WholeBodyIk& ik, oracles::KdlRestartIk& kdl, const std::vector<Pose>& poses,
                    std::uint64_t seed, LmaSides& s) {
  const int N = static_cast<int>(poses.size());
  std::vector<double> us(N), us_k(N);
  time_ours(ik, kdl, poses, us, s);
  const double budget = 1e-6 * median_of(us);
  s.budgets.push_back(1e6 * budget);
  time_kdl(kdl, poses, seed, s.same, 0, budget, us_k);
  time_kdl(kdl, poses, seed, s.trac, 0, kTracBudget, us_k);
  time_kdl(kdl, poses, seed, s.eight, 8, 0, us_k);
  time_kdl(kdl, poses, seed, s.one, 1, 0, us_k);
}

void print_lma_model(const IkModel& m, const precompute::WholeBodyIk& ik, const std::string& ours_cfg,
                     const LmaSides& s) {
  std::printf("model %s: %s; %d joints; %s\n", m.name.c_str(), m.source.c_str(), m.robot.dof(),
              ik.analytic() ? "analytic class" : "not of the analytic class (sampled seeds)");
  std::printf("  ours: %s\n", ours_cfg.c_str());
  std::printf("  %-44s %-27s  %-36s  %s\n", "", "success % (min..max)", "time per solve", "");
  for (const IkSide* side : {&s.ours, &s.ours5, &s.same, &s.trac, &s.eight, &s.one}) side->print();
  const double so = summarize(s.ours.mean_us).median;
  std::printf("  budget = ours' median time per solve: %s; ours returned %zu solutions, %zu of them not valid by KDL FK\n",
              show(summarize(s.budgets), "us").c_str(), s.ours_solutions, s.ours_invalid);
  std::printf("  ratios of mean time per solve, KDL / ours (medians): same budget %.2f, 5 ms %.2f, 8 seeds %.2f, 1 seed %.2f\n",
              summarize(s.same.mean_us).median / so, summarize(s.trac.mean_us).median / so,
              summarize(s.eight.mean_us).median / so, summarize(s.one.mean_us).median / so);
}

nlohmann::json lma_model_json(const IkModel& m, const precompute::WholeBodyIk& ik, const LmaSides& s) {
  const double so = summarize(s.ours.mean_us).median;
  return {{"source", m.source},
          {"dof", m.robot.dof()},
          {"analytic", ik.analytic()},
          {"budget_us_same", to_json(summarize(s.budgets))},
          {"ours_solutions", s.ours_solutions},
          {"ours_solutions_invalid_by_kdl_fk", s.ours_invalid},
          {"ours", s.ours.json()},
          {"ours_within_5ms", s.ours5.json()},
          {"kdl_lma_same_budget", s.same.json()},
          {"kdl_lma_5ms", s.trac.json()},
          {"kdl_lma_8_seeds", s.eight.json()},
          {"kdl_lma_1_seed", s.one.json()},
          {"ratio_mean_time_kdl_same_budget_over_ours", summarize(s.same.mean_us).median / so},
          {"ratio_mean_time_kdl_8_seeds_over_ours", summarize(s.eight.mean_us).median / so}};
}

// The LMA extras on one model: ours against KDL's LMA on the same reachable poses.
nlohmann::json lma_model(const IkModel& m, const BlockArgs& a) {
  const auto& robot = m.robot;
  const precompute::WholeBodyIk ik(robot);
  oracles::KdlRestartIk kdl(robot);
  oracles::KdlFk kfk(oracles::kdl_chain_with_tool(robot));
  const std::vector<Pose> poses = reachable_poses(robot, kfk, a.seed, a.ik_poses);
  const std::string ours_cfg = ours_configuration(ik);
  LmaSides s(ours_cfg);
  for (int rep = 0; rep < a.repetitions; ++rep) lma_repetition(ik, kdl, poses, a.seed, s);
  print_lma_model(m, ik, ours_cfg, s);
  return lma_model_json(m, ik, s);
}

formats::RobotModel panda_robot(const std::string& file, const std::string& root) {
  formats::RobotSpec s;
  s.problem_file = "bench";
  s.urdf_path = TEAMGRASP_SOURCE_DIR "/examples/robots/panda_mobile/" + file;
  s.base_link = "base_footprint";
  s.arm_root = root;
  s.arm_tip = "panda_hand";
  s.tool_frame = formats::pose_from_xyzrpy({0, 0, 0.0934, 0, 0, 0});
  return formats::load_robot(s);
}

// The models of the protocol of record: the youBots, 7- and 8-joint chains.
std::vector<std::pair<std::string, formats::RobotModel>> protocol_models() {
  std::vector<std::pair<std::string, formats::RobotModel>> pm;
  pm.emplace_back("youbot", chair().robot);
  pm.emplace_back("realstyle", realstyle_robot());
  pm.emplace_back("panda", panda_robot("panda_mobile.urdf", "panda_link0"));
  pm.emplace_back("torso_panda", panda_robot("panda_torso.urdf", "base_link"));
  return pm;
}

}  // namespace

int run_ik(const BlockArgs& a) {
  const int N = a.ik_poses;
  const std::vector<IkModel> models = lma_models();
  print_ik_header(N, a.repetitions);
  nlohmann::json out = ik_json(a, N);
  for (const auto& m : models) {
    if (a.protocol_only) break;
    out["models"][m.name] = lma_model(m, a);
  }
  out["protocol_of_record"] = run_ik_protocol(protocol_models(), N, a.seed);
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

constexpr int kPairVarA = 6, kPairVarB = 7;  // right_side_to_A2: A2 and right_side
constexpr double kEnvRes = 0.02, kPad = 1e-3;
const oracles::FclShapes kKinds[2] = {oracles::FclShapes::OurBoxes, oracles::FclShapes::TrueShapes};

// The values of cache variables va and vb (base, joints, opening; part, grasp and quality 0).
std::pair<precompute::VariableValues, precompute::VariableValues> cache_values(const formats::CacheReader& r, int va,
                                                                               int vb) {
  using S = formats::cache::Section;
  const auto vars = r.array<formats::cache::VariableRecord>(S::Variables);
  const auto base = r.array<double>(S::ValueBase);
  const auto joints = r.array<double>(S::ValueJoints);
  const auto opening = r.array<double>(S::ValueOpening);
  const std::size_t N = opening.size();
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
  return {values_of(va), values_of(vb)};
}

// FCL's robot at every value, on one geometry shared by every value.
std::vector<oracles::FclRobot> fcl_value_robots(const formats::RobotModel& robot, const oracles::FclRobotGeometry& geo,
                                                const precompute::VariableValues& V) {
  std::vector<oracles::FclRobot> out;
  for (std::size_t i = 0; i < V.size(); ++i)
    out.push_back(oracles::fcl_robot(geo, precompute::link_poses(robot, V.x[i], V.y[i], V.yaw[i], &V.joints[5 * i], V.opening[i])));
  return out;
}

// FCL's robots at the values of A and of B, on each kind of shapes.
struct FclValues {
  std::vector<oracles::FclRobot> a[2], b[2];
};

FclValues fcl_values(const formats::Problem& pb, const precompute::RobotShapes& shapes,
                     const precompute::VariableValues& A, const precompute::VariableValues& B) {
  FclValues f;
  for (int k = 0; k < 2; ++k) {
    const auto geo = oracles::fcl_robot_geometry(pb.robot, shapes, kKinds[k]);
    f.a[k] = fcl_value_robots(pb.robot, geo, A);
    f.b[k] = fcl_value_robots(pb.robot, geo, B);
  }
  return f;
}

using ValuePairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

ValuePairs random_pairs(std::mt19937_64& rng, std::size_t na, std::size_t nb) {
  ValuePairs pairs;
  for (int k = 0; k < 100000; ++k) pairs.emplace_back(rng() % na, rng() % nb);
  return pairs;
}

struct PairTimes {
  std::vector<double> ours_rate, fcl_rate[2];  ///< pairs/s per repetition
  Agreement agree[2];                          ///< of the last repetition
};

// The pair tests, timed: ours, then FCL on each kind of shapes; verdicts compared untimed.
PairTimes time_pairs(const precompute::ValueGeometry& ga, const precompute::ValueGeometry& gb, const FclValues& f,
                     const ValuePairs& pairs, int repetitions) {
  PairTimes p;
  for (int rep = 0; rep < repetitions; ++rep) {
    auto t0 = Clock::now();
    std::vector<char> mine(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) mine[k] = precompute::values_collide(ga, pairs[k].first, gb, pairs[k].second);
    p.ours_rate.push_back(pairs.size() / secs(t0));
    for (int s = 0; s < 2; ++s) {
      t0 = Clock::now();
      std::vector<char> theirs(pairs.size());
      for (std::size_t k = 0; k < pairs.size(); ++k) theirs[k] = f.a[s][pairs[k].first].collides(f.b[s][pairs[k].second]);
      p.fcl_rate[s].push_back(pairs.size() / secs(t0));
      p.agree[s] = {};
      for (std::size_t k = 0; k < pairs.size(); ++k) p.agree[s].add(mine[k], theirs[k]);
    }
  }
  return p;
}

// The unary filters on both sides: ours (parts scenes, environment map) and FCL's on each kind of shapes.
struct UnaryScene {
  UnaryScene(const formats::Problem& pb, const precompute::RobotShapes& shapes)
      : scenes(parts_scenes(pb)),
        env(pb, kEnvRes, Eigen::Vector2d(-3, -3), Eigen::Vector2d(6, 3)),
        fu0(pb, shapes, oracles::FclShapes::OurBoxes, kPad, kEnvRes, Eigen::Vector2d(-3, -3), Eigen::Vector2d(6, 3)),
        fu1(pb, shapes, oracles::FclShapes::TrueShapes, kPad, kEnvRes, Eigen::Vector2d(-3, -3), Eigen::Vector2d(6, 3)) {}
  UnaryScene(const UnaryScene&) = delete;
  UnaryScene& operator=(const UnaryScene&) = delete;
  static std::vector<std::unique_ptr<precompute::PartsScene>> parts_scenes(const formats::Problem& pb) {
    std::vector<std::unique_ptr<precompute::PartsScene>> scenes;
    for (std::size_t o = 0; o < pb.operations.size(); ++o) scenes.push_back(std::make_unique<precompute::PartsScene>(pb, o));
    return scenes;
  }
  std::vector<std::unique_ptr<precompute::PartsScene>> scenes;
  const precompute::EnvironmentMap env;
  oracles::FclUnary fu0, fu1;
  oracles::FclUnary* fu[2] = {&fu0, &fu1};
};

struct UnaryConfig {
  int op, grasped;
  double x, y, yaw, q[5], opening;
};

// Random configurations 0.25-0.85 m around the operations, grasping one of the operation's output parts.
std::vector<UnaryConfig> random_configs(const formats::Problem& pb, std::mt19937_64& rng) {
  std::vector<UnaryConfig> cfgs;
  std::uniform_real_distribution<> U(0, 1);
  for (int i = 0; i < 5000; ++i) {
    UnaryConfig c;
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
  return cfgs;
}

struct UnaryTimes {
  std::vector<double> ours, fcl[2];  ///< configs/s per repetition
  std::size_t ours_free = 0, fcl_free[2] = {0, 0};
};

// The unary filters, timed: ours (first collision found), then FCL on each kind of shapes.
UnaryTimes time_unary(const formats::Problem& pb, const precompute::RobotShapes& shapes, UnaryScene& u,
                      const std::vector<UnaryConfig>& cfgs, int repetitions) {
  const auto& scenes = u.scenes;
  const auto& env = u.env;
  oracles::FclUnary* const* fu = u.fu;
  UnaryTimes t;
  for (int rep = 0; rep < repetitions; ++rep) {
    auto t0 = Clock::now();
    std::size_t free = 0;
    std::vector<precompute::Obb> placed;
    for (const auto& c : cfgs) {
      shapes.place(precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening), placed);
      free += !shapes.self_collides(placed) && !scenes[c.op]->collides(shapes, placed, c.grasped, kPad) &&
              !env.collides(shapes, placed);
    }
    t.ours.push_back(cfgs.size() / secs(t0));
    t.ours_free = free;
    for (int s = 0; s < 2; ++s) {
      t0 = Clock::now();
      std::size_t f = 0;
      for (const auto& c : cfgs)
        f += !fu[s]->collides(c.op, c.grasped, precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening)).any();
      t.fcl[s].push_back(cfgs.size() / secs(t0));
      t.fcl_free[s] = f;
    }
  }
  return t;
}

struct UnaryAgreements {
  Agreement all[2], self[2], parts[2], floor[2];
};

// Untimed: every filter on both sides, compared filter by filter.
UnaryAgreements compare_unary(const formats::Problem& pb, const precompute::RobotShapes& shapes, UnaryScene& u,
                              const std::vector<UnaryConfig>& cfgs) {
  UnaryAgreements g;
  std::vector<precompute::Obb> placed;
  for (const auto& c : cfgs) {
    const auto T = precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening);
    shapes.place(T, placed);
    const bool os = shapes.self_collides(placed), op = u.scenes[c.op]->collides(shapes, placed, c.grasped, kPad),
               of = u.env.collides(shapes, placed);
    for (int s = 0; s < 2; ++s) {
      const auto v = u.fu[s]->collides(c.op, c.grasped, T, true);
      g.all[s].add(os || op || of, v.any());
      g.self[s].add(os, v.self);
      g.parts[s].add(op, v.parts);
      g.floor[s].add(of, v.floor);
    }
  }
  return g;
}

void print_pair_results(const PairTimes& p, int repetitions) {
  const Summary so = summarize(p.ours_rate);
  std::printf("collision, ours against FCL %s: FCL's objects made once outside the timed loops (per value for the pair "
              "tests; moved by setTransform + computeAABB for the unary filters), DynamicAABBTreeCollisionManager as the "
              "broad phase, default CollisionRequest (first contact, libccd GJK for primitives without a special case)\n",
              FCL_VERSION);
  std::printf("robot-robot pair tests: 100000 random pairs of the chair's A2 x right_side values (default cache), every "
              "shape of one robot against every shape of the other, fingers included; %d repetitions\n",
              repetitions);
  std::printf("  ours (whole-robot, group and box AABBs, then the 15-axis OBB test; cylinders as enclosing boxes): %s\n",
              show(so, "pairs/s").c_str());
  for (int s = 0; s < 2; ++s) {
    const Summary sf = summarize(p.fcl_rate[s]);
    std::printf("  FCL on %s: %s; ratio ours / FCL %.1f; %s\n", oracles::to_string(kKinds[s]), show(sf, "pairs/s").c_str(),
                so.median / sf.median, p.agree[s].text().c_str());
  }
}

void print_unary_results(const UnaryTimes& t, const UnaryAgreements& g, std::size_t self_pairs, int repetitions) {
  const Summary uo = summarize(t.ours);
  std::printf("unary filters: 5000 random configurations 0.25-0.85 m around the operations; self-collision on our pair "
              "policy (%zu shape pairs), the operation's parts (finger shapes against the grasped part shrunk by %g m "
              "on every side, on both sides), the floor as the %g m voxel layer under z = 0 (shapes on the base exempt, "
              "on both sides); %d repetitions\n",
              self_pairs, kPad, kEnvRes, repetitions);
  std::printf("  ours (OBBs; parts in Embree as exact triangles of boxes and circumscribed 24-gon prisms of cylinders; "
              "floor in OctoMap): %s, %zu free\n",
              show(uo, "configs/s").c_str(), t.ours_free);
  for (int s = 0; s < 2; ++s) {
    const Summary uf = summarize(t.fcl[s]);
    std::printf("  FCL on %s%s: %s, %zu free; ratio ours / FCL %.1f\n", oracles::to_string(kKinds[s]),
                s == 0 ? " (robot: our OBBs; parts: boxes, cylinders as FCL convex 24-gon prisms, as ours)" : "",
                show(uf, "configs/s").c_str(), t.fcl_free[s], uo.median / uf.median);
    std::printf("    all filters: %s\n    self: %s\n    parts: %s\n    floor: %s\n", g.all[s].text().c_str(),
                g.self[s].text().c_str(), g.parts[s].text().c_str(), g.floor[s].text().c_str());
  }
}

nlohmann::json collision_json(const BlockArgs& a, const std::string& cache, const PairTimes& p, std::size_t pairs,
                              const UnaryTimes& t, std::size_t configs, const UnaryAgreements& g) {
  const Summary so = summarize(p.ours_rate), uo = summarize(t.ours);
  nlohmann::json j{{"bench", "collision"}, {"context", context()}, {"seed", a.seed}, {"cache", cache},
                   {"fcl", {{"version", FCL_VERSION},
                            {"configuration", "objects made once outside the timed loops; DynamicAABBTreeCollisionManager; "
                                              "default CollisionRequest"}}}};
  j["pairs"] = {{"items", pairs}, {"ours_per_s", to_json(so)}};
  j["unary"] = {{"items", configs}, {"ours_per_s", to_json(uo)}, {"ours_free", t.ours_free},
                {"pad_tolerance_m", kPad}, {"floor", "voxel layer of " + std::to_string(kEnvRes) + " m under z = 0 on both sides"}};
  for (int s = 0; s < 2; ++s) {
    const std::string key = s == 0 ? "fcl_our_boxes" : "fcl_true_shapes";
    j["pairs"][key] = {{"per_s", to_json(summarize(p.fcl_rate[s]))}, {"ratio", so.median / summarize(p.fcl_rate[s]).median},
                       {"agreement", p.agree[s].json()}};
    j["unary"][key] = {{"per_s", to_json(summarize(t.fcl[s]))}, {"ratio", uo.median / summarize(t.fcl[s]).median},
                       {"free", t.fcl_free[s]}, {"agreement", g.all[s].json()}, {"self", g.self[s].json()},
                       {"parts", g.parts[s].json()}, {"floor", g.floor[s].json()}};
  }
  return j;
}

}  // namespace

int run_collision(const BlockArgs& a) {
  const auto& pb = chair();
  const std::string cache = ensure_chair_cache(a.out, "", "default");
  const auto r = formats::CacheReader::open(cache);
  const auto [A, B] = cache_values(r, kPairVarA, kPairVarB);
  const auto shapes = precompute::make_robot_shapes(pb.robot);
  const auto ga = precompute::make_value_geometry(pb.robot, shapes, A, 0), gb = precompute::make_value_geometry(pb.robot, shapes, B, 0);
  // FCL: every value's objects made once, outside the timed loops (as ours
  // are made once by make_value_geometry), one dynamic AABB tree per value;
  // geometry shared by every value.
  const FclValues fcl = fcl_values(pb, shapes, A, B);
  std::mt19937_64 rng(a.seed);
  const ValuePairs pairs = random_pairs(rng, A.size(), B.size());
  const PairTimes pt = time_pairs(ga, gb, fcl, pairs, a.repetitions);
  // Unary filters on random configurations around the operations.
  UnaryScene scene(pb, shapes);
  const std::vector<UnaryConfig> cfgs = random_configs(pb, rng);
  const UnaryTimes ut = time_unary(pb, shapes, scene, cfgs, a.repetitions);
  const UnaryAgreements ua = compare_unary(pb, shapes, scene, cfgs);
  print_pair_results(pt, a.repetitions);
  print_unary_results(ut, ua, shapes.self_pairs.size(), a.repetitions);
  write_json(a.out + "/collision.json", collision_json(a, cache, pt, pairs.size(), ut, cfgs.size(), ua));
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
