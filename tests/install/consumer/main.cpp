// consumer CACHE.tgc: opens a cache, proves the optimum with the exact search
// and prints "optimum N regrasps, M transfers, V variables" (exit 0), through
// the installed public API alone (<teamgrasp/planner.hpp>).
#include <teamgrasp/planner.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer CACHE.tgc\n");
    return 2;
  }
  try {
    const teamgrasp::Planner planner(argv[1]);
    teamgrasp::Request request;
    request.algorithm = teamgrasp::Algorithm::Exact;
    request.time_limit = 60;
    const teamgrasp::Result result = planner.plan(request);
    if (result.status != teamgrasp::Status::Optimal) {
      std::fprintf(stderr, "consumer: no proven optimum: %s\n", result.reason.c_str());
      return 1;
    }
    std::printf("optimum %d regrasps, %d transfers, %zu variables\n", result.regrasps, result.transfers,
                planner.variables().size());
    return 0;
  } catch (const teamgrasp::Error& e) {
    std::fprintf(stderr, "consumer: %s: %s\n", e.file().c_str(), e.reason().c_str());
    return 2;
  }
}
