// The chair from a coarse cache: every algorithm's plan passes the
// independent geometric validation; a tampered plan does not.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include <octomap/OcTree.h>

#include "precompute/chair_cache.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;

namespace {

const std::string& problem() {
  static const std::string p = teamgrasp::test::source_path("examples/chair/problem.json");
  return p;
}

class EndToEnd : public ::testing::TestWithParam<const char*> {};

TEST_P(EndToEnd, PlanValidates) {
  const std::string dir = teamgrasp::test::make_temp_dir("e2e");
  const std::string plan = dir + "/plan.json", trace = dir + "/trace.jsonl";
  const auto r = run_cli(std::string("plan ") + teamgrasp::test::coarse_chair_cache() + " -o " + plan +
                         " --algorithm " + GetParam() + " --seed 3 --time-limit 60 --trace " + trace);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = teamgrasp::test::read_json(plan);
  EXPECT_TRUE(j["status"] == "optimal" || j["status"] == "best_found") << j["status"];
  ASSERT_EQ(j["operations"].size(), 3u);
  EXPECT_EQ(j["operations"][2]["inputs"].size(), 4u);
  EXPECT_EQ(j["regrasps"].get<int>() + j["transfers"].size(), 2u);
  EXPECT_EQ(j["regrasp_steps"].size(), static_cast<std::size_t>(j["regrasps"].get<int>()));
  EXPECT_GE(j["stats"]["total_s"].get<double>(), j["stats"]["time_to_best_s"].get<double>());
  EXPECT_TRUE(j["operations"][0]["inputs"][0]["joints"].contains("arm_joint_3"));
  // The trace has one line per improvement.
  std::ifstream in(trace);
  std::size_t lines = 0;
  for (std::string l; std::getline(in, l);) lines += !l.empty();
  EXPECT_EQ(lines, j["stats"]["improvements"].size());
  const auto v = run_cli("validate " + problem() + " " + plan);
  EXPECT_EQ(v.exit_code, 0) << v.output;
  EXPECT_NE(v.output.find("valid"), std::string::npos);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Chair, EndToEnd, ::testing::Values("anytime", "exact", "naive", "portfolio", "all-regrasps"));

TEST(EndToEnd, TamperedPlansFailValidation) {
  const std::string dir = teamgrasp::test::make_temp_dir("tamper");
  const std::string plan = dir + "/plan.json";
  ASSERT_EQ(run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o " + plan + " --algorithm exact").exit_code, 0);
  const auto good = teamgrasp::test::read_json(plan);
  auto check = [&](nlohmann::json j, const std::string& expect) {
    const std::string p = dir + "/bad.json";
    teamgrasp::test::write_text(p, j.dump());
    const auto v = run_cli("validate " + problem() + " " + p);
    EXPECT_EQ(v.exit_code, 1) << v.output;
    EXPECT_NE(v.output.find(expect), std::string::npos) << v.output;
  };
  {
    auto j = good;
    j["operations"][1]["inputs"][1]["joints"]["arm_joint_2"] = j["operations"][1]["inputs"][1]["joints"]["arm_joint_2"].get<double>() + 0.2;
    check(j, "from its grasp");
  }
  {
    auto j = good;
    j["input_hash"] = "0x0000000000000001";
    check(j, "does not match the problem");
  }
  {
    // A malformed plan is bad input: exit 2, naming the field.
    auto j = good;
    j["operations"][0]["inputs"][0]["base"] = "x";
    const std::string p = dir + "/malformed.json";
    teamgrasp::test::write_text(p, j.dump());
    const auto v = run_cli("validate " + problem() + " " + p);
    EXPECT_EQ(v.exit_code, 2) << v.output;
    EXPECT_NE(v.output.find("/operations/0/inputs/0/base: expected an array"), std::string::npos) << v.output;
  }
  {
    auto j = good;
    j["operations"][0]["inputs"][1]["robot"] = j["operations"][0]["inputs"][0]["robot"];
    check(j, "holds two inputs");
  }
  {
    // Move one robot onto another.
    auto j = good;
    j["operations"][2]["inputs"][1]["base"] = j["operations"][2]["inputs"][0]["base"];
    j["operations"][2]["inputs"][1]["joints"] = j["operations"][2]["inputs"][0]["joints"];
    check(j, "collide");
  }
  {
    auto j = good;
    if (!j["transfers"].empty()) {
      const std::string consumer = j["transfers"][0]["consumer"];
      for (auto& op : j["operations"])
        for (auto& in : op["inputs"])
          if (in["variable"] == consumer) in["grasp"] = in["grasp"].get<long long>() + 1;
      check(j, "the grasp changes");
    }
  }
  fs::remove_all(dir);
}

TEST(EndToEnd, SamePlanAtOneAndTwoThreads) {
  const std::string dir = teamgrasp::test::make_temp_dir("threads");
  for (const char* alg : {"portfolio", "anytime", "exact", "naive"}) {
    for (int t : {1, 2})
      ASSERT_EQ(run_cli(std::string("plan ") + teamgrasp::test::coarse_chair_cache() + " -o " + dir + "/p" +
                        std::to_string(t) + ".json --algorithm " + alg + " --seed 5 --threads " + std::to_string(t))
                    .exit_code,
                0);
    const auto a = teamgrasp::test::read_json(dir + "/p1.json"), b = teamgrasp::test::read_json(dir + "/p2.json");
    EXPECT_EQ(a["operations"], b["operations"]) << alg;
    EXPECT_EQ(a["transfers"], b["transfers"]) << alg;
  }
  fs::remove_all(dir);
}

TEST(EndToEnd, ValidateChecksOctoMapObstacles) {
  const std::string dir = teamgrasp::test::make_temp_dir("octo-validate");
  const std::string plan = dir + "/plan.json";
  ASSERT_EQ(run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o " + plan + " --algorithm exact").exit_code, 0);
  const auto j = teamgrasp::test::read_json(plan);
  // Occupied voxels around the base of the first robot of the first operation.
  const double bx = j["operations"][0]["inputs"][0]["base"][0], by = j["operations"][0]["inputs"][0]["base"][1];
  {
    octomap::OcTree tree(0.05);
    for (double z = 0.025; z < 0.2; z += 0.05) tree.updateNode(octomap::point3d(bx, by, z), true);
    tree.updateInnerOccupancy();
    ASSERT_TRUE(tree.writeBinary(dir + "/cell.bt"));
  }
  fs::create_directories(dir + "/robots/youbot");
  fs::create_directories(dir + "/chair");
  fs::copy_file(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"), dir + "/robots/youbot/youbot.urdf");
  auto doc = teamgrasp::test::read_json(problem());
  doc["environment"]["octomap"] = "../cell.bt";
  teamgrasp::test::write_text(dir + "/chair/problem.json", doc.dump());
  const auto v = run_cli("validate " + dir + "/chair/problem.json " + plan);
  EXPECT_EQ(v.exit_code, 1) << v.output;
  EXPECT_NE(v.output.find("hits an obstacle of the OctoMap"), std::string::npos) << v.output;
  fs::remove_all(dir);
}

TEST(EndToEnd, PlanErrors) {
  const auto r = run_cli("plan /nonexistent.tgc -o /tmp/x.json");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const auto b = run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o /tmp/x.json --algorithm greedy");
  EXPECT_EQ(b.exit_code, 2) << b.output;
  const auto h = run_cli("validate --help");
  EXPECT_EQ(h.exit_code, 0);
  const auto m = run_cli("validate " + problem() + " /nonexistent.json");
  EXPECT_EQ(m.exit_code, 2) << m.output;
}

// No command writes over one of its inputs, and a missing output folder is
// refused before any work.
TEST(EndToEnd, OutputsNeverOverwriteInputs) {
  const std::string dir = teamgrasp::test::make_temp_dir("inplace");
  // A copy of the coarse cache, planned onto itself.
  const std::string cache = dir + "/chair.tgc";
  fs::copy_file(teamgrasp::test::coarse_chair_cache(), cache);
  const auto size = fs::file_size(cache);
  auto r = run_cli("plan " + cache + " -o " + cache);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is an input of this command"), std::string::npos) << r.output;
  EXPECT_EQ(fs::file_size(cache), size);
  r = run_cli("plan " + cache + " -o " + dir + "/p.json --trace " + dir + "/../" + fs::path(dir).filename().string() + "/chair.tgc");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(fs::file_size(cache), size);
  EXPECT_FALSE(fs::exists(dir + "/p.json"));
  // A precompute whose output is its problem file (or its robot model).
  const std::string copy = dir + "/problem.json";
  auto doc = teamgrasp::test::read_json(problem());
  doc["robots"]["model"] = teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf");
  teamgrasp::test::write_text(copy, doc.dump(2));
  const auto psize = fs::file_size(copy);
  r = run_cli("precompute " + copy + " -o " + copy + " --resolution coarse");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(fs::file_size(copy), psize);
  EXPECT_EQ(teamgrasp::test::read_json(copy), doc);
  // A folder that does not exist: refused at once.
  r = run_cli("precompute " + copy + " -o " + dir + "/missing/chair.tgc --resolution coarse");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("grasps"), std::string::npos) << "no work before the check:\n" << r.output;
}

// An existing output that is not a regular file (a character device, a FIFO,
// a socket) is refused by every command that writes, before any work, and is
// left as it was: the temporary-then-rename writers would have replaced it
// with a regular file (as root, /dev/null itself). The device here is a node
// made in a temporary folder (/dev/null's numbers), so that a regression
// replaces nothing of the machine's.
TEST(EndToEnd, OutputsThatAreNotRegularFilesAreRefused) {
  const std::string dir = teamgrasp::test::make_temp_dir("special");
  std::vector<std::pair<std::string, std::string>> specials;  // path, the words the refusal must say
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  specials.push_back({fifo, "is a FIFO (named pipe)"});
  const std::string sock = dir + "/sock";
  {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    ASSERT_LT(sock.size(), sizeof addr.sun_path);
    std::strncpy(addr.sun_path, sock.c_str(), sizeof addr.sun_path - 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ::close(fd);
  }
  specials.push_back({sock, "is a socket"});
  const std::string dev = dir + "/null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, ::makedev(1, 3)) == 0) specials.push_back({dev, "is a character device"});
  else std::printf("not root: no device node made, the FIFO and the socket are tested\n");
  const std::string cache = teamgrasp::test::coarse_chair_cache();
  ASSERT_EQ(run_cli("plan " + cache + " -o " + dir + "/plan.json --algorithm exact").exit_code, 0);
  const std::string plan = dir + "/plan.json";
  for (const auto& [path, words] : specials) {
    fs::create_directories(dir + "/render");
    const std::vector<std::string> commands = {
        "precompute " + problem() + " -o " + path + " --resolution coarse",
        "plan " + cache + " -o " + path,
        "plan " + cache + " -o " + dir + "/p2.json --trace " + path,
        "export --gltf " + problem() + " " + plan + " " + path,
        "view " + problem() + " " + plan + " -o " + path,
        "merge " + dir + "/missing.shard -o " + path,
    };
    for (const auto& c : commands) {
      const auto r = run_cli(c);
      EXPECT_EQ(r.exit_code, 2) << c << "\n" << r.output;
      EXPECT_NE(r.output.find(words), std::string::npos) << c << "\n" << r.output;
      EXPECT_EQ(r.output.find("grasps  "), std::string::npos) << "work before the check: " << c;
    }
    EXPECT_FALSE(fs::is_regular_file(path)) << path << " was replaced by a regular file";
    EXPECT_FALSE(fs::exists(dir + "/p2.json")) << "plan wrote its plan although its trace was refused";
  }
  // render and export --minizinc write named files into a folder: one of them a FIFO.
  const std::string rdir = dir + "/pictures";
  fs::create_directories(rdir);
  ASSERT_EQ(::mkfifo((rdir + "/overview.png").c_str(), 0600), 0);
  auto r = run_cli("render " + problem() + " " + plan + " -o " + rdir + " --size 64x48");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a FIFO"), std::string::npos) << r.output;
  const std::string mdir = dir + "/mzn";
  fs::create_directories(mdir);
  ASSERT_EQ(::mkfifo((mdir + "/teamgrasp.mzn").c_str(), 0600), 0);
  r = run_cli("export --minizinc " + cache + " " + mdir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a FIFO"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::is_regular_file(mdir + "/teamgrasp.mzn"));
}

}  // namespace

namespace {

TEST(Export, MiniZincModelAndData) {
  const std::string dir = teamgrasp::test::make_temp_dir("mzn");
  const auto r = run_cli("export --minizinc " + teamgrasp::test::coarse_chair_cache() + " " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream mzn(dir + "/teamgrasp.mzn"), dzn(dir + "/teamgrasp.dzn");
  const std::string model((std::istreambuf_iterator<char>(mzn)), {}), data((std::istreambuf_iterator<char>(dzn)), {});
  std::size_t tables = 0;
  for (std::size_t p = model.find("constraint table("); p != std::string::npos; p = model.find("constraint table(", p + 1)) ++tables;
  EXPECT_EQ(tables, 12u);
  EXPECT_NE(model.find("  minimize regrasps;"), std::string::npos);
  EXPECT_NE(model.find("solve :: seq_search([int_search(keep, input_order, indomain_max)"), std::string::npos) << model;
  EXPECT_NE(data.find("T12 = [|"), std::string::npos);
  EXPECT_NE(data.find("G10 = ["), std::string::npos);
  fs::remove_all(dir);
}

TEST(BenchDriver, PaperAndScalingSmoke) {
  const std::string dir = teamgrasp::test::make_temp_dir("bench");
  const std::string bench = std::string(TEAMGRASP_BIN).substr(0, std::string(TEAMGRASP_BIN).rfind('/')) + "/teamgrasp-bench";
  if (!fs::exists(bench)) GTEST_SKIP() << "teamgrasp-bench is not built (TEAMGRASP_BUILD_BENCH=OFF)";
  std::string out;
  {
    const std::string cmd = bench + " --out " + dir + " paper --runs 2 --time-limit 20 --cache " +
                            teamgrasp::test::coarse_chair_cache() + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    char buf[4096];
    while (fgets(buf, sizeof buf, p)) out += buf;
    ASSERT_EQ(pclose(p), 0) << out;
  }
  const auto j = teamgrasp::test::read_json(dir + "/paper.json");
  EXPECT_EQ(j["algorithms"]["anytime"]["runs"].size(), 2u);
  EXPECT_TRUE(j["algorithms"].contains("naive"));
  EXPECT_TRUE(fs::exists(dir + "/paper.svg"));
  EXPECT_NE(out.find("seed paper: Alg. 1"), std::string::npos) << out;
  {
    const std::string cmd = bench + " --out " + dir + " scaling --sizes 3 --cap 5 --repetitions 2 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    char buf[4096];
    out.clear();
    while (fgets(buf, sizeof buf, p)) out += buf;
    ASSERT_EQ(pclose(p), 0) << out;
  }
  const auto s = teamgrasp::test::read_json(dir + "/scaling.json");
  ASSERT_EQ(s["runs"].size(), 2u);  // a chain and a tree of 3 operations
  EXPECT_EQ(s["gripper_force_n"], 120);  // the generated instances carry the grasp-wrench model
  for (const auto& run : s["runs"]) {
    ASSERT_TRUE(run["optimum"].is_number_integer()) << run.dump();
    const int optimum = run["optimum"];
    std::set<int> order;
    for (const char* alg : {"anytime", "exact", "portfolio", "naive"}) {
      const auto& cell = run[alg];
      EXPECT_EQ(cell["cap_s"], 5) << alg;
      EXPECT_EQ(cell["invalid"], 0) << alg << " " << cell.dump();  // every plan passed validate
      for (const auto& d : cell["detail"]) order.insert(d["order"].get<int>());
      for (const auto& r : cell["regrasps"]) EXPECT_GE(r.get<int>(), optimum) << alg;  // none below the proof
    }
    EXPECT_EQ(run["exact"]["runs"], 2);
    EXPECT_EQ(run["exact"]["proven_optimal"], 2) << run.dump();
    EXPECT_EQ(run["portfolio"]["regrasps"], (nlohmann::json{optimum, optimum}));
    EXPECT_EQ(run["anytime"]["runs"], 2);
    // Every run of every algorithm has its own place in the one order.
    const int runs = run["anytime"]["runs"].get<int>() + run["exact"]["runs"].get<int>() +
                     run["portfolio"]["runs"].get<int>() + run["naive"]["runs"].get<int>();
    EXPECT_EQ(static_cast<int>(order.size()), runs);
  }
  fs::remove_all(dir);
}

// teamgrasp-bench beside the teamgrasp executable ("" when it is not built).
std::string bench_exe() {
  const std::string b = std::string(TEAMGRASP_BIN).substr(0, std::string(TEAMGRASP_BIN).rfind('/')) + "/teamgrasp-bench";
  return fs::exists(b) ? b : "";
}

// Runs `teamgrasp-bench ARGS`, its output (stdout and stderr) into `out`; the exit status.
int run_bench(const std::string& args, std::string& out) {
  FILE* p = popen((bench_exe() + " " + args + " 2>&1").c_str(), "r");
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) out += buf;
  return pclose(p);
}

// teamgrasp-bench online: both caches made, both online programs run on each,
// cold and warm figures in online.json (coarse chair here; the bench's own
// default is the default-resolution chair).
TEST(BenchDriver, OnlineSmoke) {
  const std::string dir = teamgrasp::test::make_temp_dir("bench-online");
  if (bench_exe().empty()) GTEST_SKIP() << "teamgrasp-bench is not built (TEAMGRASP_BUILD_BENCH=OFF)";
  std::string out;
  ASSERT_EQ(run_bench("--out " + dir + " online --runs 2 --requests 20 --no-drop-caches --chair-resolution coarse", out), 0)
      << out;
  const auto j = teamgrasp::test::read_json(dir + "/online.json");
  ASSERT_EQ(j["cases"].size(), 2u) << j.dump();
  EXPECT_EQ(j["cases"][0]["case"], "chair-coarse");
  EXPECT_EQ(j["cases"][0]["optimum"], 0);
  EXPECT_EQ(j["cases"][1]["case"], "cluttered_chair-coarse");
  EXPECT_EQ(j["cases"][1]["optimum"], 1);  // the hard table's geometric row: above 0
  for (const auto& c : j["cases"]) {
    const auto& online = c["online"];
    EXPECT_EQ(online["cold"]["teamgrasp_plan_s"]["n"], 2) << c.dump();
    EXPECT_GT(online["cold"]["open_s"]["median"].get<double>(), 0);
    EXPECT_GT(online["warm_fresh_output"]["teamgrasp_plan_s"]["median"].get<double>(), 0);
    EXPECT_TRUE(online["drop_caches"].is_string());  // --no-drop-caches
    EXPECT_EQ(c["planner"]["service_first_reply"]["cold_s"]["n"], 5);
  }
  EXPECT_TRUE(j["cases"][0]["planner"].contains("service_exact"));      // the full bench_planner on the chair
  EXPECT_FALSE(j["cases"][1]["planner"].contains("service_exact"));     // only the first replies on the other
  EXPECT_NE(out.find("service to 1st reply"), std::string::npos) << out;
  fs::remove_all(dir);
}

// teamgrasp-bench ik runs in bench_ik, a process without OMPL: with OMPL
// loaded first, KDL's LMA called OMPL's copy of an Eigen SVD routine built for
// another layout and aborted (bench/driver/ik_main.cpp). Both the LMA extras
// and the protocol of record run here, on a few poses.
TEST(BenchDriver, IkSmoke) {
  const std::string dir = teamgrasp::test::make_temp_dir("bench-ik");
  if (bench_exe().empty()) GTEST_SKIP() << "teamgrasp-bench is not built (TEAMGRASP_BUILD_BENCH=OFF)";
  std::string out;
  ASSERT_EQ(run_bench("--out " + dir + " ik --repetitions 1 --poses 20", out), 0) << out;
  const auto j = teamgrasp::test::read_json(dir + "/ik.json");
  EXPECT_EQ(j["poses"], 20);
  for (const char* m : {"youbot", "realstyle"}) {
    ASSERT_TRUE(j["models"].contains(m)) << j.dump();
    EXPECT_GT(j["models"][m]["kdl_lma_5ms"]["success_rate"]["median"].get<double>(), 0.5) << m;  // KDL's LMA ran
    EXPECT_EQ(j["models"][m]["ours_solutions_invalid_by_kdl_fk"], 0) << m;
  }
  for (const char* m : {"youbot", "realstyle", "panda", "torso_panda"})
    EXPECT_TRUE(j["protocol_of_record"].contains(m)) << m;
  fs::remove_all(dir);
}

}  // namespace
