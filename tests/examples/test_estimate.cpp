// The precompute's work and memory, said before it starts
// (precompute/estimate.hpp): a problem sampled at every documented minimum is
// refused up front by check and precompute, naming the parameter, and an
// allocation that fails anyway is exit 2, never an internal error.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "testutil.hpp"

namespace fs = std::filesystem;
using namespace teamgrasp::test;

namespace {

// Three 4 cm boxes joined in two operations, every sampling step at its
// documented minimum (formats/README.md, "Limits").
std::string write_minimum_sampling(const std::string& dir) {
  nlohmann::json chair = read_json(source_path("examples/chair/problem.json"));
  nlohmann::json pb;
  pb["name"] = "three small boxes";
  pb["units"] = "m";
  pb["robots"] = chair["robots"];
  pb["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  pb["parts"] = nlohmann::json::array();
  for (int i = 0; i < 3; ++i)
    pb["parts"].push_back({{"name", "box_" + std::to_string(i)}, {"mass", 0.1}, {"boxes", {{{"size", {0.04, 0.04, 0.04}}}}}});
  pb["operations"] = {
      {{"name", "first"}, {"pose", {0.6, 0, 0.3, 0, 0, 0}}, {"inputs", {"box_0", "box_1"}}, {"output", "A1"},
       {"part_poses", {{"box_0", {0, 0, 0, 0, 0, 0}}, {"box_1", {0.04, 0, 0, 0, 0, 0}}}}},
      {{"name", "second"}, {"pose", {0.6, 0, 0.3, 0, 0, 0}}, {"inputs", {"A1", "box_2"}}, {"output", "A2"},
       {"part_poses", {{"A1", {0, 0, 0, 0, 0, 0}}, {"box_2", {0.08, 0, 0, 0, 0, 0}}}}}};
  pb["environment"] = {{"floor", true}};
  pb["sampling"] = {{"grasp_spacing", 0.001}, {"approach_step_deg", 1}, {"base_spacing", 0.005}, {"base_yaw_step_deg", 1}};
  const std::string path = dir + "/problem.json";
  write_text(path, pb.dump(2));
  return path;
}

// The CLI under `ulimit -v KB` (the address space bounded).
CliResult run_limited(long kb, const std::string& args) {
  const std::string cmd = "bash -c 'ulimit -v " + std::to_string(kb) + " && " + cli_path() + " " + args + "' 2>&1";
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) throw std::runtime_error("popen failed: " + cmd);
  CliResult r;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, f)) > 0;) r.output.append(buf, n);
  const int status = pclose(f);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace

TEST(Estimate, MinimumSamplingIsRefusedUpFront) {
  const std::string dir = make_temp_dir("estimate");
  const std::string p = write_minimum_sampling(dir);
  // check prints the estimate and refuses beyond --max-memory.
  auto r = run_cli("check " + p + " --max-memory 2G");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("estimate    precompute --resolution default"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(p + ": /sampling/grasp_spacing"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("grasp candidates"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("of --max-memory"), std::string::npos) << r.output;
  // precompute refuses before any work: no cache, no temporary.
  r = run_cli("precompute " + p + " -o " + dir + "/out.tgc --max-memory 2G");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(p + ": /sampling/grasp_spacing"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/out.tgc"));
  // Without --max-memory, the process's own limit (ulimit -v 3 GiB; the probe that found the failure bounded
  // the address space at 4 GiB).
  r = run_limited(3145728, "precompute " + p + " -o " + dir + "/out.tgc");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("this process may take"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/sampling/grasp_spacing"), std::string::npos) << r.output;
}

TEST(Estimate, PartGeometryBeyondTheCacheIsRefusedUpFront) {
  // Nine parts of 1,000 small spheres each (528 triangles a sphere): 4.75
  // million part triangles, beyond the geometry section's 2^22.
  const std::string dir = make_temp_dir("estimate-spheres");
  nlohmann::json pb = read_json(write_minimum_sampling(dir));
  pb.erase("sampling");
  pb["parts"] = nlohmann::json::array();
  pb["operations"] = nlohmann::json::array();
  nlohmann::json spheres = nlohmann::json::array();
  for (int k = 0; k < 1000; ++k) spheres.push_back({{"radius", 0.01}, {"pose", {0.001 * k, 0, 0, 0, 0, 0}}});
  std::string last;
  for (int i = 0; i < 9; ++i) {
    const std::string name = std::string("p").append(std::to_string(i));
    pb["parts"].push_back({{"name", name}, {"mass", 0.1}, {"spheres", spheres}});
    if (i == 0) {
      last = name;
      continue;
    }
    const std::string out = std::string("A").append(std::to_string(i));
    pb["operations"].push_back({{"name", std::string("op").append(std::to_string(i))},
                                {"pose", {0.6, 0, 0.3, 0, 0, 0}},
                                {"inputs", {last, name}},
                                {"output", out},
                                {"part_poses", {{last, {0, 0, 0, 0, 0, 0}}, {name, {0, 0.05, 0, 0, 0, 0}}}}});
    last = out;
  }
  const std::string p = dir + "/spheres.json";
  write_text(p, pb.dump());
  for (const std::string& cmd : {"check " + p, "precompute " + p + " -o " + dir + "/out.tgc"}) {
    const auto r = run_cli(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.output.substr(0, 3000);
    EXPECT_NE(r.output.find(p + ": /parts: the parts' shapes make"), std::string::npos) << cmd << "\n" << r.output.substr(0, 3000);
  }
  EXPECT_FALSE(fs::exists(dir + "/out.tgc"));
}

TEST(Estimate, BadMaxMemoryIsNamed) {
  for (const char* bad : {"12X", "-4G", "lots", "0"}) {
    const auto r = run_cli("check " + source_path("examples/chair/problem.json") + " --max-memory " + std::string(bad));
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find("--max-memory"), std::string::npos) << bad << "\n" << r.output;
  }
}

TEST(Estimate, ChairEstimateBoundsItsCache) {
  // The estimate's cache size is an upper bound of the cache precompute writes.
  const std::string dir = make_temp_dir("estimate-chair");
  const std::string p = source_path("examples/chair/problem.json");
  const auto r = run_cli("check " + p + " --json --resolution coarse");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{'), r.output.rfind('}') - r.output.find('{') + 1));
  ASSERT_TRUE(j.contains("estimate")) << r.output;
  const auto& e = j["estimate"];
  EXPECT_EQ(e["values"].get<double>(), 10 * 120.0);  // 10 variables, the coarse cap
  EXPECT_EQ(e["pair_tables"].get<double>(), 12.0);
  const auto pre = run_cli("precompute " + p + " -o " + dir + "/c.tgc --resolution coarse -q");
  ASSERT_EQ(pre.exit_code, 0) << pre.output;
  EXPECT_GE(e["cache_bytes"].get<double>(), static_cast<double>(fs::file_size(dir + "/c.tgc")));
}

TEST(Estimate, AllocationFailureIsExit2) {
  // The estimate overridden (--max-memory far above it), the address space
  // bounded: the grasp stage's allocations fail, and that is said as an
  // input error with what to change.
  const std::string dir = make_temp_dir("estimate-oom");
  const std::string p = write_minimum_sampling(dir);
  const auto r = run_limited(1500000, "precompute " + p + " -o " + dir + "/out.tgc --max-memory 1T -q");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("out of memory"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/out.tgc"));
}
