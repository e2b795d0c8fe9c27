// `teamgrasp check PROBLEM.json [--json]`: load, validate, summarise.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/error.hpp"
#include "formats/problem.hpp"
#include "precompute/estimate.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::cli {

namespace {

struct CheckArgs {
  std::string problem;
  bool json = false;
  std::string resolution = "default", max_memory;
  std::vector<std::string> package_path;
};

/// Per operation: robots its inputs need, and robots carrying an earlier
/// output through it when every possible transfer is kept (the output of p
/// consumed by c > p + 1 is carried through every operation strictly between).
struct Demand {
  int inputs = 0, carriers = 0;
  int total() const { return inputs + carriers; }
};

std::vector<Demand> demand(const formats::Problem& pb) {
  std::vector<Demand> d(pb.operations.size());
  for (std::size_t o = 0; o < pb.operations.size(); ++o) d[o].inputs = static_cast<int>(pb.operations[o].inputs.size());
  for (const auto& t : pb.transfers)
    for (int o = t.producer + 1; o < t.consumer; ++o) ++d[o].carriers;
  return d;
}

bool any_payload(const formats::Problem& pb) {
  for (const auto& t : pb.types)
    if (t.payload) return true;
  return false;
}

nlohmann::json robots_json(const formats::Problem& pb) {
  using nlohmann::json;
  const auto& r = pb.robot;
  json joints = json::array();
  for (int ji : r.arm_joints) {
    const auto& j = r.joints[ji];
    joints.push_back({{"name", j.name}, {"type", formats::to_string(j.type)}, {"lower", j.lower}, {"upper", j.upper}});
  }
  return {{"count", pb.robot_count},
          {"model", r.urdf_path},
          {"name", r.name},
          {"dof", r.dof()},
          {"base_dof", 3},
          {"links", r.links.size()},
          {"arm_root", r.links[r.arm_root_link].name},
          {"tip", r.links[r.tip_link].name},
          {"joints", joints},
          {"opening", {r.opening_min, r.opening_max}}};
}

nlohmann::json types_json(const formats::Problem& pb) {
  using nlohmann::json;
  json types = json::array();
  for (const auto& t : pb.types)
    types.push_back({{"name", t.name},
                     {"count", t.count},
                     {"first_index", t.first_index},
                     {"model", t.model.urdf_path},
                     {"robot", t.model.name},
                     {"dof", t.model.dof()},
                     {"opening", {t.model.opening_min, t.model.opening_max}},
                     {"payload", t.payload ? json(*t.payload) : json(nullptr)},
                     {"pointer", t.pointer}});
  return types;
}

// Per operation: its demand, who can hold each input, whether the team staffs it.
nlohmann::json demand_json(const formats::Problem& pb, int& peak) {
  using nlohmann::json;
  json dem = json::array();
  const auto d = demand(pb);
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const auto& op = pb.operations[o];
    json ins = json::array();
    for (std::size_t k = 0; k < op.inputs.size(); ++k) {
      json can = json::array();
      for (std::size_t t = 0; t < pb.types.size(); ++t)
        if (pb.type_can_hold(static_cast<int>(t), static_cast<int>(o), static_cast<int>(k))) can.push_back(pb.types[t].name);
      ins.push_back({{"input", op.inputs[k]}, {"mass", pb.input_mass(static_cast<int>(o), static_cast<int>(k))},
                     {"types", can}});
    }
    const std::string why = team_shortfall(pb, static_cast<int>(o));
    dem.push_back({{"operation", op.name},
                   {"inputs", d[o].inputs},
                   {"carriers_if_all_transfers", d[o].carriers},
                   {"total_if_all_transfers", d[o].total()},
                   {"holders", ins},
                   {"staffable", why.empty()}});
    peak = std::max(peak, d[o].total());
  }
  return dem;
}

