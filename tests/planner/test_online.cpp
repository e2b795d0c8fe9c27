// The Planner of <teamgrasp/planner.hpp>: many requests on one cache, from
// several threads; cancellation and the callback's stop; online changes
// (robots unavailable against a precompute of the smaller team, values
// excluded, obstacle boxes against FCL on the true shapes); errors.
#include <gtest/gtest.h>

#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <random>
#include <thread>

#include "formats/cache.hpp"
#include "formats/problem.hpp"
#include "oracles.hpp"
#include "planner/obstacles.hpp"
#include "precompute/chair_cache.hpp"
#include "precompute/kinematics.hpp"
#include "teamgrasp/planner.hpp"
#include "testutil.hpp"

namespace teamgrasp {
namespace {

// What a plan decides: per input its variable, value and robot; the transfers.
std::string decisions(const Result& r) {
  std::string s = std::string(to_string(r.status)) + " " + std::to_string(r.regrasps) + "\n";
  for (const auto& o : r.plan.operations)
    for (const auto& in : o.inputs) s += in.variable + " " + std::to_string(in.value) + " " + in.robot_name + "\n";
  for (const auto& t : r.plan.transfers) s += t.source + " -> " + t.consumer + "\n";
  return s;
}

const std::string& coarse_tree_cache() {
  static const std::string path = [] {
    const std::string p = test::make_temp_dir("cache") + "/tree.tgc";
    const auto r = test::run_cli("precompute " + test::source_path("examples/tree/problem.json") + " -o " + p +
                                 " --resolution coarse --threads 2 --seed 1");
    if (r.exit_code != 0) ADD_FAILURE() << r.output;
    return p;
  }();
  return path;
}

TEST(Planner, ConcurrentRequestsGiveTheSamePlansAsOneThread) {
  const Planner planner(test::coarse_chair_cache());
  std::vector<std::string> expected;
  for (int k = 0; k < 6; ++k) {
    Request q;
    q.algorithm = k % 2 ? Algorithm::AllRegrasps : Algorithm::Exact;
    q.seed = static_cast<std::uint64_t>(k + 1);
    q.threads = 1;
    expected.push_back(decisions(planner.plan(q)));
  }
  std::vector<std::thread> threads;
  std::vector<std::vector<std::string>> got(4);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 3; ++rep)
        for (int k = 0; k < 6; ++k) {
          Request q;
          q.algorithm = k % 2 ? Algorithm::AllRegrasps : Algorithm::Exact;
          q.seed = static_cast<std::uint64_t>(k + 1);
          q.threads = 1;
          got[t].push_back(decisions(planner.plan(q)));
        }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t)
    for (std::size_t i = 0; i < got[t].size(); ++i) EXPECT_EQ(got[t][i], expected[i % 6]) << "thread " << t << ", request " << i;
}

TEST(Planner, ACancelledRequestReturnsWithItsBestPlan) {
  // The anytime search on the default-resolution chair runs for most of a
  // second; a stop after its first plan ends it there.
  const Planner planner(test::coarse_chair_cache());
  std::stop_source stop;
  Request q;
  q.algorithm = Algorithm::Anytime;
  q.time_limit = 30;
  q.stop = stop.get_token();
  q.on_improvement = [&](const Improvement&) {
    stop.request_stop();
    return true;
  };
  const Result r = planner.plan(q);
  EXPECT_EQ(r.termination, Termination::Cancelled) << to_string(r.termination);
  EXPECT_TRUE(r.has_plan());
  EXPECT_EQ(r.plan.termination, "cancelled");
  // A stop requested before the request starts: no search at all.
  std::stop_source early;
  early.request_stop();
  q.stop = early.get_token();
  q.on_improvement = nullptr;
  const Result e = planner.plan(q);
  EXPECT_NE(e.termination, Termination::OptimumProven);
}

