// Google Benchmark micro-kernels: batched FK and the bitset forward-checking step.
#include <benchmark/benchmark.h>

#include <random>

#include "formats/problem.hpp"
#include "planner/bitset.hpp"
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
  double q[8];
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

}  // namespace

BENCHMARK_MAIN();
