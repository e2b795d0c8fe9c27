// Google Benchmark micro-kernels: batched FK and the bitset forward-checking step.
#include <benchmark/benchmark.h>

#include <random>

#include "formats/problem.hpp"
#include "oracles.hpp"
#include "planner/bitset.hpp"
#include "planner/csp.hpp"
#include "planner/solver.hpp"
#include <tbb/global_control.h>

#include "precompute/collision.hpp"
#include "precompute/pairs.hpp"
#include "precompute/pipeline.hpp"
#include "precompute/grasps.hpp"
#include "precompute/ik.hpp"
#include "precompute/kinematics.hpp"

using namespace teamgrasp;

namespace {

const formats::Problem& chair() {
  static const formats::Problem pb = formats::load_problem(TEAMGRASP_SOURCE_DIR "/examples/chair/problem.json");
  return pb;
}

precompute::ConfigBatch random_batch(const formats::RobotModel& robot, std::size_t n) {
  std::mt19937_64 rng(1);
  precompute::ConfigBatch b(n, robot.dof());
  for (std::size_t i = 0; i < n; ++i) {
    b.x[i] = std::uniform_real_distribution<>(-2, 2)(rng);
    b.y[i] = std::uniform_real_distribution<>(-2, 2)(rng);
    b.yaw[i] = std::uniform_real_distribution<>(-3, 3)(rng);
    for (int j = 0; j < robot.dof(); ++j) {
      const auto& jt = robot.joints[robot.arm_joints[j]];
      b.joint(j, i) = std::uniform_real_distribution<>(jt.lower, jt.upper)(rng);
    }
  }
  return b;
}

void BM_FkBatch(benchmark::State& state) {
  const auto& robot = chair().robot;
  const precompute::ArmKinematics fk(robot);
  const auto batch = random_batch(robot, static_cast<std::size_t>(state.range(0)));
  precompute::PoseBatch out;
  for (auto _ : state) {
    fk.tool_in_world(batch, out);
    benchmark::DoNotOptimize(out.data.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_FkBatch)->Arg(1024)->Arg(65536);

void BM_FkSingle(benchmark::State& state) {
  const auto& robot = chair().robot;
  const precompute::ArmKinematics fk(robot);
  const auto batch = random_batch(robot, 1024);
  std::size_t i = 0;
  double q[formats::limits::kArmJoints];
  for (auto _ : state) {
    for (int j = 0; j < fk.dof(); ++j) q[j] = batch.joint(j, i);
    auto p = fk.tool_in_world(batch.x[i], batch.y[i], batch.yaw[i], q);
    benchmark::DoNotOptimize(p);
    i = (i + 1) % 1024;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FkSingle);

void BM_ForwardCheckStep(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::mt19937_64 rng(3);
  std::vector<planner::Bitset> rows(64, planner::Bitset(n));
  for (auto& r : rows)
    for (std::size_t i = 0; i < n; ++i)
      if (rng() % 4) r.set(i);
  planner::Bitset domain(n, true);
  std::size_t k = 0;
  for (auto _ : state) {
    domain.set_all();
    bool any = domain.and_with(rows[k]);
    benchmark::DoNotOptimize(any);
    k = (k + 1) % rows.size();
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(n / 8));
}
BENCHMARK(BM_ForwardCheckStep)->Arg(1024)->Arg(16384);

// Min-conflicts moves (the word-parallel conflict count over a variable's
// values is most of a move) on a 4-operation CSP with 2000 values per
// variable and sparse tables, so that no move ends the search.
void BM_MinConflictsStep(benchmark::State& state) {
  static const planner::Csp csp = [] {
    planner::Csp::Spec spec;
    spec.ops.resize(4);
    for (int o = 0; o < 4; ++o) {
      for (int k = 0; k < 3; ++k) {
        std::vector<std::uint32_t> g(2000);
        for (std::uint32_t i = 0; i < 2000; ++i) g[i] = i / 4;
        spec.ops[o].grasps.push_back(g);
        spec.ops[o].producer.push_back(k == 0 && o > 0 ? o - 1 : -1);
      }
    }
    spec.compatible = [](int o, int a, std::uint32_t i, int b, std::uint32_t j) {
      return ((i * 2654435761u) ^ (j * 40503u) ^ static_cast<std::uint32_t>(o * 7 + a * 3 + b)) % 1000 < 2;
    };
    return planner::Csp::from_spec(spec);
  }();
  const auto T = planner::transfer_combinations(csp, 3).front();
  planner::Assignment a(csp.variable_count(), 0);
  std::uint64_t steps = 0;
  for (auto _ : state) {
    planner::SearchStats st;
    planner::Assignment b = a;
    planner::min_conflicts(csp, T, b, 7, planner::MinConflictsOptions{1000, 0}, planner::Budget{}, &st);
    steps += st.steps;
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(steps));
}
BENCHMARK(BM_MinConflictsStep)->Unit(benchmark::kMillisecond);

// Reachable tool poses (in the base frame) from FK of random valid configurations.
std::vector<precompute::Pose> reachable_poses(std::size_t n) {
  const auto& robot = chair().robot;
  const precompute::ArmKinematics fk(robot);
  const auto batch = random_batch(robot, n);
  std::vector<precompute::Pose> out;
  double q[formats::limits::kArmJoints];
  for (std::size_t i = 0; i < n; ++i) {
    for (int j = 0; j < robot.dof(); ++j) q[j] = batch.joint(j, i);
    out.push_back(fk.tool_in_base(q));
  }
  return out;
}

// Analytic arm IK plus the Ceres polish of every solution (the full solve).
void BM_IkSolve(benchmark::State& state) {
  const precompute::WholeBodyIk ik(chair().robot);
  const auto poses = reachable_poses(1024);
  std::vector<precompute::ArmConfig> sols;
  std::size_t i = 0;
  for (auto _ : state) {
    sols.clear();
    ik.solve_arm(poses[i], sols, i, state.range(0) != 0);
    benchmark::DoNotOptimize(sols.data());
    i = (i + 1) % poses.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(state.range(0) ? "analytic + Ceres polish" : "analytic only");
}
BENCHMARK(BM_IkSolve)->Arg(0)->Arg(1);

// Ceres refinement from a perturbed start (0.05 rad on every joint).
void BM_IkCeresRefine(benchmark::State& state) {
  const precompute::WholeBodyIk ik(chair().robot);
  const auto& robot = chair().robot;
  const auto batch = random_batch(robot, 256);
  std::size_t i = 0;
  std::size_t ok = 0;
  for (auto _ : state) {
    double q[formats::limits::kArmJoints], q0[formats::limits::kArmJoints];
    for (int j = 0; j < robot.dof(); ++j) q0[j] = batch.joint(j, i);
    const auto target = ik.fk().tool_in_base(q0);
    for (int j = 0; j < robot.dof(); ++j) q[j] = q0[j] + 0.05;
    precompute::BasePose b;
    double pe, re;
    ok += ik.refine(target, b, q, false, &pe, &re);
    i = (i + 1) % 256;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["success"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_IkCeresRefine);

// Grasps per second on the chair's left side (Embree rays, default spacing).
void BM_Grasps(benchmark::State& state) {
  const auto& pb = chair();
  const auto gripper = precompute::make_gripper_model(pb.robot, 1e-3);
  precompute::GraspOptions opt;
  opt.spacing = pb.sampling.grasp_spacing;
  opt.approach_step_deg = pb.sampling.approach_step_deg;
  opt.opening_min = pb.robot.opening_min;
  opt.opening_max = pb.robot.opening_max;
  const auto& part = pb.parts[pb.find_part("left_side")];
  std::size_t n = 0;
  for (auto _ : state) {
    const auto g = precompute::find_grasps(part, gripper, opt);
    n += g.size();
    benchmark::DoNotOptimize(g.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(n));
}
BENCHMARK(BM_Grasps)->Unit(benchmark::kMillisecond)->UseRealTime();

// The unary filters (self, parts with Embree, environment with OctoMap) on
// random configurations around operation 1.
void BM_UnaryFilters(benchmark::State& state) {
  const auto& pb = chair();
  const auto shapes = precompute::make_robot_shapes(pb.robot);
  const precompute::PartsScene scene(pb, 0);
  const precompute::EnvironmentMap env(pb, 0.02, {-3, -3}, {6, 3});
  auto batch = random_batch(pb.robot, 1024);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    batch.x[i] = 0.5 * batch.x[i] / 2;
    batch.y[i] = 0.5 * batch.y[i] / 2 + 0.4;
  }
  std::vector<precompute::Obb> placed;
  std::size_t i = 0, free = 0;
  double q[formats::limits::kArmJoints];
  for (auto _ : state) {
    for (int j = 0; j < pb.robot.dof(); ++j) q[j] = batch.joint(j, i);
    shapes.place(precompute::link_poses(pb.robot, batch.x[i], batch.y[i], batch.yaw[i], q, 0.03), placed);
    free += !shapes.self_collides(placed) && !scene.collides(shapes, placed, 0, 1e-3) && !env.collides(shapes, placed);
    i = (i + 1) % batch.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["free"] = static_cast<double>(free) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_UnaryFilters);

// The same configurations and filters with FCL (oracles::FclUnary): objects
// made once, moved by setTransform + computeAABB, DynamicAABBTreeCollisionManager
// against itself (our self pairs) and against the operation's parts and the
// floor layer; the same finger-pad allowance. Arg 0: our boxes (and the parts
// as ours tests them), 1: the true shapes.
void BM_UnaryFiltersFcl(benchmark::State& state) {
  const auto& pb = chair();
  const auto shapes = precompute::make_robot_shapes(pb.robot);
  const auto kind = state.range(0) ? oracles::FclShapes::TrueShapes : oracles::FclShapes::OurBoxes;
  oracles::FclUnary fcl(pb, shapes, kind, 1e-3, 0.02, {-3, -3}, {6, 3});
  auto batch = random_batch(pb.robot, 1024);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    batch.x[i] = 0.5 * batch.x[i] / 2;
    batch.y[i] = 0.5 * batch.y[i] / 2 + 0.4;
  }
  std::size_t i = 0, free = 0;
  double q[formats::limits::kArmJoints];
  for (auto _ : state) {
    for (int j = 0; j < pb.robot.dof(); ++j) q[j] = batch.joint(j, i);
    free += !fcl.collides(0, 0, precompute::link_poses(pb.robot, batch.x[i], batch.y[i], batch.yaw[i], q, 0.03)).any();
    i = (i + 1) % batch.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["free"] = static_cast<double>(free) / static_cast<double>(state.iterations());
  state.SetLabel(oracles::to_string(kind));
}
BENCHMARK(BM_UnaryFiltersFcl)->Arg(0)->Arg(1);

// The chair's values at the default resolution, made once (a few seconds).
const precompute::PrecomputeResult& chair_values() {
  static const precompute::PrecomputeResult res = [] {
    precompute::PrecomputeOptions opt;
    return precompute::run_precompute(chair(), opt);
  }();
  return res;
}

// The value pairs of operation 3's (A2, right_side) table, in a fixed shuffled order.
struct PairData {
  precompute::ValueGeometry a, b;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  std::vector<oracles::FclRobot> fa[2], fb[2];  // [0]: our boxes, [1]: the true shapes
};

oracles::FclRobot fcl_robot(const formats::RobotModel& robot, const oracles::FclRobotGeometry& geo,
                            const precompute::VariableValues& v, std::size_t i) {
  return oracles::fcl_robot(geo, precompute::link_poses(robot, v.x[i], v.y[i], v.yaw[i], &v.joints[i * robot.dof()], v.opening[i]));
}

const PairData& pair_data() {
  static const PairData d = [] {
    const auto& pb = chair();
    const auto& res = chair_values();
    const auto shapes = precompute::make_robot_shapes(pb.robot);
    PairData p;
    const int va = 6, vb = 7;  // right_side_to_A2/A2 and /right_side
    p.a = precompute::make_value_geometry(pb.robot, shapes, res.values[va], 0);
    p.b = precompute::make_value_geometry(pb.robot, shapes, res.values[vb], 0);
    std::mt19937_64 rng(11);
    for (int k = 0; k < 100000; ++k)
      p.pairs.emplace_back(static_cast<std::uint32_t>(rng() % p.a.values), static_cast<std::uint32_t>(rng() % p.b.values));
    for (int k = 0; k < 2; ++k) {
      const auto geo = oracles::fcl_robot_geometry(pb.robot, shapes, k ? oracles::FclShapes::TrueShapes : oracles::FclShapes::OurBoxes);
      for (std::size_t i = 0; i < p.a.values; ++i) p.fa[k].push_back(fcl_robot(pb.robot, geo, res.values[va], i));
      for (std::size_t i = 0; i < p.b.values; ++i) p.fb[k].push_back(fcl_robot(pb.robot, geo, res.values[vb], i));
    }
    return p;
  }();
  return d;
}

void BM_PairTestOurs(benchmark::State& state) {
  const auto& d = pair_data();
  std::size_t k = 0, collide = 0;
  for (auto _ : state) {
    const auto [a, b] = d.pairs[k];
    collide += precompute::values_collide(d.a, a, d.b, b);
    k = (k + 1) % d.pairs.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["colliding"] = static_cast<double>(collide) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PairTestOurs);

// FCL on the same pairs: its dynamic AABB tree per robot value (objects
// built once outside the loop, as ours are), then its narrow phase; arg 0:
// on our boxes (the same shapes as ours), 1: on the true shapes (cylinders).
void BM_PairTestFcl(benchmark::State& state) {
  const auto& d = pair_data();
  const int g = static_cast<int>(state.range(0));
  std::size_t k = 0, collide = 0;
  for (auto _ : state) {
    const auto [a, b] = d.pairs[k];
    collide += d.fa[g][a].collides(d.fb[g][b]);
    k = (k + 1) % d.pairs.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["colliding"] = static_cast<double>(collide) / static_cast<double>(state.iterations());
  state.SetLabel(g ? "true shapes" : "our boxes");
}
BENCHMARK(BM_PairTestFcl)->Arg(0)->Arg(1);

// One 2000 x 2000 table (A2 x right_side), at 1 and 2 threads.
void BM_PairTableBuild(benchmark::State& state) {
  const auto& d = pair_data();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  std::uint64_t pairs = 0;
  for (auto _ : state) {
    const auto t = precompute::build_pair_table(d.a, d.b, 2, 6, 7);
    pairs += t.counters.pairs;
    benchmark::DoNotOptimize(t.ab.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(pairs));
}
BENCHMARK(BM_PairTableBuild)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