TEST(Planner, TheCallbackStopsTheSearch) {
  const Planner planner(test::coarse_chair_cache());
  Request q;
  q.algorithm = Algorithm::Anytime;
  q.time_limit = 30;
  int calls = 0;
  q.on_improvement = [&](const Improvement& imp) {
    ++calls;
    EXPECT_EQ(imp.algorithm, "anytime");
    return false;
  };
  const Result r = planner.plan(q);
  EXPECT_EQ(r.termination, Termination::StoppedByCallback) << to_string(r.termination);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(r.has_plan());
}

TEST(Planner, AnUnavailableRobotGivesTheOptimumOfTheSmallerTeam) {
  // The tree (three robots, precomputed as such) against a four-robot tree
  // with one robot unavailable: the same optimum.
  const std::string dir = test::make_temp_dir("online");
  nlohmann::json pb = test::read_json(test::source_path("examples/tree/problem.json"));
  pb["robots"]["count"] = 4;
  pb["robots"]["model"] = test::source_path("examples/robots/youbot/youbot.urdf");
  test::write_text(dir + "/four.json", pb.dump(2));
  const auto made = test::run_cli("precompute " + dir + "/four.json -o " + dir + "/four.tgc --resolution coarse --seed 1");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const Planner three(coarse_tree_cache());
  const Planner four(dir + "/four.tgc");
  Request q;
  q.time_limit = 30;
  const Result small = three.plan(q);
  ASSERT_EQ(small.status, Status::Optimal) << small.reason;
  for (const char* out : {"youbot_3", "youbot_1"}) {
    q.changes.unavailable = {out};
    const Result masked = four.plan(q);
    EXPECT_EQ(masked.status, Status::Optimal) << masked.reason;
    EXPECT_EQ(masked.regrasps, small.regrasps) << out;
    EXPECT_EQ(masked.changes.robots_unavailable, 1);
    for (const auto& o : masked.plan.operations)
      for (const auto& in : o.inputs) EXPECT_NE(in.robot_name, out);
    for (const auto& r : masked.plan.robots) EXPECT_NE(r.name, out);
    EXPECT_EQ(masked.plan.robots.size(), 3u);
    EXPECT_EQ(masked.plan.changes.unavailable, std::vector<std::string>{out});
  }
}

TEST(Planner, ATeamTooSmallNamesTheOperation) {
  // The chair needs four robots at its last operation (four inputs).
  const Planner chair(test::coarse_chair_cache());
  Request q;
  q.changes.unavailable = {"youbot_3"};
  const Result r = chair.plan(q);
  EXPECT_EQ(r.status, Status::Infeasible);
  EXPECT_EQ(r.termination, Termination::Infeasible);
  EXPECT_EQ(r.infeasible_operation_name, "right_side_to_A2") << r.reason;
  EXPECT_NE(r.reason.find("right_side_to_A2"), std::string::npos) << r.reason;
  EXPECT_FALSE(r.has_plan());
  EXPECT_NE(r.to_json().find("\"unavailable\""), std::string::npos);
}

TEST(Planner, ExcludedValuesAreNotUsed) {
  const Planner planner(test::coarse_chair_cache());
  Request q;
  const Result first = planner.plan(q);
  ASSERT_TRUE(first.has_plan());
  for (const auto& o : first.plan.operations)
    for (const auto& in : o.inputs) q.changes.excluded.push_back({in.variable, in.value});
  const Result second = planner.plan(q);
  ASSERT_TRUE(second.has_plan()) << second.reason;
  EXPECT_EQ(second.changes.excluded, q.changes.excluded.size());
  for (const auto& o : second.plan.operations)
    for (const auto& in : o.inputs)
      for (const auto& x : q.changes.excluded) EXPECT_FALSE(in.variable == x.variable && in.value == x.value) << in.variable;
  // Every value of one variable out: infeasible at its operation.
  Request all;
  const auto vars = planner.variables();
  for (std::uint64_t i = 0; i < vars[0].second; ++i) all.changes.excluded.push_back({vars[0].first, static_cast<std::int64_t>(i)});
  const Result none = planner.plan(all);
  EXPECT_EQ(none.status, Status::Infeasible);
  EXPECT_EQ(none.infeasible_operation, 0);
  EXPECT_NE(none.reason.find(vars[0].first), std::string::npos) << none.reason;
}

