// The motion stage (motion/) against the independent check (validate/motions.hpp):
// the chair's motions validate; hand-edited motions through an obstacle, into
// another robot or two robots moving at once are rejected; a box dropped into
// the cell is gone round; a walled-in robot gives a clear result; the same seed
// gives the same motions at 1 and 2 threads; the file round-trips and an older
// version is refused with a clear message; the CLI's exit codes.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <map>

#include "formats/error.hpp"
#include "formats/input_hash.hpp"
#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "motion/move.hpp"
#include "motion/timeline.hpp"
#include "precompute/chair_cache.hpp"
#include "testutil.hpp"
#include "validate/motions.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;
using teamgrasp::test::source_path;
namespace formats = teamgrasp::formats;
namespace motion = teamgrasp::motion;
namespace validate = teamgrasp::validate;

namespace {

const std::string kChair = source_path("examples/chair/problem.json");

// The coarse chair's exact plan, made once, with optional obstacle boxes (`extra` options).
std::string chair_plan(const std::string& dir, const std::string& name, const std::string& extra = "") {
  const std::string out = dir + "/" + name;
  const auto r = run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o " + out + " --algorithm exact " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

struct Fixture {
  std::string dir = teamgrasp::test::make_temp_dir("motion");
  formats::Problem pb = formats::load_problem(kChair);
  std::string plan_path = chair_plan(dir, "plan.json");
  formats::PlanFile plan = formats::read_plan(plan_path);
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

const formats::MotionsFile& chair_motions() {
  static const formats::MotionsFile m = [] {
    motion::MotionOptions opt;
    opt.threads = 2;
    return motion::plan_motions(fixture().pb, fixture().plan, opt);
  }();
  return m;
}

bool mentions(const std::vector<std::string>& v, const std::string& what) {
  for (const auto& s : v)
    if (s.find(what) != std::string::npos) return true;
  return false;
}

std::string all(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

// The file's JSON without the wall times (planning_s), for comparisons.
nlohmann::json without_times(const formats::MotionsFile& m) {
  auto j = nlohmann::json::parse(formats::motions_to_json(m));
  j.erase("planning_s");
  j.erase("plan");
  for (auto& s : j["segments"]) s.erase("planning_s");
  return j;
}

}  // namespace

TEST(Motion, ChairMotionsValidate) {
  const auto& m = chair_motions();
  ASSERT_EQ(m.status, "complete") << (m.failures.empty() ? "" : m.failures[0].reason);
  EXPECT_TRUE(m.failures.empty());
  EXPECT_GT(m.makespan_s, 0);
  EXPECT_EQ(m.robots.size(), 4u);
  // Each robot comes from home and goes home; inputs are brought one robot at a time.
  std::map<std::string, int> kinds;
  for (const auto& s : m.segments) ++kinds[s.kind];
  EXPECT_EQ(kinds["approach"], 8);  // the chair's ten inputs less the two carried on
  EXPECT_EQ(kinds["carry"], 2);
  EXPECT_EQ(kinds["retreat"], kinds["open"]);
  for (std::size_t k = 1; k < m.segments.size(); ++k) EXPECT_GE(m.segments[k].t_start, m.segments[k - 1].t_end - 1e-9);
  const auto rep = validate::validate_motions(fixture().pb, fixture().plan, m);
  EXPECT_TRUE(rep.valid) << all(rep.violations);
  EXPECT_GT(rep.poses, 1000u);
  EXPECT_GE(rep.min_clearance, 0);
}

TEST(Motion, SameSeedSameMotionsAtAnyThreadCount) {
  motion::MotionOptions one;
  one.threads = 1;
  const auto a = motion::plan_motions(fixture().pb, fixture().plan, one);
  EXPECT_EQ(without_times(a), without_times(chair_motions()));  // chair_motions ran at 2 threads
  motion::MotionOptions other = one;
  other.seed = 7;
  const auto b = motion::plan_motions(fixture().pb, fixture().plan, other);
  EXPECT_EQ(b.status, "complete");
  EXPECT_EQ(b.seed, 7u);
}

TEST(Motion, PathThroughAnotherRobotIsRejected) {
  formats::MotionsFile m = chair_motions();
  // A retreat whose middle passes through the base of a robot standing at its operation.
  std::size_t k = 0;
  while (k < m.segments.size() && m.segments[k].kind != "retreat") ++k;
  ASSERT_LT(k, m.segments.size());
  auto& seg = m.segments[k];
  // Where another robot stands now: the end of its last segment before this one.
  std::string other;
  formats::MotionWaypoint stand;
  for (std::size_t j = 0; j < k; ++j)
    if (m.segments[j].robot != seg.robot && m.segments[j].kind == "approach") {
      other = m.segments[j].robot;
      stand = m.segments[j].waypoints.back();
    }
  ASSERT_FALSE(other.empty());
  formats::MotionWaypoint mid = seg.waypoints.front();
  mid.base[0] = stand.base[0];
  mid.base[1] = stand.base[1];
  mid.t = 0.5 * (seg.waypoints.front().t + seg.waypoints[1].t);
  seg.waypoints.insert(seg.waypoints.begin() + 1, mid);
  const auto rep = validate::validate_motions(fixture().pb, fixture().plan, m);
  EXPECT_FALSE(rep.valid);
  EXPECT_TRUE(mentions(rep.violations, "segment " + std::to_string(k))) << all(rep.violations);
}

TEST(Motion, TwoRobotsMovingAtOnceAreRejected) {
  formats::MotionsFile m = chair_motions();
  ASSERT_GT(m.segments.size(), 3u);
  auto& s = m.segments[3];  // starts before segment 2 ends
  const double shift = 0.5 * (m.segments[2].t_end - m.segments[2].t_start) + 1e-3;
  s.t_start -= shift;
  for (auto& w : s.waypoints) w.t -= shift;
  const auto rep = validate::validate_motions(fixture().pb, fixture().plan, m);
  EXPECT_FALSE(rep.valid);
  EXPECT_TRUE(mentions(rep.violations, "two robots would move at once")) << all(rep.violations);
}

TEST(Motion, TooFastAndOutOfLimitsAreRejected) {
  formats::MotionsFile m = chair_motions();
  auto& seg = m.segments[0];  // a "prepare": the arm moves at home
  ASSERT_EQ(seg.kind, "prepare");
  seg.waypoints.back().t = seg.waypoints.front().t + 1e-3;  // the arm's move in a millisecond
  seg.t_end = seg.waypoints.back().t;
  auto rep = validate::validate_motions(fixture().pb, fixture().plan, m);
  EXPECT_TRUE(mentions(rep.violations, "faster than its")) << all(rep.violations);
  formats::MotionsFile n = chair_motions();
  n.segments[0].waypoints.back().joints[1] = 3.0;  // arm_joint_2's upper limit is 1.4835
  rep = validate::validate_motions(fixture().pb, fixture().plan, n);
  EXPECT_TRUE(mentions(rep.violations, "joints outside their limits")) << all(rep.violations);
}

TEST(Motion, BoxDroppedIntoTheCellIsGoneRound) {
  auto& f = fixture();
  // Across the first approach's straight line (home to the first station).
  const auto& first = chair_motions().segments[1];
  ASSERT_EQ(first.kind, "approach");
  const double x = 0.5 * (first.waypoints.front().base[0] + first.waypoints.back().base[0]);
  const double y = 0.5 * (first.waypoints.front().base[1] + first.waypoints.back().base[1]);
  const std::string box = "--obstacle 0.3 0.3 1.0 " + std::to_string(x) + " " + std::to_string(y) + " 0.5 0 0 0";
  const auto plan = formats::read_plan(chair_plan(f.dir, "plan-box.json", box));
  ASSERT_EQ(plan.changes.obstacles.size(), 1u);
  // The motions made without the box cross it.
  const auto old = validate::validate_motions(f.pb, plan, chair_motions());
  EXPECT_FALSE(old.valid);
  EXPECT_TRUE(mentions(old.violations, "touches the environment")) << all(old.violations);
  // Planned with it, they go round it.
  const auto m = motion::plan_motions(f.pb, plan, {});
  ASSERT_EQ(m.status, "complete");
  const auto rep = validate::validate_motions(f.pb, plan, m);
  EXPECT_TRUE(rep.valid) << all(rep.violations);
}

TEST(Motion, WalledInRobotGivesAClearResult) {
  auto& f = fixture();
  // Four walls round the home of the first robot of the first operation (homes: formats/README.md).
  const auto& home = chair_motions().robots[0].home;
  std::string walls;
  const double x = home[0], y = home[1];
  for (const auto& [dx, dy, sx, sy] : std::vector<std::array<double, 4>>{{0.6, 0, 0.1, 1.4}, {-0.6, 0, 0.1, 1.4}, {0, 0.6, 1.4, 0.1}, {0, -0.6, 1.4, 0.1}})
    walls += " --obstacle " + std::to_string(sx) + " " + std::to_string(sy) + " 1.0 " + std::to_string(x + dx) + " " +
             std::to_string(y + dy) + " 0.5 0 0 0";
  const std::string path = chair_plan(f.dir, "plan-walled.json", walls);
  motion::MotionOptions opt;
  opt.max_iterations = 300;
  const auto m = motion::plan_motions(f.pb, formats::read_plan(path), opt);
  EXPECT_EQ(m.status, "incomplete");
  ASSERT_FALSE(m.failures.empty());
  EXPECT_EQ(m.failures[0].robot, m.robots[0].name);
  EXPECT_NE(m.failures[0].reason.find("no path within 300 RRT-Connect iterations"), std::string::npos) << m.failures[0].reason;
  EXPECT_NE(m.failures[0].reason.find("obstacle box"), std::string::npos) << m.failures[0].reason;
  // The CLI: exit 1 and which robot, which move and what blocked it.
  const auto r = run_cli("motion " + kChair + " " + path + " -o " + f.dir + "/walled.json --iterations 300");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("NO PATH    " + m.robots[0].name), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(f.dir + "/walled.json"));
}

TEST(Motion, CliWritesAndValidates) {
  auto& f = fixture();
  const std::string out = f.dir + "/cli.json";
  auto r = run_cli("motion " + kChair + " " + f.plan_path + " -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("makespan"), std::string::npos);
  r = run_cli("validate " + kChair + " " + f.plan_path + " --motions " + out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("motions valid"), std::string::npos) << r.output;
  // An output path that is a device is refused before any work.
  r = run_cli("motion " + kChair + " " + f.plan_path + " -o /dev/null");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // Pictures of one transition's moves.
  const std::string frames = f.dir + "/frames";
  r = run_cli("render " + kChair + " " + f.plan_path + " --motions " + out +
              " --transition 'back_to_left_side -> seat_to_A1' --frames 3 --size 320x240 -o " + frames);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(frames)) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 3) << r.output;
  r = run_cli("render " + kChair + " " + f.plan_path + " --motions " + out + " --transition 'op9 -> op10' -o " + frames);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no move of transition"), std::string::npos) << r.output;
}

TEST(Motion, FileRoundTripsAndOldVersionsAreRefused) {
  auto& f = fixture();
  const std::string p = f.dir + "/round.json";
  formats::write_motions(p, chair_motions());
  const auto back = formats::read_motions(p);
  EXPECT_EQ(formats::motions_to_json(back), formats::motions_to_json(chair_motions()));
  {  // Every seed the writer may write is read back, 2^63 and above too.
    auto big = chair_motions();
    big.seed = 18446744073709551615ull;
    formats::write_motions(p, big);
    EXPECT_EQ(formats::read_motions(p).seed, big.seed);
  }
  formats::write_motions(p, chair_motions());
  auto j = teamgrasp::test::read_json(p);
  j["version"] = 0;
  teamgrasp::test::write_text(p, j.dump());
  try {
    formats::read_motions(p);
    FAIL() << "an old version was read";
  } catch (const formats::InputError& e) {
    EXPECT_EQ(e.pointer(), "/version");
    EXPECT_NE(std::string(e.what()).find("run teamgrasp motion again"), std::string::npos) << e.what();
  }
  j["version"] = 1;
  j["segments"][0]["robot"] = "nobody";
  teamgrasp::test::write_text(p, j.dump());
  EXPECT_THROW(formats::read_motions(p), formats::InputError);
}

namespace {

// A coarse cache and exact plan of an example, made with the commands.
std::string example_plan(const std::string& dir, const std::string& problem, const std::string& name) {
  const std::string cache = dir + "/" + name + ".tgc", plan = dir + "/" + name + "-plan.json";
  auto r = run_cli("precompute " + problem + " -o " + cache + " --resolution coarse --seed 1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("plan " + cache + " -o " + plan + " --algorithm exact");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return plan;
}

}  // namespace

TEST(Motion, RegraspsAreSetDownAndPickedUpAgain) {
  // The tree with three robots: one regrasp, set down on a placement of its
  // regrasp graph after its producer and picked up again before its consumer.
  const std::string dir = teamgrasp::test::make_temp_dir("motion-tree");
  const std::string problem = source_path("examples/tree/problem.json");
  const auto plan = formats::read_plan(example_plan(dir, problem, "tree"));
  ASSERT_EQ(plan.regrasps, 1);
  ASSERT_EQ(plan.regrasp_steps.size(), 1u);
  ASSERT_TRUE(plan.regrasp_steps[0].feasible);
  const auto pb = formats::load_problem(problem);
  const auto m = motion::plan_motions(pb, plan, {});
  ASSERT_EQ(m.status, "complete") << (m.failures.empty() ? "" : m.failures[0].reason);
  std::map<std::string, int> kinds;
  for (const auto& s : m.segments) ++kinds[s.kind];
  EXPECT_EQ(kinds["set_down"], static_cast<int>(plan.regrasp_steps[0].steps.size()));
  EXPECT_EQ(kinds["pick_up"], kinds["set_down"]);
  EXPECT_EQ(kinds["close"], kinds["set_down"]);
  const auto rep = validate::validate_motions(pb, plan, m);
  EXPECT_TRUE(rep.valid) << all(rep.violations);
  // A --cache that is not there is a bad input; a plan whose cache is gone
  // leaves the set-down's states unknown: a clear failure, not a guess.
  motion::MotionOptions opt;
  opt.cache = dir + "/no-such-cache.tgc";
  EXPECT_THROW(motion::plan_motions(pb, plan, opt), formats::InputError);
  auto moved = plan;
  moved.cache = dir + "/moved-away.tgc";
  const auto n = motion::plan_motions(pb, moved, {});
  EXPECT_EQ(n.status, "incomplete");
  ASSERT_FALSE(n.failures.empty());
  EXPECT_NE(n.failures[0].reason.find("no cache"), std::string::npos) << n.failures[0].reason;
  // An assembly let go in mid-air is refused: the set-down ends with the
  // shoulder raised (the gripper opens and leaves from there).
  formats::MotionsFile lifted = m;
  std::size_t k = 0;
  while (k < lifted.segments.size() && lifted.segments[k].kind != "set_down") ++k;
  ASSERT_LT(k + 2, lifted.segments.size());
  ASSERT_EQ(lifted.segments[k + 1].kind, "open");
  ASSERT_EQ(lifted.segments[k + 2].kind, "retreat");
  lifted.segments[k].waypoints.back().joints[1] -= 0.3;
  for (auto& w : lifted.segments[k + 1].waypoints) w.joints[1] -= 0.3;
  lifted.segments[k + 2].waypoints.front().joints[1] -= 0.3;
  const auto bad = validate::validate_motions(pb, plan, lifted);
  EXPECT_FALSE(bad.valid);
  EXPECT_TRUE(mentions(bad.violations, plan.regrasp_steps[0].assembly + " let go")) << all(bad.violations);
}

TEST(Motion, AnInfeasibleRegraspIsSaidPlainly) {
  // The cluttered chair (coarse): the plan finds no regrasp sequence for A1.
  const std::string dir = teamgrasp::test::make_temp_dir("motion-clutter");
  const std::string problem = source_path("examples/cluttered_chair/problem.json");
  const auto plan = formats::read_plan(example_plan(dir, problem, "clutter"));
  ASSERT_EQ(plan.regrasp_steps.size(), 1u);
  ASSERT_FALSE(plan.regrasp_steps[0].feasible);
  const auto m = motion::plan_motions(formats::load_problem(problem), plan, {});
  EXPECT_EQ(m.status, "incomplete");
  ASSERT_EQ(m.failures.size(), 1u);
  EXPECT_EQ(m.failures[0].kind, "pick_up");
  EXPECT_NE(m.failures[0].reason.find("no regrasp sequence"), std::string::npos) << m.failures[0].reason;
}

TEST(Motion, HomesFromTheProblemFile) {
  auto& f = fixture();
  auto j = teamgrasp::test::read_json(kChair);
  j["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  const std::string plain = f.dir + "/chair-abs.json", homed = f.dir + "/chair-home.json", bad = f.dir + "/chair-bad-home.json";
  teamgrasp::test::write_text(plain, j.dump());
  j["robots"]["home"] = {{-1, -2.5, 1.57}, {0, -2.5, 1.57}, {1, -2.5, 1.57}, {2, -2.5, 1.57}};
  teamgrasp::test::write_text(homed, j.dump());
  const auto pa = formats::load_problem(plain), ph = formats::load_problem(homed);
  // Homes change no cached value: the input hash leaves them out, so the plan still fits.
  EXPECT_EQ(formats::input_hash(pa, "x"), formats::input_hash(ph, "x"));
  const auto m = motion::plan_motions(ph, f.plan, {});
  ASSERT_EQ(m.status, "complete");
  EXPECT_EQ(m.robots[2].home[0], 1);
  EXPECT_EQ(m.robots[2].home_from, "/robots/home");
  EXPECT_TRUE(validate::validate_motions(ph, f.plan, m).valid);
  j["robots"]["home"] = {{0, 0, 0}};
  teamgrasp::test::write_text(bad, j.dump());
  try {
    formats::load_problem(bad);
    FAIL() << "one home for four robots was accepted";
  } catch (const formats::InputError& e) {
    EXPECT_EQ(e.pointer(), "/robots/home");
  }
}

TEST(Motion, ATeamOneRobotShort) {
  // The tree with four robots, one made unavailable online: the plan's team
  // has three, named by their team-wide indices; the motions move those three.
  const std::string dir = teamgrasp::test::make_temp_dir("motion-short");
  auto j = teamgrasp::test::read_json(source_path("examples/tree/problem.json"));
  j["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  j["robots"]["count"] = 4;
  const std::string problem = dir + "/tree4.json", cache = dir + "/tree4.tgc", plan_path = dir + "/plan.json";
  teamgrasp::test::write_text(problem, j.dump());
  auto r = run_cli("precompute " + problem + " -o " + cache + " --resolution coarse --seed 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("plan " + cache + " -o " + plan_path + " --algorithm exact --unavailable youbot_1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto plan = formats::read_plan(plan_path);
  const auto pb = formats::load_problem(problem);
  const auto m = motion::plan_motions(pb, plan, {});
  ASSERT_EQ(m.status, "complete") << (m.failures.empty() ? "" : m.failures[0].reason);
  for (const auto& s : m.segments) EXPECT_NE(s.robot, "youbot_1");
  const auto rep = validate::validate_motions(pb, plan, m);
  EXPECT_TRUE(rep.valid) << all(rep.violations);
}
