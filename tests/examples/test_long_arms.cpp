// Arms longer than 8 joints (tests/data/long_arms): a 9- and a 12-joint mobile
// arm go through check, the coarse precompute, the exact plan and validate; an
// arm of more joints than formats::limits::kArmJoints is refused where the
// robot is loaded (exit 2, naming the chain and the count); a root below a
// movable joint gets the suggestion of the link above it.
// scripts/asan-long-arms.sh runs these tests again with TEAMGRASP_TEST_CLI set
// to the AddressSanitizer build of the command.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "formats/input_file.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::read_file;
using teamgrasp::test::run_cli;
using teamgrasp::test::source_path;

TEST(LongArms, GeneratorReproducesTheCommittedFiles) {
  const std::string dir = teamgrasp::test::make_temp_dir("long_arms");
  const std::string cmd =
      "python3 " + source_path("tests/data/long_arms/make_long_arms.py") + " " + dir + " > " + dir + "/gen.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_file(dir + "/gen.log");
  for (const char* f : {"arm9.urdf", "arm12.urdf"})
    EXPECT_EQ(read_file(dir + "/" + f), read_file(source_path(std::string("tests/data/long_arms/") + f)))
        << f << " differs from what the generator makes";
}

class LongArm : public ::testing::TestWithParam<int> {};

TEST_P(LongArm, ChecksPrecomputesPlansAndValidates) {
  const int n = GetParam();
  const std::string dir = teamgrasp::test::make_temp_dir("long_arm");
  const std::string problem = source_path("tests/data/long_arms/problem" + std::to_string(n) + ".json");
  const auto ch = run_cli("check " + problem);
  ASSERT_EQ(ch.exit_code, 0) << ch.output;
  EXPECT_NE(ch.output.find(std::to_string(n) + " DOF"), std::string::npos) << ch.output;
  // 40 values per input: enough for a plan, and short under AddressSanitizer.
  const auto pre = run_cli("precompute " + problem + " -o " + dir + "/c.tgc --resolution coarse --cap 40 --threads 2");
  ASSERT_EQ(pre.exit_code, 0) << pre.output;
  const auto pl = run_cli("plan " + dir + "/c.tgc -o " + dir + "/plan.json --algorithm exact");
  ASSERT_EQ(pl.exit_code, 0) << pl.output;
  const auto plan = teamgrasp::test::read_json(dir + "/plan.json");
  // Every configuration of the plan carries all n joints.
  std::size_t configs = 0;
  for (const auto& op : plan.at("operations"))
    for (const auto& a : op.at("inputs")) {
      EXPECT_EQ(a.at("joints").size(), static_cast<std::size_t>(n)) << a.dump();
      ++configs;
    }
  EXPECT_EQ(configs, 4u);
  const auto va = run_cli("validate " + problem + " " + dir + "/plan.json");
  EXPECT_EQ(va.exit_code, 0) << va.output;
  EXPECT_NE(va.output.find("\nvalid\n"), std::string::npos) << va.output;
}

INSTANTIATE_TEST_SUITE_P(NineAndTwelve, LongArm, ::testing::Values(9, 12));

namespace {

// A serial chain of `joints` revolute joints (alternating yaw and pitch, 6 cm
// links) on a planar base, with a problem file that names it.
std::string write_chain_problem(const std::string& dir, int joints, const std::string& root) {
  std::string urdf = "<?xml version=\"1.0\"?>\n<robot name=\"chain" + std::to_string(joints) + "\">\n"
                     "  <link name=\"base_footprint\"/>\n  <link name=\"base_link\"/>\n"
                     "  <joint name=\"mount\" type=\"fixed\"><parent link=\"base_footprint\"/><child link=\"base_link\"/>"
                     "<origin xyz=\"0 0 0.3\"/></joint>\n";
  std::string parent = "base_link";
  for (int k = 0; k < joints; ++k) {
    const std::string child = std::string("l").append(std::to_string(k));
    urdf += "  <link name=\"" + child + "\"/>\n  <joint name=\"j" + std::to_string(k) + "\" type=\"revolute\"><parent link=\"" +
            parent + "\"/><child link=\"" + child + "\"/><origin xyz=\"0 0 0.06\"/><axis xyz=\"" +
            (k % 2 ? "0 1 0" : "0 0 1") + "\"/><limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/></joint>\n";
    parent = child;
  }
  urdf += "</robot>\n";
  teamgrasp::test::write_text(dir + "/chain.urdf", urdf);
  const std::string problem = R"({"name": "chain", "units": "m",
    "robots": {"model": "chain.urdf", "count": 1, "base": {"type": "planar", "link": "base_footprint"},
               "arm": {"root": ")" + root + R"(", "tip": ")" + parent + R"("},
               "gripper": {"force": null, "tool_frame": [0, 0, 0.05, 0, 0, 0], "opening": [0.0, 0.05]}},
    "parts": [{"name": "a", "boxes": [{"size": [0.03, 0.03, 0.03], "pose": [0, 0, 0, 0, 0, 0]}]}],
    "operations": [{"name": "hold", "pose": [0, 0, 0.5, 0, 0, 0], "inputs": ["a"], "output": "a_held",
                    "part_poses": {"a": [0, 0, 0, 0, 0, 0]}}]})";
  teamgrasp::test::write_text(dir + "/problem.json", problem);
  return dir + "/problem.json";
}

}  // namespace

TEST(LongArms, AtTheLimitLoadsAndOneMoreIsRefusedNamingTheChain) {
  const int limit = static_cast<int>(teamgrasp::formats::limits::kArmJoints);
  ASSERT_GE(limit, 16);
  const std::string dir = teamgrasp::test::make_temp_dir("chain");
  const auto at = run_cli("check " + write_chain_problem(dir, limit, "base_link"));
  EXPECT_EQ(at.exit_code, 0) << at.output;
  EXPECT_NE(at.output.find(std::to_string(limit) + " DOF"), std::string::npos) << at.output;
  const auto over = run_cli("check " + write_chain_problem(dir, limit + 1, "base_link"));
  EXPECT_EQ(over.exit_code, 2) << over.output;
  EXPECT_NE(over.output.find("the chain from \"base_link\" to \"l" + std::to_string(limit) + "\" has " +
                             std::to_string(limit + 1) + " movable joints; at most " + std::to_string(limit)),
            std::string::npos)
      << over.output;
}

TEST(LongArms, ARootBelowAMovableJointGetsTheLinkAboveItSuggested) {
  const std::string dir = teamgrasp::test::make_temp_dir("chain_root");
  const auto r = run_cli("check " + write_chain_problem(dir, 6, "l1"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("joint \"j0\" (revolute)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("set the arm root to \"base_link\""), std::string::npos) << r.output;
}