TEST(Planner, RequestsThatDoNotFitTheCacheAreErrorsNamingTheField) {
  const Planner planner(test::coarse_chair_cache());
  auto error_of = [&](const Request& q) -> std::string {
    try {
      planner.plan(q);
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), test::coarse_chair_cache());
      return e.reason();
    }
    return "";
  };
  Request q;
  q.changes.unavailable = {"youbot_9"};
  EXPECT_NE(error_of(q).find("youbot_9"), std::string::npos);
  q = Request{};
  q.changes.excluded = {{"no_such/variable", 0}};
  EXPECT_NE(error_of(q).find("no_such/variable"), std::string::npos);
  q = Request{};
  q.changes.excluded = {{planner.variables()[0].first, 1 << 30}};
  EXPECT_NE(error_of(q).find("is not in 0.."), std::string::npos);
  q = Request{};
  q.time_limit = -1;
  EXPECT_NE(error_of(q).find("time_limit"), std::string::npos);
  q = Request{};
  q.changes.obstacles = {{{0, 1, 1}, {0, 0, 0, 0, 0, 0}}};
  EXPECT_NE(error_of(q).find("obstacle 0"), std::string::npos);
  try {
    Planner missing("/nonexistent/x.tgc");
    ADD_FAILURE() << "opened a missing file";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "/nonexistent/x.tgc");
    EXPECT_FALSE(e.reason().empty());
  }
}

// ---- obstacle boxes against FCL on the true shapes -------------------------------

struct Oracle {
  formats::Problem pb;
  formats::CacheReader r;
  std::span<const formats::cache::VariableRecord> vars;
  std::span<const double> base, joints, opening;
  std::span<const std::uint32_t> vgrasp, gtype;
  std::size_t N = 0, stride = 0;

  Oracle(const std::string& problem, const std::string& cache) : pb(formats::load_problem(problem)), r(formats::CacheReader::open(cache)) {
    using formats::cache::Section;
    vars = r.array<formats::cache::VariableRecord>(Section::Variables);
    base = r.array<double>(Section::ValueBase);
    joints = r.array<double>(Section::ValueJoints);
    opening = r.array<double>(Section::ValueOpening);
    vgrasp = r.array<std::uint32_t>(Section::ValueGrasp);
    gtype = r.array<std::uint32_t>(Section::GraspType);
    N = opening.size();
    stride = joints.size() / N;
  }

  // FCL's distance from the box to the value's robot (true shapes) and its input's parts.
  double distance(const planner::ObstacleBox& b, std::size_t v, std::uint64_t i) const {
    const std::size_t g = vars[v].first_value + i;
    const auto& robot = pb.types[gtype[vgrasp[g]]].model;
    const auto T = precompute::link_poses(robot, base[g], base[N + g], base[2 * N + g], joints.data() + g * stride, opening[g]);
    const formats::Shape box = formats::Shape::box({b.size[0], b.size[1], b.size[2]}, formats::Pose::Identity());
    const auto obox = oracles::fcl_object(box, formats::pose_from_xyzrpy(b.pose));
    double best = 1e9;
    auto measure = [&](const formats::Shape& s, const formats::Pose& world) {
      const auto o = oracles::fcl_object(s, world);
      fcl::DistanceRequestd req;
      fcl::DistanceResultd res;
      fcl::distance(o.get(), obox.get(), req, res);
      best = std::min(best, std::max(0.0, res.min_distance));
    };
    for (std::size_t l = 0; l < robot.links.size(); ++l)
      for (const auto& s : robot.links[l].collisions) measure(s, T[l]);
    const auto& var = pb.variables[v];
    for (const auto& placed : pb.input_parts(var.operation, var.input))
      for (const auto& s : pb.parts[placed.part].shapes) measure(s, pb.operations[var.operation].pose * placed.pose);
    return best;
  }
};