nlohmann::json summary_json(const formats::Problem& pb) {
  using nlohmann::json;
  json parts = json::array();
  for (const auto& p : pb.parts) {
    json kinds = json::array();
    for (const auto& s : p.shapes) kinds.push_back(formats::to_string(s.kind));
    parts.push_back({{"name", p.name}, {"shapes", kinds}, {"repairs", p.repairs}, {"convex_hull", p.convex_hull}});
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
  int peak = 0;
  json dem = demand_json(pb, peak);
  return {
      {"problem", pb.path},
      {"types", types_json(pb)},
      {"team_size", pb.robot_count},
      {"demand", dem},
      {"peak_demand_if_all_transfers", peak},
      {"units", pb.units},
      {"robots", robots_json(pb)},
      {"parts", parts},
      {"operations", ops},
      {"variables", pb.variables.size()},
      {"variable_list", vars},
      {"transfers", pb.transfers.size()},
      {"transfer_list", transfers},
  };
}

void print_types_text(const formats::Problem& pb) {
  for (const auto& rt : pb.types) {
    const auto& r = rt.model;
    std::cout << (pb.types.size() > 1 ? "type        " : "robots      ") << rt.count << " x " << rt.name;
    if (rt.name != r.name) std::cout << " [" << r.name << "]";
    std::cout << " (" << r.urdf_path << ")";
    if (pb.types.size() > 1)
      std::cout << ", robots " << rt.first_index << ".." << rt.first_index + rt.count - 1;
    std::cout << ", payload ";
    if (rt.payload) std::cout << *rt.payload << " kg\n";
    else std::cout << "unlimited\n";
    std::cout << "            planar base (x, y, yaw) on " << r.links[0].name << ", arm "
              << r.links[r.arm_root_link].name << " -> " << r.links[r.tip_link].name << ", "
              << r.dof() << " DOF, " << r.links.size() << " links, gripper opening ["
              << r.opening_min << ", " << r.opening_max << "] m\n";
    std::size_t width = 15;  // the longest joint name, so that the columns line up
    for (int ji : r.arm_joints) width = std::max(width, r.joints[ji].name.size());
    for (int ji : r.arm_joints) {
      const auto& j = r.joints[ji];
      std::cout << "            " << std::left << std::setw(static_cast<int>(width + 1)) << j.name << std::setw(11)
                << formats::to_string(j.type) << "[" << std::fixed << std::setprecision(4) << j.lower
                << ", " << j.upper << "]\n";
      std::cout.unsetf(std::ios::fixed);
      std::cout << std::setprecision(6);
    }
  }
}

void print_text(const formats::Problem& pb) {
  std::cout << "problem     " << pb.path << "\n";
  if (pb.types.size() > 1) std::cout << "team        " << pb.robot_count << " robots: " << team_summary(pb) << "\n";
  print_types_text(pb);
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
  std::cout << "demand      robots per operation: inputs + carriers passing through when every transfer is kept\n";
  const auto d = demand(pb);
  int peak = 0;
  const bool masses = any_payload(pb);
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const auto& op = pb.operations[o];
    std::cout << "            " << o + 1 << ". " << op.name << ": " << d[o].inputs << " inputs + " << d[o].carriers
              << " carriers = " << d[o].total() << " of " << pb.robot_count << "\n";
    peak = std::max(peak, d[o].total());
    if (pb.types.size() > 1 || masses)
      for (std::size_t k = 0; k < op.inputs.size(); ++k) {
        std::cout << "               " << std::left << std::setw(16) << op.inputs[k] << std::right;
        if (masses) std::cout << pb.input_mass(static_cast<int>(o), static_cast<int>(k)) << " kg, ";
        std::string who;
        for (std::size_t t = 0; t < pb.types.size(); ++t)
          if (pb.type_can_hold(static_cast<int>(t), static_cast<int>(o), static_cast<int>(k)))
            who += (who.empty() ? "" : ", ") + pb.types[t].name;
        std::cout << (who.empty() ? "no type can hold it (payload)" : "held by " + who) << "\n";
      }
  }
  std::cout << "            peak " << peak << " of " << pb.robot_count << " robots when every transfer is kept\n";
  std::cout << "variables   " << pb.variables.size() << " (one per operation input)\n";
  std::cout << "transfers   " << pb.transfers.size() << " possible\n";
  for (const auto& t : pb.transfers)
    std::cout << "            " << pb.operations[t.producer].output << ": " << pb.operations[t.producer].name
              << " -> " << pb.operations[t.consumer].name << "\n";
}

std::uint64_t parse_max_memory(const std::string& text) {
  if (text.empty()) return 0;
  try {
    return precompute::parse_bytes(text);
  } catch (const std::invalid_argument& e) {
    throw formats::InputError("--max-memory", "", e.what());
  }
}

