// The chair with four 8-joint robots (examples/torso_chair): every value from
// the numeric IK after the reachability map. The coarse precompute gives the
// same cache at one and two threads, and its exact plan validates.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "testutil.hpp"

using teamgrasp::test::run_cli;

TEST(TorsoChair, SameCacheAtAnyThreadCountAndAValidPlan) {
  const std::string dir = teamgrasp::test::make_temp_dir("torso");
  const std::string problem = teamgrasp::test::source_path("examples/torso_chair/problem.json");
  const auto one = run_cli("precompute " + problem + " -o " + dir + "/one.tgc --resolution coarse --threads 1");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_NE(one.output.find("base poses skipped without a solve (reachability map)"), std::string::npos) << one.output;
  const auto two = run_cli("precompute " + problem + " -o " + dir + "/two.tgc --resolution coarse --threads 2");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_EQ(teamgrasp::test::read_file(dir + "/one.tgc"), teamgrasp::test::read_file(dir + "/two.tgc")) << "the cache depends on the thread count";
  const auto pl = run_cli("plan " + dir + "/two.tgc -o " + dir + "/plan.json --algorithm exact");
  ASSERT_EQ(pl.exit_code, 0) << pl.output;
  const auto va = run_cli("validate " + problem + " " + dir + "/plan.json");
  EXPECT_EQ(va.exit_code, 0) << va.output;
}
