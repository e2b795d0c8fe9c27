// consumer CACHE.tgc: opens a cache, proves the optimum with the exact search
// and prints "optimum N regrasps, M transfers" (exit 0), through the public
// API of the installed package only.
#include <formats/cache.hpp>
#include <planner/csp.hpp>
#include <planner/solver.hpp>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer CACHE.tgc\n");
    return 2;
  }
  try {
    const auto reader = teamgrasp::formats::CacheReader::open(argv[1]);
    const auto csp = teamgrasp::planner::Csp::from_cache(reader);
    teamgrasp::planner::PlanOptions opt;
    opt.time_limit = 60;
    const auto res = teamgrasp::planner::plan_exact(csp, opt);
    if (res.status != teamgrasp::planner::PlanStatus::Optimal) {
      std::fprintf(stderr, "consumer: no proven optimum: %s\n", res.reason.c_str());
      return 1;
    }
    std::printf("optimum %d regrasps, %zu transfers, %d variables\n", res.plan.regrasps, res.plan.transfers.size(),
                csp.variable_count());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 2;
  }
}
