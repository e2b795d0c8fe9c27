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
#include "teamgrasp/planner.hpp"
#include <algorithm>
#include <optional>

namespace teamgrasp::cli {

using teamgrasp::Changes;
using teamgrasp::Obstacle;

namespace {

struct PlanArgs {
  std::string cache, output, algorithm = "portfolio", trace, changes_file;
  double time_limit = 60;
  std::uint64_t seed = 1;
  int threads = 2;
  bool sync = false, timings = false;
  std::vector<std::string> unavailable, exclude;
  std::vector<std::vector<double>> obstacles;
};

// The request's changes: --changes FILE, then the options (added to it).
Changes request_changes(const PlanArgs& a) {
  Changes c;
  if (!a.changes_file.empty()) {
    const auto f = formats::read_changes_file(a.changes_file);
    c.unavailable = f.unavailable;
    for (const auto& [v, i] : f.excluded) c.excluded.push_back({v, i});
    for (const auto& b : f.obstacles) c.obstacles.push_back({b.size, b.pose});
  }
  for (const auto& u : a.unavailable) c.unavailable.push_back(u);
  for (const auto& x : a.exclude) {
    const auto eq = x.rfind('=');
    std::int64_t v = -1;
    std::size_t used = 0;
    try {
      if (eq != std::string::npos) v = std::stoll(x.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (eq == std::string::npos || used == 0 || used != x.size() - eq - 1 || v < 0)
      throw formats::InputError("--exclude", "", "expected VARIABLE=INDEX (operation/input=value), got \"" + x + "\"");
    c.excluded.push_back({x.substr(0, eq), v});
  }
  for (const auto& b : a.obstacles) {
    if (b.size() != 9)
      throw formats::InputError("--obstacle", "", "expected 9 numbers: sx sy sz x y z roll pitch yaw, got " + std::to_string(b.size()));
    Obstacle o;
    for (int k = 0; k < 3; ++k) o.size[k] = b[k];
    for (int k = 0; k < 6; ++k) o.pose[k] = b[3 + k];
    c.obstacles.push_back(o);
  }
  return c;
}

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

namespace {

using Clock = std::chrono::steady_clock;

// The request the options make, with the changes read from them.
Request make_request(const PlanArgs& a, Changes changes) {
  Request req;
  req.changes = std::move(changes);
  req.algorithm = *parse_algorithm(a.algorithm);
  req.seed = a.seed;
  req.time_limit = a.time_limit;
  req.threads = a.threads;
  if (stderr_is_tty())
    req.on_improvement = [](const Improvement& imp) {
      std::cerr << "  " << std::fixed << std::setprecision(4) << imp.seconds << " s  " << imp.regrasps << " regrasps, "
                << imp.transfers << " transfers (" << imp.algorithm << ")\n";
      return true;
    };
  return req;
}

Result plan_or_throw(const Planner& planner, const Request& req, const std::string& cache) {
  try {
    return planner.plan(req);
  } catch (const Error& e) {
    // A request that does not fit the cache names the option's value; a fault of the file names it.
    if (e.reason().rfind("request: ", 0) == 0) throw formats::InputError(cache, "", e.reason().substr(9));
    throw formats::CacheError(e.what());
  }
}

void write_outputs(const PlanArgs& a, const Result& res) {
  const auto flush = a.sync ? formats::Flush::ToDisk : formats::Flush::Rename;
  formats::write_plan(a.output, res.plan, flush);
  if (a.trace.empty()) return;
  std::string lines;
  for (const auto& imp : res.trace)
    lines += nlohmann::json{{"t", imp.seconds}, {"regrasps", imp.regrasps}, {"transfers", imp.transfers},
                            {"algorithm", imp.algorithm}}
                 .dump() +
             "\n";
  formats::write_file_atomically(a.trace, lines, flush);
}

// "team" and "changes": the robots planned with, by type, and what the changes took away.
void print_team(const Planner& planner, const Request& req, const Result& res) {
  std::cout << "team       ";
  std::vector<std::pair<std::string, int>> types;  // in team order
  for (const auto& r : planner.robots()) {
    if (std::find(req.changes.unavailable.begin(), req.changes.unavailable.end(), r.name) != req.changes.unavailable.end()) continue;
    if (types.empty() || types.back().first != r.type) types.push_back({r.type, 0});
    ++types.back().second;
  }
  for (std::size_t t = 0; t < types.size(); ++t) std::cout << (t ? ", " : "") << types[t].second << " x " << types[t].first;
  if (!req.changes.unavailable.empty()) {
    std::cout << " (unavailable:";
    for (const auto& u : req.changes.unavailable) std::cout << " " << u;
    std::cout << ")";
  }
  if (!req.changes.empty())
    std::cout << "\nchanges    " << res.changes.excluded << " values excluded, " << res.changes.masked_by_obstacles << " of "
              << res.changes.values << " masked by " << req.changes.obstacles.size() << " obstacle boxes, " << std::fixed
              << std::setprecision(2) << res.changes.seconds * 1e3 << " ms";
  std::cout.unsetf(std::ios::fixed);
}

void print_found(const Result& res) {
  std::cout << "regrasps   " << res.regrasps << ", transfers " << res.transfers << "\n";
  std::cout << std::fixed << std::setprecision(4) << "times      first " << res.time_to_first << " s, best "
            << res.time_to_best << " s, total " << res.total << " s\n";
  for (const auto& imp : res.trace)
    std::cout << "           " << imp.seconds << " s  " << imp.regrasps << " regrasps (" << imp.algorithm << ")\n";
  std::cout.unsetf(std::ios::fixed);
  for (const auto& c : res.plan.carrying) {
    std::cout << "carrying   " << c.robot_name << " holds " << c.assembly << " from " << c.from_operation << " to "
              << c.to_operation;
    if (!c.through.empty()) std::cout << ", waiting through";
    for (const auto& o : c.through) std::cout << " " << o;
    std::cout << "\n";
  }
}

void print_result(const PlanArgs& a, const Planner& planner, const Request& req, const Result& res) {
  std::cout << "plan       " << a.cache << " (" << a.algorithm << ", seed " << a.seed << ")\n";
  std::cout << "status     " << res.plan.status << (res.reason.empty() ? "" : ": " + res.reason) << "\n";
  print_team(planner, req, res);
  std::cout << "\nstopped    " << res.plan.termination;
  for (const auto& th : res.threads)
    std::cout << (&th == &res.threads.front() ? " (" : "; ") << th.algorithm << ": " << th.termination;
  std::cout << (res.threads.empty() ? "" : ")") << "\n";
  if (res.has_plan()) print_found(res);
  std::cout << "wrote      " << a.output << (a.sync ? " (flushed to disk, and its folder)" : "") << "\n";
}

int run_plan(const PlanArgs& a) {
  const auto t_start = Clock::now();
  formats::check_output_path(a.output, {a.cache});
  if (!a.trace.empty()) formats::check_output_path(a.trace, {a.cache, a.output});
  Changes changes = request_changes(a);  // the options' errors before the cache is read
  std::optional<Planner> planner_holder;
  try {
    planner_holder.emplace(a.cache);
  } catch (const Error& e) {
    throw formats::CacheError(e.what());
  }
  const Planner& planner = *planner_holder;
  const double t_load = ms_since(t_start);
  const Request req = make_request(a, std::move(changes));
  const Result res = plan_or_throw(planner, req, a.cache);
  const double t_file = ms_since(t_start);
  write_outputs(a, res);
  const double t_write = ms_since(t_start);
  print_result(a, planner, req, res);
  if (a.timings)
    std::cout << std::fixed << std::setprecision(2) << "timings    load and tables " << t_load << " ms, search and plan file "
              << t_file - t_load << " ms, write " << t_write - t_file << " ms (" << t_write
              << " ms from the start of the command)\n";
  if (res.status == Status::Infeasible || res.status == Status::NoPlan) {
    std::cerr << "teamgrasp: no solution: " << res.reason << "\n";
    return kNoSolution;
  }
  return kOk;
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
  cmd->add_option("--unavailable", a->unavailable, "a robot that takes no part, by its plan name (youbot_3); repeatable");
  cmd->add_option("--exclude", a->exclude, "a value that may not be used: VARIABLE=INDEX (operation/input=value, the plan file's value); repeatable");
  cmd->add_option("--obstacle", a->obstacles,
                  "a box put into the work cell: 9 numbers, sizes sx sy sz then pose x y z roll pitch yaw (m, rad); repeatable")
      ->expected(9)
      ->allow_extra_args(false);
  cmd->add_option("--changes", a->changes_file,
                  "a JSON file of changes (formats/README.md, \"Changes\"): unavailable robots, excluded values, obstacle boxes; "
                  "the options above add to it")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--timings", a->timings, "print the wall time of each stage (load, tables, search, plan, write)");
  return [a]() -> int { return run_plan(*a); };
}

}  // namespace teamgrasp::cli
