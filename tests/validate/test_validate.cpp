// The team end to end: the tree example (availability decides the optimum),
// the mixed-team chair, and validate rejecting hand-edited plans that break
// the team rules, each with its message. The validator is called as a
// library and through the CLI.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "formats/error.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "precompute/chair_cache.hpp"
#include "testutil.hpp"
#include "validate/validate.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;
using teamgrasp::test::source_path;

namespace {

// The tree example with `count` robots (the model path made absolute so the
// copy can live in a temporary folder), and its coarse cache.
struct Tree {
  std::string dir, problem, cache;
};

Tree make_tree(int count) {
  Tree t;
  t.dir = teamgrasp::test::make_temp_dir("tree" + std::to_string(count));
  auto j = teamgrasp::test::read_json(source_path("examples/tree/problem.json"));
  j["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  j["robots"]["count"] = count;
  t.problem = t.dir + "/problem.json";
  t.cache = t.dir + "/tree.tgc";
  teamgrasp::test::write_text(t.problem, j.dump(2));
  const auto r = run_cli("precompute " + t.problem + " -o " + t.cache + " --resolution coarse --seed 1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return t;
}

nlohmann::json plan_json(const std::string& cache, const std::string& out, const std::string& alg) {
  const auto r = run_cli("plan " + cache + " -o " + out + " --algorithm " + alg + " --time-limit 60");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return teamgrasp::test::read_json(out);
}

// Violations of a (hand-edited) plan, through the library.
std::vector<std::string> violations(const std::string& problem, const nlohmann::json& plan, const std::string& dir) {
  const std::string p = dir + "/edited.json";
  teamgrasp::test::write_text(p, plan.dump());
  const auto pb = teamgrasp::formats::load_problem(problem);
  const auto rep = teamgrasp::validate::validate_plan(pb, teamgrasp::formats::read_plan(p));
  EXPECT_EQ(rep.valid, rep.violations.empty());
  return rep.violations;
}

bool mentions(const std::vector<std::string>& v, const std::string& what) {
  for (const auto& s : v)
    if (s.find(what) != std::string::npos) return true;
  return false;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

TEST(TreeExample, ThreeRobotsProveOneRegraspFourNone) {
  const Tree t3 = make_tree(3);
  for (const char* alg : {"exact", "naive", "portfolio", "anytime", "all-regrasps"}) {
    const auto j = plan_json(t3.cache, t3.dir + "/plan.json", alg);
    if (std::string(alg) != "anytime" && std::string(alg) != "all-regrasps") {
      EXPECT_EQ(j["status"], "optimal") << alg;
      EXPECT_EQ(j["regrasps"], 1) << alg;
      // The transfer kept is B's, which needs no waiting robot.
      ASSERT_EQ(j["transfers"].size(), 1u) << alg;
      EXPECT_EQ(j["transfers"][0]["assembly"], "B") << alg;
    }
    const auto v = run_cli("validate " + t3.problem + " " + t3.dir + "/plan.json");
    EXPECT_EQ(v.exit_code, 0) << alg << "\n" << v.output;
  }
  const Tree t4 = make_tree(4);
  const auto j = plan_json(t4.cache, t4.dir + "/plan.json", "exact");
  EXPECT_EQ(j["status"], "optimal");
  EXPECT_EQ(j["regrasps"], 0);
  // A's robot waits through join_B, holding A.
  bool waits = false;
  for (const auto& c : j["carrying"])
    if (c["assembly"] == "A") {
      EXPECT_EQ(c["through"], nlohmann::json::array({"join_B"}));
      waits = true;
    }
  EXPECT_TRUE(waits) << j["carrying"].dump();
  EXPECT_EQ(run_cli("validate " + t4.problem + " " + t4.dir + "/plan.json").exit_code, 0);
  // The CLI prints who carries what.
  const auto r = run_cli("plan " + t4.cache + " -o " + t4.dir + "/p2.json --algorithm exact");
  EXPECT_NE(r.output.find("holds A from join_A to join_A_B, waiting through join_B"), std::string::npos) << r.output;
}

TEST(Validate, RejectsPlansThatBreakTheTeam) {
  const Tree t = make_tree(4);
  const auto good = plan_json(t.cache, t.dir + "/plan.json", "exact");
  ASSERT_EQ(good["regrasps"], 0);
  EXPECT_TRUE(violations(t.problem, good, t.dir).empty());
  // A's carrier and the operation it waits through.
  int carrier = -1;
  for (const auto& c : good["carrying"])
    if (c["assembly"] == "A") carrier = c["robot"];
  ASSERT_GE(carrier, 0);
  const auto& ops = good["operations"];
  ASSERT_EQ(ops[1]["name"], "join_B");

  {  // The carrier takes an input of join_B.
    auto j = good;
    // Give join_B's first input to the carrier (and its previous robot nothing).
    j["operations"][1]["inputs"][0]["robot"] = carrier;
    j["operations"][1]["inputs"][0]["robot_name"] = "youbot_" + std::to_string(carrier);
    const auto v = violations(t.problem, j, t.dir);
    EXPECT_TRUE(mentions(v, "carries A from join_A to join_A_B but holds bar_2 in join_B")) << join(v);
  }
  {  // A transfer that changes robot.
    auto j = good;
    int other = -1;
    for (int r = 0; r < 4; ++r) {
      bool used = false;
      for (const auto& in : j["operations"][2]["inputs"]) used = used || in["robot"] == r;
      if (!used) other = r;
    }
    ASSERT_GE(other, 0);
    for (auto& in : j["operations"][2]["inputs"])
      if (in["input"] == "A") {
        in["robot"] = other;
        in["robot_name"] = "youbot_" + std::to_string(other);
      }
    const auto v = violations(t.problem, j, t.dir);
    EXPECT_TRUE(mentions(v, "transfer join_A/bar_") && mentions(v, "the robot changes")) << join(v);
  }
  {  // The carrying list leaves out A's waiting robot.
    auto j = good;
    nlohmann::json kept = nlohmann::json::array();
    for (const auto& c : j["carrying"])
      if (c["assembly"] != "A") kept.push_back(c);
    j["carrying"] = kept;
    const auto v = violations(t.problem, j, t.dir);
    EXPECT_TRUE(mentions(v, "does not say that youbot_" + std::to_string(carrier) + " holds its assembly from join_A"))
        << join(v);
  }
  {  // A transfer listed twice, to claim fewer regrasps.
    const Tree t3 = make_tree(3);
    auto j = plan_json(t3.cache, t3.dir + "/plan.json", "exact");
    ASSERT_EQ(j["regrasps"], 1);
    j["transfers"].push_back(j["transfers"][0]);
    j["carrying"].push_back(j["carrying"][0]);
    j["regrasps"] = 0;
    const auto v = violations(t3.problem, j, t3.dir);
    EXPECT_TRUE(mentions(v, "listed twice")) << join(v);
    EXPECT_TRUE(mentions(v, "the plan counts 0 regrasps, its transfers leave 1")) << join(v);
  }
  {  // A transfer whose own fields name another robot; a carrying entry through the wrong operations.
    auto j = good;
    j["transfers"][0]["robot_name"] = "youbot_9";
    j["carrying"][0]["through"] = nlohmann::json::array({"join_A_B"});
    const auto v = violations(t.problem, j, t.dir);
    EXPECT_TRUE(mentions(v, "its robot, part or grasp fields")) << join(v);
    EXPECT_TRUE(mentions(v, "is not what a transfer of the plan implies")) << join(v);
  }
  {  // A robot index past 32 bits is an error, not a wrapped index.
    auto j = good;
    j["operations"][0]["inputs"][0]["robot"] = std::int64_t{1} << 40;
    teamgrasp::test::write_text(t.dir + "/huge.json", j.dump());
    const auto r = run_cli("validate " + t.problem + " " + t.dir + "/huge.json");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("/operations/0/inputs/0/robot: integer out of range"), std::string::npos) << r.output;
  }
  {  // A robot outside the team.
    auto j = good;
    j["operations"][0]["inputs"][0]["robot"] = 7;
    const auto v = violations(t.problem, j, t.dir);
    EXPECT_TRUE(mentions(v, "robot index 7 outside the team")) << join(v);
  }
  // Through the CLI: exit 1 and the message.
  auto j = good;
  j["operations"][1]["inputs"][0]["robot"] = carrier;
  teamgrasp::test::write_text(t.dir + "/bad.json", j.dump());
  const auto r = run_cli("validate " + t.problem + " " + t.dir + "/bad.json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("between them"), std::string::npos) << r.output;
}

TEST(MixedTeam, PlansAndValidatesWithEveryAlgorithm) {
  const std::string problem = source_path("examples/chair_mixed/problem.json");
  const std::string dir = teamgrasp::test::make_temp_dir("mixed");
  for (const char* alg : {"exact", "naive", "portfolio", "anytime", "all-regrasps"}) {
    const auto j = plan_json(teamgrasp::test::coarse_chair_mixed_cache(), dir + "/plan.json", alg);
    ASSERT_TRUE(j.contains("operations")) << alg;
    if (std::string(alg) == "exact" || std::string(alg) == "naive") {
      EXPECT_EQ(j["status"], "optimal") << alg;
      EXPECT_EQ(j["regrasps"], 0) << alg;
    }
    // The sides, the seat and the assemblies are held by long-stroke robots.
    for (const auto& op : j["operations"])
      for (const auto& in : op["inputs"]) {
        const std::string name = in["input"];
        if (name.rfind("screw", 0) != 0 && name != "back") {
          EXPECT_EQ(in["robot_type"], "youbot_long") << alg << " " << name;
        }
        EXPECT_EQ(in["robot_name"].get<std::string>().rfind(in["robot_type"].get<std::string>() + "_", 0), 0u);
      }
    const auto v = run_cli("validate " + problem + " " + dir + "/plan.json");
    EXPECT_EQ(v.exit_code, 0) << alg << "\n" << v.output;
  }
}

TEST(Validate, RejectsTypeAndPayloadViolationsInTheMixedTeam) {
  const std::string problem = source_path("examples/chair_mixed/problem.json");
  const std::string dir = teamgrasp::test::make_temp_dir("mixed-tamper");
  const auto good = plan_json(teamgrasp::test::coarse_chair_mixed_cache(), dir + "/plan.json", "exact");
  ASSERT_EQ(good["regrasps"], 0);
  EXPECT_TRUE(violations(problem, good, dir).empty());
  // A standard robot (team index 2 or 3) not used in seat_to_A1.
  auto free_std = [](const nlohmann::json& op) {
    for (int r : {2, 3}) {
      bool used = false;
      for (const auto& in : op["inputs"]) used = used || in["robot"] == r;
      if (!used) return r;
    }
    return -1;
  };
  {  // The seat given to a standard robot: payload (and gripper) exceeded.
    auto j = good;
    auto& op = j["operations"][1];
    const int r = free_std(op);
    ASSERT_GE(r, 0);
    for (auto& in : op["inputs"])
      if (in["input"] == "seat") {
        in["robot"] = r;
        in["robot_type"] = "youbot_std";
        in["robot_name"] = "youbot_std_" + std::to_string(r - 2);
      }
    const auto v = violations(problem, j, dir);
    EXPECT_TRUE(mentions(v, "seat_to_A1/seat: the input weighs 1.2 kg, over the payload of youbot_std_")) << join(v);
  }
  {  // A1 taken over by a standard robot in its consumer: the transfer changes robot and type.
    auto j = good;
    auto& op = j["operations"][1];
    const int r = free_std(op);
    for (auto& in : op["inputs"])
      if (in["input"] == "A1") {
        in["robot"] = r;
        in["robot_type"] = "youbot_std";
        in["robot_name"] = "youbot_std_" + std::to_string(r - 2);
      }
    const auto v = violations(problem, j, dir);
    EXPECT_TRUE(mentions(v, "the robot changes")) << join(v);
    EXPECT_TRUE(mentions(v, "the robot type changes")) << join(v);
  }
  {  // The plan says a type that the team index does not have.
    auto j = good;
    j["operations"][0]["inputs"][0]["robot_type"] = "youbot_std";
    const auto v = violations(problem, j, dir);
    EXPECT_TRUE(mentions(v, "of type \"youbot_long\"")) << join(v);
  }
}

TEST(Validate, OldPlanVersionIsRefusedWithAHint) {
  const std::string dir = teamgrasp::test::make_temp_dir("oldplan");
  auto j = plan_json(teamgrasp::test::coarse_chair_cache(), dir + "/plan.json", "exact");
  j["version"] = 1;
  teamgrasp::test::write_text(dir + "/old.json", j.dump());
  const auto r = run_cli("validate " + source_path("examples/chair/problem.json") + " " + dir + "/old.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/version"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("plan again"), std::string::npos) << r.output;
}

// The plan's seed is read back whatever the writer wrote: a --seed of 2^63 or
// more too (it was refused as out of range), and a negative one is refused.
TEST(PlanFile, SeedsAtAndAbove2To63ReadBack) {
  const std::string dir = teamgrasp::test::make_temp_dir("seedplan");
  auto j = plan_json(teamgrasp::test::coarse_chair_cache(), dir + "/plan.json", "exact");
  j["seed"] = 18446744073709551615ull;
  teamgrasp::test::write_text(dir + "/big.json", j.dump());
  EXPECT_EQ(teamgrasp::formats::read_plan(dir + "/big.json").seed, 18446744073709551615ull);
  j["seed"] = -1;
  teamgrasp::test::write_text(dir + "/negative.json", j.dump());
  try {
    teamgrasp::formats::read_plan(dir + "/negative.json");
    ADD_FAILURE() << "a negative seed was read";
  } catch (const teamgrasp::formats::InputError& e) {
    EXPECT_EQ(e.pointer(), "/seed");
  }
}

TEST(Export, MiniZincCarriesTheTeam) {
  const Tree t = make_tree(3);
  const std::string dir = t.dir + "/mzn";
  const auto r = run_cli("export --minizinc " + t.cache + " " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir + "/teamgrasp.mzn");
  const std::string model((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // join_B counts its three inputs' types and A's carrier, w[1]: the type of
  // the source A's transfer keeps (0, counted nowhere, when A is regrasped).
  EXPECT_NE(model.find("global_cardinality_low_up([y[3], y[4], y[5], w[1]], [r | r in 1..NT], [0 | r in 1..NT], team);  "
                       "% robots at join_B"),
            std::string::npos)
      << model;
  EXPECT_NE(model.find("constraint w[1] = [0, y[1], y[2]][t[1] + 1];"), std::string::npos) << model;
  // A transfer: tables over (source key, kept key, kept) and (consumer key, kept key).
  EXPECT_NE(model.find("constraint transfer(g[1], g[6], h[1], keep[1], S1, C1);"), std::string::npos) << model;
  if (std::system("command -v minizinc > /dev/null 2>&1") != 0) GTEST_SKIP() << "minizinc is not installed";
  const std::string out = t.dir + "/mzn.out";
  ASSERT_EQ(std::system(("minizinc --solver gecode " + dir + "/teamgrasp.mzn " + dir + "/teamgrasp.dzn > " + out + " 2>&1").c_str()), 0);
  std::ifstream res(out);
  const std::string text((std::istreambuf_iterator<char>(res)), std::istreambuf_iterator<char>());
  // The last solution printed before "==========" (the proven optimum).
  const auto proven = text.find("==========");
  ASSERT_NE(proven, std::string::npos) << text;
  const auto last = text.rfind("regrasps=", proven);
  ASSERT_NE(last, std::string::npos) << text;
  EXPECT_EQ(text.substr(last, text.find('\n', last) - last), "regrasps=1") << text;
}

TEST(Chair, SingleTypeOptimumUnchanged) {
  const std::string dir = teamgrasp::test::make_temp_dir("chair-opt");
  const auto j = plan_json(teamgrasp::test::coarse_chair_cache(), dir + "/plan.json", "exact");
  EXPECT_EQ(j["status"], "optimal");
  EXPECT_EQ(j["regrasps"], 0);
  EXPECT_EQ(j["robots"].size(), 4u);
  EXPECT_EQ(j["robots"][0]["name"], "youbot_0");
}

}  // namespace