void print_summary(const formats::Problem& pb, const CheckArgs& args, const precompute::WorkEstimate& est) {
  if (args.json) {
    auto j = summary_json(pb);
    j["estimate"] = {{"resolution", args.resolution},     {"memory_bytes", est.memory_bytes},
                     {"cache_bytes", est.cache_bytes},     {"grasp_samples", est.grasp_samples},
                     {"grasp_candidates", est.grasp_candidates}, {"base_poses_per_grasp", est.base_candidates},
                     {"values", est.values},               {"pair_tables", est.tables},
                     {"seconds", est.seconds},             {"threads", est.threads}};
    std::cout << j.dump(2) << "\n";
  } else {
    print_text(pb);
    std::cout << "estimate    precompute --resolution " << args.resolution << ": " << precompute::describe(est) << "\n";
  }
}

// A link fixed to the base below the floor: the base height is likely wrong.
void warn_base_below_floor(const formats::Problem& pb) {
  for (const auto& rt : pb.types) {
    const auto below = formats::base_shapes_below_floor(rt.model);
    double deepest = 0;
    for (const auto& b : below) {
      std::ostringstream os;
      os << std::setprecision(4) << b.depth;
      std::cerr << "teamgrasp: warning: " << pb.path << ": robot type \"" << rt.name << "\": link \"" << b.link
                << "\" (fixed to the base) lies " << os.str() << " m below the floor (z < 0) at the base pose\n";
      deepest = std::max(deepest, b.depth);
    }
    if (below.empty()) continue;
    std::ostringstream h;
    h << std::setprecision(6) << rt.model.base_height + deepest;
    std::cerr << "teamgrasp: warning: " << pb.path << ": the base link \"" << rt.model.links[0].name
              << "\" is placed at z = " << rt.model.base_height
              << "; if it is not at the wheel contact, give its height above the floor: \"height\": " << h.str()
              << " in " << (rt.pointer == "/" ? std::string("/robots") : rt.pointer) << "/base\n";
  }
}

// The gripper as the URDF models it, against the declaration.
void report_grippers(const formats::Problem& pb, bool json) {
  for (const auto& rt : pb.types) {
    const auto g = formats::measure_gripper(rt.model);
    if (!g.measured) {
      if (!json) std::cout << "gripper     " << rt.name << ": not measured (" << g.why << ")\n";
    } else if (!json) {
      std::ostringstream os;
      os << std::fixed << std::setprecision(1) << "gripper     " << rt.name << ": pads " << g.gap_lower * 1000
         << " mm apart at the finger joints' lower limits, " << g.gap_upper * 1000 << " mm at their upper limits"
         << " (declared opening " << rt.model.opening_min * 1000 << " .. " << rt.model.opening_max * 1000
         << " mm); pads span " << g.pad_z_lo * 1000 << " .. " << g.pad_z_hi * 1000
         << " mm along the approach about the tool point\n";
      std::cout << os.str();
    }
    for (const auto& w : g.warnings)
      std::cerr << "teamgrasp: warning: " << pb.path << ": robot type \"" << rt.name << "\": gripper: " << w << "\n";
  }
}

// One variable's row of the grip force table; `some` tells whether a type's
// declared force (or no check) holds it.
std::string grip_force_row(const formats::Problem& pb, std::size_t v, const std::vector<double>& need, bool& some) {
  std::ostringstream row;
  row << "            " << std::left << std::setw(28) << pb.variables[v].name << std::right;
  some = false;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto& rt = pb.types[t];
    row << "  " << rt.name << " ";
    if (!pb.type_can_hold(static_cast<int>(t), pb.variables[v].operation, pb.variables[v].input)) {
      row << "(payload)";
      continue;
    }
    std::ostringstream value;
    if (std::isinf(need[t])) value << "none";
    else value << std::fixed << std::setprecision(1) << need[t];
    row << value.str();
    if (rt.grip_force) {
      std::ostringstream of;
      of << *rt.grip_force;
      row << " of " << of.str();
    }
    else row << (rt.force_declared ? " (no check)" : "");
    some = some || !rt.grip_force || need[t] <= *rt.grip_force;
  }
  return row.str();
}