void check_obstacles(const std::string& problem, const std::string& cache, std::uint64_t seed) {
  const Oracle oracle(problem, cache);
  const Planner planner(cache);
  ASSERT_TRUE(planner.has_geometry());
  const formats::CacheView view(oracle.r);
  const auto csp = planner::Csp::from_cache(view);
  const auto geo = planner::CellGeometry::from_cache(view, csp);
  ASSERT_TRUE(geo.has_value());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  // Boxes dropped where the values' robots stand: centres within the bounds
  // of the value boxes, 3 to 30 cm on a side, any orientation.
  const auto vb = oracle.r.array<float>(formats::cache::Section::ValueBoxes);
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
  for (std::size_t i = 0; i < oracle.N; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(vb[6 * i + k]));
      hi[k] = std::max(hi[k], double(vb[6 * i + 3 + k]));
    }
  std::size_t kept_checked = 0, masked_checked = 0, unsafe = 0, overcautious = 0;
  for (int b = 0; b < 12; ++b) {
    planner::ObstacleBox box;
    for (int k = 0; k < 3; ++k) {
      box.size[k] = 0.03 + 0.27 * u(rng);
      box.pose[k] = lo[k] + (hi[k] - lo[k]) * u(rng);
      box.pose[3 + k] = (2 * u(rng) - 1) * M_PI;
    }
    const auto touching = geo->touching({box});
    for (std::size_t v = 0; v < touching.size(); ++v) {
      // Every masked value (up to 40) and up to 40 kept ones whose bounds meet the box.
      std::vector<std::uint64_t> masked, near;
      for (std::uint64_t i = 0; i < oracle.vars[v].value_count; ++i) {
        const float* f = &vb[6 * (oracle.vars[v].first_value + i)];
        bool meets = true;
        const double reach = box.size[0] + box.size[1] + box.size[2];
        for (int k = 0; k < 3; ++k) meets = meets && f[3 + k] >= box.pose[k] - reach && f[k] <= box.pose[k] + reach;
        if (touching[v].test(i)) masked.push_back(i);
        else if (meets) near.push_back(i);
      }
      std::shuffle(masked.begin(), masked.end(), rng);
      std::shuffle(near.begin(), near.end(), rng);
      for (std::size_t k = 0; k < std::min<std::size_t>(40, masked.size()); ++k, ++masked_checked)
        if (oracle.distance(box, v, masked[k]) >= 0.02) ++overcautious;
      for (std::size_t k = 0; k < std::min<std::size_t>(40, near.size()); ++k, ++kept_checked)
        if (oracle.distance(box, v, near[k]) <= 0) ++unsafe;
    }
  }
  std::printf("obstacles: %zu masked and %zu kept values checked by FCL\n", masked_checked, kept_checked);
  EXPECT_EQ(unsafe, 0u) << "of " << kept_checked << " kept values near a box";
  EXPECT_EQ(overcautious, 0u) << "of " << masked_checked << " masked values";
  EXPECT_GT(masked_checked, 50u);
  EXPECT_GT(kept_checked, 50u);
}

TEST(Obstacles, MaskedAndKeptValuesAgreeWithFclOnTheChair) {
  check_obstacles(test::source_path("examples/chair/problem.json"), test::coarse_chair_cache(), 11);
}

TEST(Obstacles, MaskedAndKeptValuesAgreeWithFclOnTheTree) {
  check_obstacles(test::source_path("examples/tree/problem.json"), coarse_tree_cache(), 12);
}

