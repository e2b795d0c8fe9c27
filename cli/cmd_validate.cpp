// `teamgrasp validate PROBLEM.json PLAN.json`: the independent re-check of a
// plan (validate/validate.hpp): this file parses options and prints.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "validate/validate.hpp"

namespace teamgrasp::cli {

namespace {
struct ValidateArgs {
  std::string problem, plan;
  bool json = false;
  std::vector<std::string> package_path;
  validate::Options options;
};
}  // namespace

std::function<int()> add_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* cmd = app.add_subcommand("validate", "Re-check a plan against the problem's geometry and team (FCL), independently of the cache");
  cmd->add_option("problem", a->problem, "problem file (JSON)")->required();
  cmd->add_option("plan", a->plan, "plan file (JSON) from teamgrasp plan")->required();
  cmd->add_flag("--json", a->json, "print the verdict as one JSON object");
  cmd->add_option("--package-path", a->package_path,
                  "directory searched for package:// URIs (repeatable; TEAMGRASP_PACKAGE_PATH too)");
  cmd->add_option("--position-tolerance", a->options.position_tolerance, "m");
  cmd->add_option("--rotation-tolerance", a->options.rotation_tolerance, "rad");
  cmd->add_option("--pad-tolerance", a->options.pad_tolerance,
                  "m behind each finger's inner face that may touch the grasped part (formats/README.md, \"Finger pads\")");
  return [a]() -> int {
    formats::LoadOptions opt;
    opt.package_path = a->package_path;
    const formats::Problem pb = formats::load_problem(a->problem, opt);
    const formats::PlanFile plan = formats::read_plan(a->plan);
    const validate::Report rep = validate::validate_plan(pb, plan, a->options);
    const std::size_t real = std::count_if(rep.violations.begin(), rep.violations.end(),
                                           [](const std::string& v) { return v.rfind("note:", 0) != 0; });
    if (a->json) {
      std::cout << nlohmann::json{{"valid", rep.valid}, {"checks", rep.checks}, {"violations", rep.violations}}.dump(2) << "\n";
    } else {
      std::cout << "validate   " << a->plan << " against " << a->problem << "\n";
      std::cout << "checks     " << rep.checks << " (FCL on the URDF's geometry, KDL kinematics, the team)\n";
      for (const auto& v : rep.violations) std::cout << "  " << v << "\n";
      std::cout << (rep.valid ? "valid" : "INVALID: " + std::to_string(real) + " violation(s)") << "\n";
    }
    return rep.valid ? kOk : kNoSolution;
  };
}

}  // namespace teamgrasp::cli
