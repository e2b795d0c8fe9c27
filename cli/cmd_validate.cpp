// `teamgrasp validate PROBLEM.json PLAN.json [--motions MOTIONS.json]`: the
// independent re-check of a plan (validate/validate.hpp) and of its motions
// (validate/motions.hpp): this file parses options and prints.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "validate/motions.hpp"
#include "validate/validate.hpp"

namespace teamgrasp::cli {

namespace {
struct ValidateArgs {
  std::string problem, plan, motions;
  bool json = false;
  std::vector<std::string> package_path;
  validate::Options options;
  validate::MotionCheckOptions motion_options;
};
}  // namespace

std::function<int()> add_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* cmd = app.add_subcommand("validate", "Re-check a plan against the problem's geometry and team (FCL), independently of the cache");
  cmd->add_option("problem", a->problem, "problem file (JSON)")->required();
  cmd->add_option("plan", a->plan, "plan file (JSON) from teamgrasp plan")->required();
  cmd->add_option("--motions", a->motions, "also check a motions file from teamgrasp motion (formats/README.md, \"Motions file\")");
  cmd->add_option("--step", a->motion_options.step, "m: with --motions, the largest move of any point between checked states")
      ->check(CLI::Range(0.001, 0.1))
      ->capture_default_str();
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
    validate::MotionReport mrep;
    if (!a->motions.empty()) {
      a->motion_options.pad_tolerance = a->options.pad_tolerance;
      mrep = validate::validate_motions(pb, plan, formats::read_motions(a->motions), a->motion_options);
    }
    const bool valid = rep.valid && (a->motions.empty() || mrep.valid);
    if (a->json) {
      nlohmann::json j{{"valid", valid}, {"checks", rep.checks}, {"violations", rep.violations}};
      if (!a->motions.empty())
        j["motions"] = {{"valid", mrep.valid},
                        {"poses", mrep.poses},
                        {"checks", mrep.checks},
                        {"min_clearance_m", mrep.min_clearance},
                        {"violations", mrep.violations}};
      std::cout << j.dump(2) << "\n";
      return valid ? kOk : kNoSolution;
    }
    std::cout << "validate   " << a->plan << " against " << a->problem << "\n";
    std::cout << "checks     " << rep.checks << " (FCL on the URDF's geometry, KDL kinematics, the team)\n";
    for (const auto& v : rep.violations) std::cout << "  " << v << "\n";
    std::cout << (rep.valid ? "valid" : "INVALID: " + std::to_string(real) + " violation(s)") << "\n";
    if (!a->motions.empty()) {
      std::cout << "motions    " << a->motions << ": " << mrep.poses << " poses checked (at most " << a->motion_options.step
                << " m apart), " << mrep.checks << " checks; least clearance to another robot " << mrep.min_clearance << " m\n";
      for (const auto& v : mrep.violations) std::cout << "  " << v << "\n";
      std::cout << (mrep.valid ? "motions valid" : "motions INVALID: " + std::to_string(mrep.violations.size()) + " violation(s)") << "\n";
    }
    return valid ? kOk : kNoSolution;
  };
}

}  // namespace teamgrasp::cli
