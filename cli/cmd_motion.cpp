// `teamgrasp motion PROBLEM.json PLAN.json -o MOTIONS.json`: the team's
// motions between operations (motion/timeline.hpp): this file parses options
// and prints.
#include <CLI/CLI.hpp>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>

#include "cli/commands.hpp"
#include "formats/input_hash.hpp"
#include "formats/motions.hpp"
#include "formats/output_path.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "motion/timeline.hpp"

namespace teamgrasp::cli {

namespace {

struct MotionArgs {
  std::string problem, plan, out;
  std::vector<std::string> package_path;
  motion::MotionOptions options;
};

void print_summary(const formats::MotionsFile& m, const std::string& out) {
  std::map<std::string, int> kinds;
  double planning = 0;
  int planned = 0;
  for (const auto& s : m.segments) {
    ++kinds[s.kind];
    planning += s.planning_s;
    planned += s.iterations > 0;
  }
  std::cout << "motions    " << m.segments.size() << " moves of " << m.robots.size() << " robots, one robot at a time (";
  bool first = true;
  for (const auto& [k, n] : kinds) std::cout << (first ? "" : ", ") << n << " " << k, first = false;
  std::cout << ")\n";
  std::cout << "planned    " << planned << " by RRT-Connect, " << m.segments.size() - planned << " straight; "
            << std::setprecision(3) << planning << " s of planning, " << m.planning_s << " s in all\n";
  std::cout << "makespan   " << m.makespan_s << " s\n";
  for (const auto& f : m.failures)
    std::cout << "NO PATH    " << f.robot << " " << f.kind << " (" << f.transition << "): from " << f.from << " to " << f.to
              << ": " << f.reason << "\n";
  std::cout << "status     " << m.status << "\n";
  std::cout << "wrote      " << out << "\n";
}

}  // namespace

std::function<int()> add_motion(CLI::App& app) {
  auto a = std::make_shared<MotionArgs>();
  auto* cmd = app.add_subcommand("motion", "Plan the team's motions between the plan's operations (OMPL), one robot at a time");
  cmd->add_option("problem", a->problem, "problem file (JSON)")->required();
  cmd->add_option("plan", a->plan, "plan file (JSON) from teamgrasp plan")->required();
  cmd->add_option("-o,--output", a->out, "motions file to write (JSON, formats/README.md \"Motions file\")")->required();
  cmd->add_option("--seed", a->options.seed, "random seed (each move has its own stream from it)")->capture_default_str();
  cmd->add_option("--iterations", a->options.max_iterations, "RRT-Connect iterations per move before it gives up")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  cmd->add_option("--step", a->options.step, "m: the largest move of any point between checked states")
      ->check(CLI::Range(0.001, 0.1))
      ->capture_default_str();
  cmd->add_option("--env-resolution", a->options.env_resolution, "m: the OctoMap voxels of the environment")
      ->check(CLI::Range(0.005, 0.2))
      ->capture_default_str();
  cmd->add_option("--threads", a->options.threads, "threads planning moves side by side (0: all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--cache", a->options.cache,
                  "the cache the plan was made from (its regrasp graphs give the set-downs and pick-ups; default: the plan's own)");
  cmd->add_option("--package-path", a->package_path,
                  "directory searched for package:// URIs (repeatable; TEAMGRASP_PACKAGE_PATH too)");
  return [a]() -> int {
    formats::LoadOptions lo;
    lo.package_path = a->package_path;
    const formats::Problem pb = formats::load_problem(a->problem, lo);
    const formats::PlanFile plan = formats::read_plan(a->plan);
    {  // the output must be none of the inputs: checked before any work
      const auto files = formats::input_files(pb);
      std::vector<std::string> inputs(files.begin(), files.end());
      inputs.insert(inputs.end(), {a->problem, a->plan, a->options.cache.empty() ? plan.cache : a->options.cache});
      formats::check_output_path(a->out, inputs);
    }
    a->options.progress = [](const std::string& line) { std::cerr << line << "\n"; };
    const formats::MotionsFile m = motion::plan_motions(pb, plan, a->options);
    formats::write_motions(a->out, m);
    print_summary(m, a->out);
    return m.failures.empty() ? kOk : kNoSolution;
  };
}

}  // namespace teamgrasp::cli