// The grip force each input needs: per variable and type, the least squeeze
// per pad at which some grasp holds its weight (formats/README.md, "Grasp
// wrench"), from the grasps of the default resolution.
void grip_force_table(const formats::Problem& pb, bool json) {
  bool massive = false;
  for (const auto& p : pb.parts) massive = massive || p.mass.value_or(0.0) > 0;
  if (!massive) return;
  const auto grasps = precompute::run_grasp_stage(pb, precompute::PrecomputeOptions{});
  const auto need = precompute::least_grip_forces(pb, grasps);
  if (!json) std::cout << "grip force  per input, the least squeeze per pad at which some grasp holds its weight (N)\n";
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    bool any_grasp = false;
    for (std::size_t t = 0; t < pb.types.size(); ++t)
      for (const auto& pp : pb.input_parts(pb.variables[v].operation, pb.variables[v].input))
        any_grasp = any_grasp || !grasps.grasps[t * pb.parts.size() + pp.part].empty();
    bool some = false;
    const std::string row = grip_force_row(pb, v, need[v], some);
    if (!json) std::cout << row << "\n";
    if (!some && any_grasp)
      std::cerr << "teamgrasp: warning: " << pb.path << ": " << pb.variables[v].name
                << ": no robot type's declared gripper force holds it with any grasp (see the grip force table of check)\n";
  }
}

// Visual against collision geometry, per link (a mesh turned on its side).
void warn_visuals(const formats::Problem& pb, const std::string& problem, const formats::LoadOptions& opt) {
  try {
    formats::LoadOptions vopt = opt;
    vopt.visuals = true;
    const formats::Problem pv = formats::load_problem(problem, vopt);
    print_robot_warnings(pv);
    for (const auto& rt : pv.types)
      for (const auto& m : formats::visual_collision_mismatches(rt.model)) {
        std::ostringstream os;
        os << std::setprecision(2) << m.iou;
        std::cerr << "teamgrasp: warning: " << pb.path << ": robot type \"" << rt.name << "\": link \"" << m.link
                  << "\": its visual geometry (" << m.visual << ") and its collision geometry (" << m.collision
                  << ") overlap little (intersection over union " << os.str()
                  << " of their link-frame boxes): is one of them turned, scaled or placed wrongly?\n";
      }
  } catch (const std::exception& e) {
    std::cerr << "teamgrasp: warning: " << pb.path << ": the robots' visual geometry could not be loaded (" << e.what()
              << "); render, export and view need it\n";
  }
}

int run_check(const CheckArgs& args) {
  formats::LoadOptions opt;
  opt.package_path = args.package_path;
  const formats::Problem pb = formats::load_problem(args.problem, opt);
  // The precompute's work and memory, before anything samples.
  precompute::PrecomputeOptions popt;
  popt.resolution = precompute::parse_resolution(args.resolution);
  const auto est = precompute::estimate_work(pb, popt);
  const std::uint64_t max = parse_max_memory(args.max_memory);
  print_summary(pb, args, est);
  print_mesh_repairs(pb);
  warn_base_below_floor(pb);
  report_grippers(pb, args.json);
  // Refused here, after the summary and the cheap checks, before the grip
  // forces below sample the grasps (at a problem's documented minimum
  // steps, the very work the estimate warns of).
  precompute::check_memory(pb, est, precompute::memory_limit(max, est.threads), max != 0);
  grip_force_table(pb, args.json);
  warn_visuals(pb, args.problem, opt);
  int rc = kOk;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const std::string why = team_shortfall(pb, static_cast<int>(o));
    if (why.empty()) continue;
    std::cerr << "teamgrasp: no solution: " << pb.path << ": " << why << "\n";
    rc = kNoSolution;
  }
  return static_cast<int>(rc);
}

}  // namespace

std::function<int()> add_check(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  auto* cmd = app.add_subcommand("check", "Load and validate a problem file and print a summary");
  cmd->add_option("problem", args->problem, "problem file (JSON)")->required();
  cmd->add_flag("--json", args->json, "print the summary as one JSON object");
  cmd->add_option("--package-path", args->package_path,
                  "directory searched for package:// URIs (repeatable; TEAMGRASP_PACKAGE_PATH too)");
  cmd->add_option("--resolution", args->resolution, "the precompute's sampling preset the estimate is for")
      ->check(CLI::IsMember({"coarse", "default", "fine"}));
  cmd->add_option("--max-memory", args->max_memory,
                  "refuse (exit 2) when the precompute's memory estimate is above SIZE (800M, 4G; default: the memory "
                  "available and the process's ulimit)");
  return [args]() { return run_check(*args); };
}

}  // namespace teamgrasp::cli