TEST(Obstacles, ABoxOnAValueThePlanUsesChangesThePlan) {
  // A small box at the wrist of the first input's robot in the first plan:
  // that value is masked, and the new plan differs from the first or the
  // result names the operation that became infeasible.
  const Oracle oracle(test::source_path("examples/chair/problem.json"), test::coarse_chair_cache());
  const Planner planner(test::coarse_chair_cache());
  Request q;
  const Result first = planner.plan(q);
  ASSERT_TRUE(first.has_plan());
  const auto& in = first.plan.operations[0].inputs[0];
  const std::size_t g = oracle.vars[0].first_value + static_cast<std::uint64_t>(in.value);
  const auto& robot = oracle.pb.types[oracle.gtype[oracle.vgrasp[g]]].model;
  const auto T = precompute::link_poses(robot, oracle.base[g], oracle.base[oracle.N + g], oracle.base[2 * oracle.N + g],
                                        oracle.joints.data() + g * oracle.stride, oracle.opening[g]);
  const Eigen::Vector3d wrist = T[robot.tip_link].translation();
  q.changes.obstacles = {{{0.04, 0.04, 0.04}, {wrist.x(), wrist.y(), wrist.z(), 0, 0, 0}}};
  const Result second = planner.plan(q);
  EXPECT_GT(second.changes.masked_by_obstacles, 0u);
  if (second.has_plan()) {
    EXPECT_NE(decisions(second), decisions(first));
    EXPECT_NE(second.plan.operations[0].inputs[0].value, in.value);
  } else {
    EXPECT_EQ(second.status, Status::Infeasible);
    EXPECT_FALSE(second.infeasible_operation_name.empty());
  }
  ASSERT_EQ(second.plan.changes.obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(second.plan.changes.obstacles[0].pose[0], wrist.x());
}

TEST(Obstacles, GjkAgreesWithFclOnBoxesAndPointSets) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int disagree = 0;
  for (int k = 0; k < 2000; ++k) {
    planner::ObstacleBox a, b;
    for (int i = 0; i < 3; ++i) {
      a.size[i] = 0.1 + 0.4 * (u(rng) + 1);
      b.size[i] = 0.1 + 0.4 * (u(rng) + 1);
      a.pose[i] = 0.8 * u(rng);
      a.pose[3 + i] = M_PI * u(rng);
      b.pose[3 + i] = M_PI * u(rng);
    }
    // b's corners as the point set.
    const formats::Pose P = formats::pose_from_xyzrpy(b.pose);
    std::vector<double> pts;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d local((c & 1 ? 0.5 : -0.5) * b.size[0], (c & 2 ? 0.5 : -0.5) * b.size[1], (c & 4 ? 0.5 : -0.5) * b.size[2]);
      const Eigen::Vector3d w = P * local;
      pts.insert(pts.end(), {w.x(), w.y(), w.z()});
    }
    const bool ours = planner::box_touches_hull(a, pts.data(), 8, 0);
    const auto oa = oracles::fcl_object(formats::Shape::box({a.size[0], a.size[1], a.size[2]}, formats::Pose::Identity()),
                                        formats::pose_from_xyzrpy(a.pose));
    const auto ob = oracles::fcl_object(formats::Shape::box({b.size[0], b.size[1], b.size[2]}, formats::Pose::Identity()), P);
    fcl::DistanceRequestd req;
    fcl::DistanceResultd res;
    fcl::distance(oa.get(), ob.get(), req, res);
    // Only clear cases count: apart by more than 1 mm, or overlapping.
    if (res.min_distance > 1e-3 && ours) ++disagree;
    if (res.min_distance <= 0 && !ours) ++disagree;
  }
  EXPECT_EQ(disagree, 0);
}

}  // namespace
}  // namespace teamgrasp

