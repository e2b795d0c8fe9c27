// teamgrasp-bench ik | collision | precompute: each building block
// against the library a user would otherwise pick, same inputs, one process.
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <kdl/chainiksolverpos_lma.hpp>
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

int run_ik(const BlockArgs& a) {
  const auto& pb = chair();
  const precompute::WholeBodyIk ik(pb.robot);
  const KDL::Chain chain = oracles::kdl_chain_with_tool(pb.robot);
  Eigen::Matrix<double, 6, 1> L;
  L << 1, 1, 1, 0.1, 0.1, 0.1;
  KDL::ChainIkSolverPos_LMA lma(chain, L, 1e-5, 500, 1e-15);
  const int N = 10000;
  std::mt19937_64 rng(a.seed);
  std::vector<Pose> poses;
  for (int i = 0; i < N; ++i) {
    precompute::ArmConfig q{};
    for (int k = 0; k < pb.robot.dof(); ++k) {
      const auto& j = pb.robot.joints[pb.robot.arm_joints[k]];
      q[k] = std::uniform_real_distribution<>(j.lower, j.upper)(rng);
    }
    poses.push_back(ik.fk().tool_in_base(q.data()));
  }
  auto ok = [&](const Pose& t, const double* q) {
    double pe, re;
    precompute::WholeBodyIk::pose_error(t, ik.fk().tool_in_base(q), pe, re);
    return pe <= 1e-4 && re <= 1e-3 && pb.robot.within_limits(q, 1e-12);
  };
  std::vector<double> ours_us, kdl_us;
  int ours_ok = 0, kdl_ok = 0, kdl_reach = 0;
  for (int rep = 0; rep < a.repetitions; ++rep) {
    ours_ok = kdl_ok = kdl_reach = 0;
    auto t0 = Clock::now();
    std::vector<precompute::ArmConfig> sols;
    for (int i = 0; i < N; ++i) {
      sols.clear();
      ik.solve_arm(poses[i], sols, i);
      bool good = false;
      for (const auto& s : sols) good = good || ok(poses[i], s.data());
      ours_ok += good;
    }
    ours_us.push_back(1e6 * secs(t0) / N);
    t0 = Clock::now();
    for (int i = 0; i < N; ++i) {
      KDL::JntArray q0(5), qk(5);
      KDL::Frame F;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) F.M(r, c) = poses[i].linear()(r, c);
      F.p = KDL::Vector(poses[i].translation().x(), poses[i].translation().y(), poses[i].translation().z());
      if (lma.CartToJnt(q0, F, qk) >= 0) {
        double q[5];
        for (int k = 0; k < 5; ++k) q[k] = qk(k);
        kdl_ok += ok(poses[i], q);
        double pe, re;
        precompute::WholeBodyIk::pose_error(poses[i], ik.fk().tool_in_base(q), pe, re);
        kdl_reach += pe <= 1e-4 && re <= 1e-3;
      }
    }
    kdl_us.push_back(1e6 * secs(t0) / N);
  }
  const Summary so = summarize(ours_us), sk = summarize(kdl_us);
  std::printf("IK on %d reachable poses (FK of random valid configurations), %d repetitions\n", N, a.repetitions);
  std::printf("  ours (analytic + Ceres): %.2f %% success, %s per solve\n", 100.0 * ours_ok / N, show(so, "us").c_str());
  std::printf("  KDL LMA from zero:       %.2f %% success within the joint limits (%.2f %% reach the pose ignoring them), %s per solve\n",
              100.0 * kdl_ok / N, 100.0 * kdl_reach / N, show(sk, "us").c_str());
  std::printf("  ratio KDL / ours time per solve (medians): %.2f\n", sk.median / so.median);
  write_json(a.out + "/ik.json", {{"bench", "ik"}, {"context", context()}, {"seed", a.seed}, {"poses", N},
                                  {"ours", {{"success_rate", 1.0 * ours_ok / N}, {"us_per_solve", to_json(so)}}},
                                  {"kdl_lma", {{"success_rate", 1.0 * kdl_ok / N}, {"reach_rate_ignoring_limits", 1.0 * kdl_reach / N},
                                               {"us_per_solve", to_json(sk)}}},
                                  {"ratio_time_kdl_over_ours", sk.median / so.median}});
  return 0;
}

