// A problem of 3,000 variables (more than the 2,048 the dense pair-table
// index of earlier versions allowed) through check, precompute, inspect,
// plan and validate at the coarse resolution: the block index by operation
// and the raised limits (formats/README.md, "Limits").
#include <gtest/gtest.h>

#include <filesystem>

#include "testutil.hpp"

using namespace teamgrasp::test;

namespace {

// "bar_12" (appended: GCC 12 warns of an overlap in the inlined
// `"bar_" + std::to_string(i)` that there is not).
std::string numbered(const char* stem, long i) {
  std::string s(stem);
  s += std::to_string(i);
  return s;
}

// 1,501 bars (0.3 m) joined pairwise into a balanced binary tree of 1,500
// operations of two inputs each, built depth first (each output is consumed
// soon after it is made, so that at most about log2(1501) carriers wait at
// once): 3,000 variables, 1,499 possible transfers. Every operation happens
// at one station, the joint at the world origin; 16 robots.
struct TreeWriter {
  nlohmann::json pb;
  int bars = 0, ops = 0;
  struct Piece {
    std::string name;
    double length;
  };
  Piece build(int leaves) {
    if (leaves == 1) {
      const std::string name = numbered("bar_", bars++);
      pb["parts"].push_back({{"name", name}, {"mass", 0.3}, {"boxes", {{{"size", {0.30, 0.04, 0.04}}, {"pose", {0.15, 0, 0, 0, 0, 0}}}}}});
      return {name, 0.30};
    }
    const Piece a = build(leaves / 2), b = build(leaves - leaves / 2);
    const std::string out = numbered("A", ++ops);
    pb["operations"].push_back({{"name", numbered("op", ops)},
                                {"pose", {-a.length, 0, 0.35, 0, 0, 0}},
                                {"inputs", {a.name, b.name}},
                                {"output", out},
                                {"part_poses", {{a.name, {0, 0, 0, 0, 0, 0}}, {b.name, {a.length, 0, 0, 0, 0, 0}}}}});
    return {out, a.length + b.length};
  }
};

std::string write_balanced_tree(const std::string& dir, int leaves) {
  TreeWriter w;
  auto& pb = w.pb;
  pb["name"] = "balanced tree of bars";
  pb["units"] = "m";
  pb["robots"] = {{"model", source_path("examples/robots/youbot/youbot.urdf")},
                  {"count", 16},
                  {"base", {{"type", "planar"}, {"link", "base_footprint"}}},
                  {"arm", {{"root", "arm_link_0"}, {"tip", "gripper_palm_link"}}},
                  {"gripper",
                   {{"force", nullptr},
                    {"tool_frame", {0, 0, 0.08, 0, 0, 0}},
                    {"opening", {0.005, 0.065}},
                    {"finger_joints", {"gripper_finger_joint_l", "gripper_finger_joint_r"}}}}};
  pb["parts"] = nlohmann::json::array();
  pb["operations"] = nlohmann::json::array();
  w.build(leaves);
  pb["environment"] = {{"floor", true}};
  const std::string path = dir + "/problem.json";
  write_text(path, pb.dump());
  return path;
}

}  // namespace

TEST(LongSequence, ThreeThousandVariablesPlanToAProvenOptimum) {
  const std::string dir = make_temp_dir("long");
  const std::string p = write_balanced_tree(dir, 1501);
  auto r = run_cli("check " + p);
  ASSERT_EQ(r.exit_code, 0) << r.output.substr(0, 2000);
  EXPECT_NE(r.output.find("variables   3000"), std::string::npos) << r.output.substr(0, 2000);
  const std::string cache = dir + "/tree.tgc";
  r = run_cli("precompute " + p + " -o " + cache + " --resolution coarse --cap 12 --skip-regrasp -q");
  ASSERT_EQ(r.exit_code, 0) << r.output.substr(r.output.size() > 3000 ? r.output.size() - 3000 : 0);
  r = run_cli("inspect " + cache);
  ASSERT_EQ(r.exit_code, 0) << r.output.substr(0, 2000);
  const std::string plan = dir + "/plan.json";
  r = run_cli("plan " + cache + " -o " + plan + " --algorithm exact --time-limit 120");
  ASSERT_EQ(r.exit_code, 0) << r.output.substr(0, 2000);
  EXPECT_NE(r.output.find("status     optimal"), std::string::npos) << r.output.substr(0, 2000);
  const auto j = read_json(plan);
  EXPECT_EQ(j["status"], "optimal");
  EXPECT_EQ(j["operations"].size(), 1500u);
  r = run_cli("validate " + p + " " + plan);
  EXPECT_EQ(r.exit_code, 0) << r.output.substr(0, 3000);
}