namespace teamgrasp {
namespace {

TEST(PlanCommand, PlansUnderChangesValidateAgainstTheProblemPlusThem) {
  // `plan --changes FILE --obstacle ...`: the plan file records the changes,
  // and validate checks the plan against the problem plus them (and refuses
  // it once a box is put where one of its robots stands).
  const std::string dir = test::make_temp_dir("online_cli");
  const std::string problem = test::source_path("examples/tree/problem.json");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  int planned = 0;
  for (int k = 0; k < 6; ++k) {
    nlohmann::json changes = {{"obstacles", nlohmann::json::array()}};
    for (int b = 0; b < 3; ++b)
      changes["obstacles"].push_back({{"size", {0.1, 0.15, 0.3}}, {"pose", {u(rng), u(rng), 0.15, 0, 0, u(rng)}}});
    test::write_text(dir + "/changes.json", changes.dump());
    const auto r = test::run_cli("plan " + coarse_tree_cache() + " -o " + dir + "/plan.json --algorithm exact --changes " +
                                 dir + "/changes.json --obstacle 0.05 0.05 0.05 0 0 1.5 0 0 0");
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.output;
    const auto plan = test::read_json(dir + "/plan.json");
    ASSERT_EQ(plan["changes"]["obstacles"].size(), 4u);
    if (r.exit_code == 1) {
      EXPECT_EQ(plan["status"], "infeasible") << r.output;
      continue;
    }
    ++planned;
    const auto v = test::run_cli("validate " + problem + " " + dir + "/plan.json");
    EXPECT_EQ(v.exit_code, 0) << v.output;
    // A box on the first input's base: the same plan is now invalid.
    auto bad = plan;
    const auto& base = plan["operations"][0]["inputs"][0]["base"];
    bad["changes"]["obstacles"].push_back({{"size", {0.3, 0.3, 0.3}}, {"pose", {base[0], base[1], 0.1, 0, 0, 0}}});
    test::write_text(dir + "/bad.json", bad.dump());
    const auto w = test::run_cli("validate " + problem + " " + dir + "/bad.json");
    EXPECT_EQ(w.exit_code, 1) << w.output;
    EXPECT_NE(w.output.find("hits an obstacle"), std::string::npos) << w.output;
  }
  EXPECT_GT(planned, 0);
  // Bad changes: exit 2 naming the file and the pointer, or the option.
  test::write_text(dir + "/bad_changes.json", R"({"obstacles": [{"size": [0, 1, 1], "pose": [0, 0, 0, 0, 0, 0]}]})");
  auto r = test::run_cli("plan " + coarse_tree_cache() + " -o " + dir + "/x.json --changes " + dir + "/bad_changes.json");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/obstacles/0/size/0"), std::string::npos) << r.output;
  r = test::run_cli("plan " + coarse_tree_cache() + " -o " + dir + "/x.json --exclude nonsense");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::run_cli("plan " + coarse_tree_cache() + " -o " + dir + "/x.json --unavailable youbot_7");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("youbot_7"), std::string::npos) << r.output;
  // An unavailable robot in the plan file: validate knows it is not in the team.
  r = test::run_cli("plan " + coarse_tree_cache() + " -o " + dir + "/u.json --exclude join_A/bar_0=0 --unavailable youbot_2");
  if (r.exit_code == 0) {
    EXPECT_EQ(test::run_cli("validate " + problem + " " + dir + "/u.json").exit_code, 0);
    auto plan = test::read_json(dir + "/u.json");
    plan["changes"]["unavailable"] = nlohmann::json::array();
    test::write_text(dir + "/u2.json", plan.dump());
    EXPECT_EQ(test::run_cli("validate " + problem + " " + dir + "/u2.json").exit_code, 1);
  } else {
    EXPECT_EQ(r.exit_code, 1) << r.output;
  }
}

}  // namespace
}  // namespace teamgrasp

