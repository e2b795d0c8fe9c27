// Progress that a log can read (precompute/progress.hpp): the estimate's
// arithmetic, the reporter's lines (asked for, never waited for), and
// `teamgrasp precompute` with stderr not a terminal (a pipe here): a line per
// stage, nothing with --quiet; the cache is the same either way.
#include <gtest/gtest.h>

#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "precompute/progress.hpp"
#include "testutil.hpp"

using namespace teamgrasp;

TEST(Progress, EstimateIsTheStagePaceSoFar) {
  precompute::ProgressMeter::State s;
  s.stage = "values";
  s.what = "10 variables";
  s.fraction = 0.25;
  s.stage_seconds = 10;
  s.total_seconds = 12;
  EXPECT_EQ(precompute::describe(s, true), "values: 25 % (10 variables), 10 s in the stage, about 30 s left in it; 12 s in all");
  s.fraction = 0.01;
  EXPECT_NE(precompute::describe(s, true).find("too early for an estimate"), std::string::npos);
  s.fraction = 0.5;
  s.stage_seconds = 600;
  EXPECT_NE(precompute::describe(s, true).find("about 10.0 min left"), std::string::npos) << precompute::describe(s, true);
}

TEST(Progress, ReporterWritesEachStageAndPeriodicLines) {
  precompute::ProgressMeter meter;
  std::mutex m;
  std::vector<std::string> lines;
  auto snapshot = [&] {
    std::lock_guard<std::mutex> lock(m);
    return lines;
  };
  {
    // An interval longer than the test: every periodic line here is asked for.
    precompute::ProgressLog log(meter, 3600, [&](const std::string& s) {
      std::lock_guard<std::mutex> lock(m);
      lines.push_back(s);
    });
    log.write_now();
    EXPECT_TRUE(snapshot().empty()) << "a line before any stage";
    meter.stage("grasps", 4, "4 parts");
    std::vector<std::thread> workers;
    for (int k = 0; k < 4; ++k) workers.emplace_back([&] { meter.add(1); });
    for (auto& w : workers) w.join();
    EXPECT_DOUBLE_EQ(meter.read().fraction, 1.0);
    meter.stage("values", 100, "2 variables", "a hint");
    meter.set_done(50);
    log.write_now();
  }
  const auto got = snapshot();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], "stage 1: grasps (4 parts)");
  EXPECT_EQ(got[1], "stage 2: values (2 variables); a hint");
  EXPECT_EQ(got[2].rfind("values: 50 % (2 variables), ", 0), 0u) << got[2];
  EXPECT_NE(got[2].find("left in it"), std::string::npos) << got[2];
  // Without a reporter the meter still counts, and writes nothing.
  meter.stage("pairs", 2);
  meter.add(1);
  EXPECT_DOUBLE_EQ(meter.read().fraction, 0.5);
  EXPECT_EQ(snapshot().size(), 3u);
}

TEST(Progress, PrecomputeIntoALogWritesStagesAndEstimates) {
  const std::string dir = test::make_temp_dir("progress");
  const std::string problem = test::source_path("examples/chair/problem.json");
  const auto log = test::run_cli("precompute " + problem + " -o " + dir + "/a.tgc --resolution coarse --progress-interval 0.1");
  ASSERT_EQ(log.exit_code, 0) << log.output;
  for (const char* s : {"progress   stage 1: grasps (8 parts)", "progress   stage 2: values (10 variables)",
                        "progress   stage 3: regrasp graphs (2 transfers); only the check of regrasps needs them, not "
                        "planning: --skip-regrasp leaves them out",
                        "progress   stage 4: pair tables (12 tables)"})
    EXPECT_NE(log.output.find(s), std::string::npos) << s << "\n" << log.output;
  // The periodic lines (how many depends on the machine's speed) name a stage and its share.
  std::istringstream in(log.output);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("progress   ", 0) == 0 && line.rfind("progress   stage ", 0) != 0) {
      EXPECT_NE(line.find(" %"), std::string::npos) << line;
    }
  EXPECT_EQ(log.output.find("\r"), std::string::npos) << "terminal control characters in a log";
  const auto quiet = test::run_cli("precompute " + problem + " -o " + dir + "/b.tgc --resolution coarse --quiet");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.output;
  EXPECT_EQ(quiet.output.find("progress   "), std::string::npos) << quiet.output;
  EXPECT_EQ(test::read_file(dir + "/a.tgc"), test::read_file(dir + "/b.tgc")) << "the progress display changed the cache";
}
