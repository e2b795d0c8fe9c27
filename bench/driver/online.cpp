// teamgrasp-bench online: the online figures, cold and warm, on the chair's
// cache (default resolution unless --chair-resolution; optimum 0) and on the
// cluttered chair's coarse cache (optimum 1). Makes both caches afresh with
// `teamgrasp precompute` (a cache left from an earlier build is never
// measured), then runs the two online
// programs on each (bench/online): bench_online (the stages of `teamgrasp
// plan`, the command as a process, cold against warm; with --drop-caches as
// root a third arm after emptying the kernel's page cache) and bench_planner
// (the Planner and the service on the chair; the service's start to its
// first reply, cold and warm, on both). Prints the cold/warm table and
// writes DIR/online.json with both programs' reports per cache.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "bench.hpp"

namespace teamgrasp::bench {

namespace {

struct OnlineCase {
  std::string name;
  const char* problem;     // under the source tree
  std::string resolution;  // of the precompute
  bool full_planner;       // bench_planner's every measurement, or only the service's first reply
};

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  return nlohmann::json::parse(in);
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// "median (min..max) ms" from a to_json(Summary) object in seconds.
std::string ms(const nlohmann::json& s) {
  char b[96];
  std::snprintf(b, sizeof b, "%.2f (%.2f..%.2f) ms", 1e3 * s.at("median").get<double>(), 1e3 * s.at("min").get<double>(),
                1e3 * s.at("max").get<double>());
  return b;
}

}  // namespace

int run_online(const OnlineArgs& a) {
  const bool root_drop = a.drop_caches && ::access("/proc/sys/vm/drop_caches", W_OK) == 0;
  nlohmann::json j{{"bench", "online"},   {"context", context()}, {"runs", a.runs}, {"requests", a.requests},
                   {"drop_caches", root_drop ? nlohmann::json("run")
                                             : nlohmann::json(a.drop_caches ? "not run: /proc/sys/vm/drop_caches is not writable (root)"
                                                                            : "not run: --no-drop-caches")}};
  std::printf("online, cold (cache evicted with posix_fadvise) against warm, %d runs each%s; medians (min..max)\n", a.runs,
              root_drop ? ", and after drop_caches" : "");
  const std::vector<OnlineCase> cases = {
      {"chair-" + a.chair_resolution, "examples/chair/problem.json", a.chair_resolution, true},
      {"cluttered_chair-coarse", "examples/cluttered_chair/problem.json", "coarse", false}};
  for (const auto& c : cases) {
    const std::string dir = a.out + "/online/" + c.name;
    std::filesystem::create_directories(dir);
    const std::string cache = dir + "/cache.tgc";
    std::string log;
    std::filesystem::remove(cache);
    if (run_command(teamgrasp_exe() + " precompute " + quoted(std::string(TEAMGRASP_SOURCE_DIR) + "/" + c.problem) + " -o " +
                        quoted(cache) + " --resolution " + c.resolution + " --seed 1",
                    &log) != 0)
      throw std::runtime_error("precompute of " + c.name + " failed:\n" + log);
    std::string cmd = std::string(BENCH_ONLINE_BIN) + " --cache " + quoted(cache) + " --runs " + std::to_string(a.runs) +
                      " --out " + quoted(dir);
    if (root_drop) cmd += " --drop-caches";
    if (run_command(cmd, &log) != 0) throw std::runtime_error("bench_online on " + c.name + " failed:\n" + log);
    std::fputs(log.c_str(), stdout);
    log.clear();
    cmd = std::string(BENCH_PLANNER_BIN) + " --cache " + quoted(cache) + " --requests " + std::to_string(a.requests) +
          " --out " + quoted(dir) + (c.full_planner ? "" : " --first-reply-only");
    if (run_command(cmd, &log) != 0) throw std::runtime_error("bench_planner on " + c.name + " failed:\n" + log);
    std::fputs(log.c_str(), stdout);
    const auto online = read_json_file(dir + "/online.json");
    const auto planner = read_json_file(dir + "/planner.json");
    nlohmann::json row{{"case", c.name},          {"problem", c.problem}, {"resolution", c.resolution},
                       {"optimum", online.at("optimum")}, {"cache_bytes", online.at("cache_bytes")},
                       {"online", online},        {"planner", planner}};
    j["cases"].push_back(row);
    const auto& cold = online.at("cold");
    const auto& warm = online.at("warm_fresh_output");
    const auto& first = planner.at("service_first_reply");
    std::printf("\n%s (optimum %d, %.1f MB)\n", c.name.c_str(), online.at("optimum").get<int>(),
                online.at("cache_bytes").get<double>() / 1e6);
    std::printf("  CacheReader::open   cold %s | warm %s\n", ms(cold.at("open_s")).c_str(), ms(warm.at("open_s")).c_str());
    std::printf("  teamgrasp plan      cold %s | warm %s", ms(cold.at("teamgrasp_plan_s")).c_str(),
                ms(warm.at("teamgrasp_plan_s")).c_str());
    if (online.at("drop_caches").is_object())
      std::printf(" | after drop_caches %s", ms(online.at("drop_caches").at("teamgrasp_plan_s")).c_str());
    std::printf("\n  service to 1st reply cold %s | warm %s\n\n", ms(first.at("cold_s")).c_str(), ms(first.at("warm_s")).c_str());
    std::fflush(stdout);
    write_json(a.out + "/online.json", j);
  }
  std::printf("wrote %s/online.json\n", a.out.c_str());
  return 0;
}

}  // namespace teamgrasp::bench
