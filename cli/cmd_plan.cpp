// `teamgrasp plan CACHE.tgc -o PLAN.json`: the online planner.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/terminal.hpp"
#include "formats/cache.hpp"
#include "formats/atomic_write.hpp"
#include "formats/error.hpp"
#include "formats/output_path.hpp"
#include "formats/plan.hpp"
#include "planner/csp.hpp"
#include "planner/plan_file.hpp"
#include "planner/solver.hpp"

namespace teamgrasp::cli {

namespace {

struct PlanArgs {
  std::string cache, output, algorithm = "portfolio", trace;
  double time_limit = 60;
  std::uint64_t seed = 1;
  int threads = 2;
  bool sync = false, timings = false;
};

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

std::function<int()> add_plan(CLI::App& app) {
  auto a = std::make_shared<PlanArgs>();
  auto* cmd = app.add_subcommand("plan", "Online planning over a cache's tables");
  cmd->add_option("cache", a->cache, "cache file (.tgc) from teamgrasp precompute")->required();
  cmd->add_option("-o,--output", a->output, "plan file to write (JSON)")->required();
  cmd->add_option("--algorithm", a->algorithm, "anytime (Alg. 1), exact, naive, portfolio or all-regrasps")
      ->check(CLI::IsMember({"anytime", "exact", "naive", "portfolio", "all-regrasps"}));
  cmd->add_option("--time-limit", a->time_limit, "seconds")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "random seed (value orders, local search)");
  cmd->add_option("--threads", a->threads, "portfolio threads (1 or 2)")->check(CLI::Range(1, 64));
  cmd->add_option("--trace", a->trace, "write every improvement as a JSON line (time, regrasps, transfers)");
  cmd->add_flag("--sync", a->sync,
                "flush the plan (and trace) file to disk before renaming it into place, and its folder after (fsync); "
                "without it the write is still atomic for a crash of the program (temporary file, then rename), but "
                "a power loss right after may leave the old plan or an empty file");
  cmd->add_flag("--timings", a->timings, "print the wall time of each stage (load, tables, search, plan, write)");
  return [a]() -> int {
    using Clock = std::chrono::steady_clock;
    const auto t_start = Clock::now();
    formats::check_output_path(a->output, {a->cache});
    if (!a->trace.empty()) formats::check_output_path(a->trace, {a->cache, a->output});
    const auto reader = formats::CacheReader::open(a->cache);
    const double t_load = ms_since(t_start);
    const planner::Csp csp = planner::Csp::from_cache(reader);
    const double t_tables = ms_since(t_start);
    planner::PlanOptions opt;
    opt.seed = a->seed;
    opt.time_limit = a->time_limit;
    opt.threads = a->threads;
    if (stderr_is_tty())
      opt.on_improvement = [](const planner::Improvement& imp) {
        std::cerr << "  " << std::fixed << std::setprecision(4) << imp.seconds << " s  " << imp.regrasps
                  << " regrasps, " << imp.transfers << " transfers (" << imp.algorithm << ")\n";
      };
    const auto res = [&] {
      try {
        return planner::plan(csp, a->algorithm, opt);
      } catch (const formats::CacheError& e) {
        throw formats::CacheError(a->cache + ": " + e.what());  // a fault of this file: name it
      }
    }();
    const double t_search = ms_since(t_start);
    std::string error;
    formats::PlanFile file;
    if (!planner::make_plan_file(reader, csp, res, a->algorithm, a->seed, file, error)) {
      std::cerr << "teamgrasp: internal error: " << error << "\n";
      return kInternal;
    }
    const double t_file = ms_since(t_start);
    const auto flush = a->sync ? formats::Flush::ToDisk : formats::Flush::Rename;
    formats::write_plan(a->output, file, flush);
    if (!a->trace.empty()) {
      std::string lines;
      for (const auto& imp : res.trace)
        lines += nlohmann::json{{"t", imp.seconds}, {"regrasps", imp.regrasps}, {"transfers", imp.transfers},
                                {"algorithm", imp.algorithm}}
                     .dump() +
                 "\n";
      formats::write_file_atomically(a->trace, lines, flush);
    }
    const double t_write = ms_since(t_start);
    std::cout << "plan       " << a->cache << " (" << a->algorithm << ", seed " << a->seed << ")\n";
    std::cout << "status     " << planner::to_string(res.status) << (res.reason.empty() ? "" : ": " + res.reason) << "\n";
    std::cout << "team       ";
    for (int t = 0; t < csp.type_count(); ++t)
      std::cout << (t ? ", " : "") << csp.team_type(t).count << " x " << csp.team_type(t).name;
    std::cout << "\nstopped    " << res.termination;
    for (const auto& th : res.threads)
      std::cout << (&th == &res.threads.front() ? " (" : "; ") << th.algorithm << ": " << th.termination;
    std::cout << (res.threads.empty() ? "" : ")") << "\n";
    if (res.time_to_first >= 0) {
      std::cout << "regrasps   " << res.plan.regrasps << ", transfers " << res.plan.transfers.size() << "\n";
      std::cout << std::fixed << std::setprecision(4) << "times      first " << res.time_to_first << " s, best "
                << res.time_to_best << " s, total " << res.total << " s\n";
      for (const auto& imp : res.trace)
        std::cout << "           " << imp.seconds << " s  " << imp.regrasps << " regrasps (" << imp.algorithm << ")\n";
      std::cout.unsetf(std::ios::fixed);
      for (const auto& c : file.carrying) {
        std::cout << "carrying   " << c.robot_name << " holds " << c.assembly << " from " << c.from_operation << " to "
                  << c.to_operation;
        if (!c.through.empty()) std::cout << ", waiting through";
        for (const auto& o : c.through) std::cout << " " << o;
        std::cout << "\n";
      }
    }
    std::cout << "wrote      " << a->output << (a->sync ? " (flushed to disk, and its folder)" : "") << "\n";
    if (a->timings)
      std::cout << std::fixed << std::setprecision(2) << "timings    load " << t_load << " ms, tables "
                << t_tables - t_load << " ms, search " << t_search - t_tables << " ms, plan file " << t_file - t_search
                << " ms, write " << t_write - t_file << " ms (" << t_write << " ms from the start of the command)\n";
    if (res.status == planner::PlanStatus::Infeasible || res.status == planner::PlanStatus::NoPlan) {
      std::cerr << "teamgrasp: no solution: " << res.reason << "\n";
      return kNoSolution;
    }
    return kOk;
  };
}

}  // namespace teamgrasp::cli
