// `teamgrasp check PROBLEM.json [--json]`: load, validate, summarise.
#include <CLI/CLI.hpp>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::cli {

namespace {

struct CheckArgs {
  std::string problem;
  bool json = false;
  std::vector<std::string> package_path;
};

nlohmann::json summary_json(const formats::Problem& pb) {
  using nlohmann::json;
  const auto& r = pb.robot;
  json joints = json::array();
  for (int ji : r.arm_joints) {
    const auto& j = r.joints[ji];
    joints.push_back({{"name", j.name}, {"type", formats::to_string(j.type)}, {"lower", j.lower}, {"upper", j.upper}});
  }
  json parts = json::array();
  for (const auto& p : pb.parts) {
    json kinds = json::array();
    for (const auto& s : p.shapes) kinds.push_back(formats::to_string(s.kind));
    parts.push_back({{"name", p.name}, {"shapes", kinds}});
  }
  json ops = json::array();
  for (const auto& o : pb.operations)
    ops.push_back({{"name", o.name}, {"inputs", o.inputs}, {"output", o.output}, {"robots_needed", o.inputs.size()}});
  json vars = json::array();
  for (const auto& v : pb.variables)
    vars.push_back({{"name", v.name}, {"operation", pb.operations[v.operation].name},
                    {"input", pb.operations[v.operation].inputs[v.input]}});
  json transfers = json::array();
  for (const auto& t : pb.transfers)
    transfers.push_back({{"assembly", pb.operations[t.producer].output},
                         {"from", pb.operations[t.producer].name},
                         {"to", pb.operations[t.consumer].name}});
  return {
      {"problem", pb.path},
      {"units", pb.units},
      {"robots",
       {{"count", pb.robot_count},
        {"model", r.urdf_path},
        {"name", r.name},
        {"dof", r.dof()},
        {"base_dof", 3},
        {"links", r.links.size()},
        {"arm_root", r.links[r.arm_root_link].name},
        {"tip", r.links[r.tip_link].name},
        {"joints", joints},
        {"opening", {r.opening_min, r.opening_max}}}},
      {"parts", parts},
      {"operations", ops},
      {"variables", pb.variables.size()},
      {"variable_list", vars},
      {"transfers", pb.transfers.size()},
      {"transfer_list", transfers},
  };
}

void print_text(const formats::Problem& pb) {
  const auto& r = pb.robot;
  std::cout << "problem     " << pb.path << "\n";
  std::cout << "robots      " << pb.robot_count << " x " << r.name << " (" << r.urdf_path << ")\n";
  std::cout << "            planar base (x, y, yaw) on " << r.links[0].name << ", arm "
            << r.links[r.arm_root_link].name << " -> " << r.links[r.tip_link].name << ", "
            << r.dof() << " DOF, " << r.links.size() << " links, gripper opening ["
            << r.opening_min << ", " << r.opening_max << "] m\n";
  for (int ji : r.arm_joints) {
    const auto& j = r.joints[ji];
    std::cout << "            " << std::left << std::setw(16) << j.name << std::setw(11)
              << formats::to_string(j.type) << "[" << std::fixed << std::setprecision(4) << j.lower
              << ", " << j.upper << "]\n";
    std::cout.unsetf(std::ios::fixed);
    std::cout << std::setprecision(6);
  }
  std::cout << "parts       " << pb.parts.size() << "\n";
  for (const auto& p : pb.parts) {
    std::cout << "            " << std::left << std::setw(16) << p.name << p.shapes.size() << " shape(s)\n";
  }
  std::cout << "operations  " << pb.operations.size() << "\n";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const auto& op = pb.operations[o];
    std::cout << "            " << o + 1 << ". " << op.name << ": ";
    for (std::size_t k = 0; k < op.inputs.size(); ++k) std::cout << (k ? " + " : "") << op.inputs[k];
    std::cout << " -> " << op.output << " (" << op.inputs.size() << " robots)\n";
  }
  std::cout << "variables   " << pb.variables.size() << " (one per operation input)\n";
  std::cout << "transfers   " << pb.transfers.size() << " possible\n";
  for (const auto& t : pb.transfers)
    std::cout << "            " << pb.operations[t.producer].output << ": " << pb.operations[t.producer].name
              << " -> " << pb.operations[t.consumer].name << "\n";
}

}  // namespace

std::function<int()> add_check(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  auto* cmd = app.add_subcommand("check", "Load and validate a problem file and print a summary");
  cmd->add_option("problem", args->problem, "problem file (JSON)")->required();
  cmd->add_flag("--json", args->json, "print the summary as one JSON object");
  cmd->add_option("--package-path", args->package_path,
                  "directory searched for package:// URIs (repeatable; TEAMGRASP_PACKAGE_PATH too)");
  return [args]() {
    formats::LoadOptions opt;
    opt.package_path = args->package_path;
    const formats::Problem pb = formats::load_problem(args->problem, opt);
    if (args->json) std::cout << summary_json(pb).dump(2) << "\n";
    else print_text(pb);
    return static_cast<int>(kOk);
  };
}

}  // namespace teamgrasp::cli
