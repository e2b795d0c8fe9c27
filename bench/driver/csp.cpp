// teamgrasp-bench csp: our exact optimum against MiniZinc + Gecode on the same CSP.
#include <chrono>
#include <cstdio>
#include <regex>

#include "bench.hpp"
#include "formats/cache.hpp"
#include "planner/csp.hpp"
#include "planner/solver.hpp"

namespace teamgrasp::bench {

using Clock = std::chrono::steady_clock;

namespace {
double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

int run_csp(const BlockArgs& a) {
  if (run_command("command -v minizinc > /dev/null") != 0) {
    std::fprintf(stderr, "teamgrasp-bench csp: minizinc is not installed (bash scripts/install-deps.sh --bench)\n");
    return 2;
  }
  const std::string cache = ensure_chair_cache(a.out, "", "coarse");
  const std::string dir = a.out + "/minizinc";
  std::string log;
  if (run_command(teamgrasp_exe() + " export --minizinc '" + cache + "' '" + dir + "'", &log) != 0)
    throw std::runtime_error("export failed:\n" + log);
  const auto reader = formats::CacheReader::open(cache);
  const auto csp = planner::Csp::from_cache(reader);
  std::vector<double> ours, gecode;
  int ours_opt = -1, gecode_opt = -1;
  for (int rep = 0; rep < a.repetitions; ++rep) {
    planner::PlanOptions opt;
    opt.seed = a.seed + rep;
    auto t0 = Clock::now();
    const auto r = planner::plan_exact(csp, opt);
    ours.push_back(secs(t0));
    ours_opt = r.plan.regrasps;
    t0 = Clock::now();
    std::string out;
    run_command("minizinc --solver gecode '" + dir + "/teamgrasp.mzn' '" + dir + "/teamgrasp.dzn'", &out);
    gecode.push_back(secs(t0));
    std::smatch m;
    if (std::regex_search(out, m, std::regex("regrasps=(\\d+)")) && out.find("==========") != std::string::npos)
      gecode_opt = std::stoi(m[1]);
  }
  const Summary so = summarize(ours), sg = summarize(gecode);
  std::printf("exact optimum on the chair's coarse CSP (%d variables), %d repetitions\n", csp.variable_count(), a.repetitions);
  std::printf("  ours (tree DP): %s, optimum %d regrasps\n", show(so).c_str(), ours_opt);
  std::printf("  MiniZinc + Gecode (flattening included): %s, optimum %d regrasps\n", show(sg).c_str(), gecode_opt);
  std::printf("  ratio Gecode / ours: %.1f; optima %s\n", sg.median / so.median, ours_opt == gecode_opt ? "agree" : "DIFFER");
  write_json(a.out + "/csp.json", {{"bench", "csp"}, {"context", context()}, {"cache", cache},
                                   {"ours_s", to_json(so)}, {"gecode_s", to_json(sg)}, {"ours_optimum", ours_opt},
                                   {"gecode_optimum", gecode_opt}, {"agree", ours_opt == gecode_opt},
                                   {"ratio_gecode_over_ours", sg.median / so.median}});
  return ours_opt == gecode_opt ? 0 : 1;
}

}  // namespace teamgrasp::bench