namespace teamgrasp {
namespace {

bool fs_exists(const std::string& p) { return std::ifstream(p).good(); }

TEST(PlanFileConsistency, ValidateRefusesSelfInconsistentPlans) {
  // A valid plan of the tree (one regrasp), then one change at a time: a
  // status outside the vocabulary or against the plan's content and the
  // regrasp steps missing are malformed (exit 2, naming the pointer); the
  // rest are plans that contradict themselves or the model (exit 1, named).
  const std::string dir = test::make_temp_dir("plan_consistency");
  const std::string problem = test::source_path("examples/tree/problem.json");
  const auto made = test::run_cli("plan " + coarse_tree_cache() + " -o " + dir + "/plan.json --algorithm exact");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  ASSERT_EQ(test::run_cli("validate " + problem + " " + dir + "/plan.json").exit_code, 0);
  const nlohmann::json good = test::read_json(dir + "/plan.json");
  ASSERT_EQ(good["regrasps"], 1);
  ASSERT_EQ(good["regrasp_steps"].size(), 1u);
  struct Case {
    std::string name;
    int exit_code;
    std::string expect;
    std::function<void(nlohmann::json&)> change;
  };
  const std::vector<Case> cases = {
      {"status_great", 2, "/status", [](nlohmann::json& p) { p["status"] = "great"; }},
      {"status_infeasible_with_plan", 2, "/status", [](nlohmann::json& p) { p["status"] = "infeasible"; }},
      {"regrasp_steps_removed", 2, "regrasp_steps", [](nlohmann::json& p) { p.erase("regrasp_steps"); }},
      {"regrasp_steps_emptied", 1, "no entry for", [](nlohmann::json& p) { p["regrasp_steps"] = nlohmann::json::array(); }},
      {"regrasp_step_wrong_grasp", 1, "regrasp_steps", [](nlohmann::json& p) { p["regrasp_steps"][0]["to_grasp"] = 123456789; }},
      {"regrasp_for_a_transfer", 1, "is no regrasp of this plan",
       [](nlohmann::json& p) {
         auto extra = p["regrasp_steps"][0];
         extra["assembly"] = p["transfers"][0]["assembly"];
         extra["from_operation"] = p["transfers"][0]["from_operation"];
         extra["to_operation"] = p["transfers"][0]["to_operation"];
         p["regrasp_steps"].push_back(extra);
       }},
      {"unknown_joint", 1, "not a joint", [](nlohmann::json& p) { p["operations"][0]["inputs"][0]["joints"]["no_such_joint"] = 0.1; }},
      {"finger_joint", 1, "a finger joint",
       [](nlohmann::json& p) { p["operations"][0]["inputs"][0]["joints"]["gripper_finger_joint_l"] = 0.01; }},
      {"width_not_opening", 1, "differ", [](nlohmann::json& p) {
         auto& in = p["operations"][0]["inputs"][0];
         in["width"] = in["opening"].get<double>() + 0.004;
       }},
      {"input_twice", 1, "is labelled",
       [](nlohmann::json& p) {
         auto& ins = p["operations"][1]["inputs"];
         ins[1]["input"] = ins[0]["input"];
       }},
  };
  // A plan asking for 10,000 regrasp pictures: render refuses it up front.
  {
    nlohmann::json p = good;
    auto& steps = p["regrasp_steps"][0]["steps"];
    ASSERT_FALSE(steps.empty());
    const auto one = steps[0];
    while (steps.size() < 10000) steps.push_back(one);
    test::write_text(dir + "/many.json", p.dump());
    const auto r = test::run_cli("render " + problem + " " + dir + "/many.json -o " + dir + "/pictures");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("10004 pictures"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("/regrasp_steps"), std::string::npos) << r.output;
    EXPECT_FALSE(fs_exists(dir + "/pictures/overview.png"));
  }
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    nlohmann::json p = good;
    c.change(p);
    const std::string path = dir + "/" + c.name + ".json";
    test::write_text(path, p.dump(2));
    const auto r = test::run_cli("validate " + problem + " " + path);
    EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace teamgrasp