namespace {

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
  std::vector<oracles::FclRobot> fa, fb;
  for (std::size_t i = 0; i < A.size(); ++i)
    fa.push_back(oracles::fcl_robot(pb.robot, precompute::link_poses(pb.robot, A.x[i], A.y[i], A.yaw[i], &A.joints[5 * i], A.opening[i])));
  for (std::size_t i = 0; i < B.size(); ++i)
    fb.push_back(oracles::fcl_robot(pb.robot, precompute::link_poses(pb.robot, B.x[i], B.y[i], B.yaw[i], &B.joints[5 * i], B.opening[i])));
  std::mt19937_64 rng(a.seed);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (int k = 0; k < 100000; ++k) pairs.emplace_back(rng() % A.size(), rng() % B.size());
  std::vector<double> ours_rate, fcl_rate;
  std::size_t ours_hits = 0, fcl_hits = 0, disagree = 0;
  for (int rep = 0; rep < a.repetitions; ++rep) {
    ours_hits = fcl_hits = 0;
    auto t0 = Clock::now();
    std::vector<char> mine(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) ours_hits += mine[k] = precompute::values_collide(ga, pairs[k].first, gb, pairs[k].second);
    ours_rate.push_back(pairs.size() / secs(t0));
    t0 = Clock::now();
    std::vector<char> theirs(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      fcl_hits += theirs[k] = fa[pairs[k].first].collides(fb[pairs[k].second]);
    }
    fcl_rate.push_back(pairs.size() / secs(t0));
    disagree = 0;
    for (std::size_t k = 0; k < pairs.size(); ++k) disagree += mine[k] != theirs[k];
  }
  // Unary filters on random configurations around the operations.
  std::vector<std::unique_ptr<precompute::PartsScene>> scenes;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) scenes.push_back(std::make_unique<precompute::PartsScene>(pb, o));
  const precompute::EnvironmentMap env(pb, 0.02, {-3, -3}, {6, 3});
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
  const formats::Shape floor = formats::Shape::box({20, 20, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0}));
  const auto floor_obj = oracles::fcl_object(floor, Pose::Identity());
  std::vector<double> ours_unary, fcl_unary;
  for (int rep = 0; rep < a.repetitions; ++rep) {
    auto t0 = Clock::now();
    std::size_t free = 0;
    std::vector<precompute::Obb> placed;
    for (const auto& c : cfgs) {
      shapes.place(precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening), placed);
      free += !shapes.self_collides(placed) && !scenes[c.op]->collides(shapes, placed, c.grasped, 1e-3) &&
              !env.collides(shapes, placed);
    }
    ours_unary.push_back(cfgs.size() / secs(t0));
    t0 = Clock::now();
    std::size_t free2 = 0;
    for (const auto& c : cfgs) {
      const auto T = precompute::link_poses(pb.robot, c.x, c.y, c.yaw, c.q, c.opening);
      std::vector<std::unique_ptr<fcl::CollisionObjectd>> objs;
      std::vector<const formats::Shape*> sh;
      for (std::size_t l = 0; l < pb.robot.links.size(); ++l)
        for (const auto& s : pb.robot.links[l].collisions) {
          objs.push_back(oracles::fcl_object(s, T[l]));
          sh.push_back(&s);
        }
      auto hit = [](const fcl::CollisionObjectd& x, const fcl::CollisionObjectd& y) { return oracles::fcl_collide(x, y); };
      bool col = false;
      for (const auto& [p, q] : shapes.self_pairs) col = col || hit(*objs[p], *objs[q]);
      for (const auto& pp : pb.output_parts(c.op))
        for (const auto& s : pb.parts[pp.part].shapes) {
          if (col) break;
          const auto po = oracles::fcl_object(s, pb.operations[c.op].pose * pp.pose);
          for (std::size_t k = 0; k < objs.size() && !col; ++k) col = hit(*objs[k], *po);
        }
      for (std::size_t k = 0; k < objs.size() && !col; ++k) col = !shapes.on_base[k] && hit(*objs[k], *floor_obj);
      free2 += !col;
    }
    fcl_unary.push_back(cfgs.size() / secs(t0));
  }
  const Summary so = summarize(ours_rate), sf = summarize(fcl_rate), uo = summarize(ours_unary), uf = summarize(fcl_unary);
  std::printf("robot-robot pair tests, 100000 random pairs of the chair's A2 x right_side values, %d repetitions\n", a.repetitions);
  std::printf("  ours: %s, FCL (dynamic AABB tree + narrow phase): %s; ratio %.1f; colliding: ours %zu, FCL %zu, differ %zu\n",
              show(so, "pairs/s").c_str(), show(sf, "pairs/s").c_str(), so.median / sf.median, ours_hits, fcl_hits, disagree);
  std::printf("unary filters (self, parts, floor), 5000 random configurations\n");
  std::printf("  ours: %s, FCL: %s; ratio %.1f\n", show(uo, "configs/s").c_str(), show(uf, "configs/s").c_str(),
              uo.median / uf.median);
  write_json(a.out + "/collision.json",
             {{"bench", "collision"}, {"context", context()}, {"seed", a.seed}, {"cache", cache},
              {"pairs", {{"ours_per_s", to_json(so)}, {"fcl_per_s", to_json(sf)}, {"ratio", so.median / sf.median},
                         {"ours_colliding", ours_hits}, {"fcl_colliding", fcl_hits}, {"disagreements", disagree}}},
              {"unary", {{"ours_per_s", to_json(uo)}, {"fcl_per_s", to_json(uf)}, {"ratio", uo.median / uf.median}}}});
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
