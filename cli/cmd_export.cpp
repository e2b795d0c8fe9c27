// `teamgrasp export --minizinc CACHE.tgc DIR`: the cache's CSP for a general
// solver. Writes DIR/teamgrasp.mzn (the model, specific to the cache's
// variables and tables) and DIR/teamgrasp.dzn (the data: allowed value pairs
// per collision table and grasp keys per variable); the objective is the
// number of regrasps. The team is part of the model: robot types per value
// and, per operation and type, inputs plus carriers within the count.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "formats/atomic_write.hpp"
#include "formats/input_hash.hpp"
#include "formats/output_path.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "planner/csp.hpp"
#include "render/gltf.hpp"

namespace teamgrasp::cli {

namespace {
struct ExportArgs {
  std::string cache, dir;
  bool minizinc = false, gltf = false;
  std::vector<std::string> args, package_path;
};
}  // namespace

/// Writes the MiniZinc model and data of a CSP; returns the number of allowed tuples.
std::uint64_t export_minizinc(const planner::Csp& csp, const std::string& dir) {
  std::ostringstream mzn, dzn;
  const int V = csp.variable_count();
  mzn << "% teamgrasp CSP exported from a cache: one variable per operation input,\n"
         "% values 1..n (cache value index + 1); collision constraints as tables of\n"
         "% allowed pairs; transfer choices t[c] (0 = regrasp, i = the i-th variable\n"
         "% of the producing operation keeps its grasp); minimise the regrasps.\n"
         "include \"table.mzn\";\n";
  mzn << "int: V = " << V << ";\narray[1..V] of int: n;\narray[1..V] of var 1..max(n): x;\n";
  mzn << "constraint forall(v in 1..V)(x[v] <= n[v]);\n";
  dzn << "n = [";
  for (int v = 0; v < V; ++v) dzn << (v ? ", " : "") << csp.variable(v).size;
  dzn << "];\n";
  std::uint64_t tuples = 0;
  int table = 0;
  for (int a = 0; a < V; ++a)
    for (int b = a + 1; b < V; ++b) {
      if (!csp.linked(a, b)) continue;
      ++table;
      mzn << "array[int, 1..2] of int: T" << table << ";\nconstraint table([x[" << a + 1 << "], x[" << b + 1 << "]], T"
          << table << ");  % " << csp.variable(a).name << " x " << csp.variable(b).name << "\n";
      dzn << "T" << table << " = [|";
      bool first = true;
      for (std::uint32_t i = 0; i < csp.variable(a).size; ++i)
        for (std::uint32_t j = 0; j < csp.variable(b).size; ++j)
          if (csp.compatible(a, i, b, j)) {
            dzn << (first ? " " : " | ") << i + 1 << ", " << j + 1;
            first = false;
            ++tuples;
          }
      dzn << " |];\n";
    }
  for (int v = 0; v < V; ++v) {
    mzn << "array[int] of int: G" << v + 1 << ";  % grasp keys of " << csp.variable(v).name << "\n";
    dzn << "G" << v + 1 << " = [";
    for (std::uint32_t i = 0; i < csp.variable(v).size; ++i) dzn << (i ? "," : "") << csp.variable(v).grasp[i];
    dzn << "];\n";
  }
  const auto& targets = csp.transfer_targets();
  mzn << "array[1.." << targets.size() << "] of var int: t;\n";
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const int c = targets[k];
    const auto opts = csp.transfer_options(c);
    mzn << "constraint t[" << k + 1 << "] in 0.." << opts.size() << ";  % into " << csp.variable(c).name << "\n";
    for (std::size_t i = 0; i < opts.size(); ++i)
      mzn << "constraint t[" << k + 1 << "] = " << i + 1 << " -> G" << opts[i].source + 1 << "[x[" << opts[i].source + 1
          << "]] = G" << c + 1 << "[x[" << c + 1 << "]];\n";
  }
  // The team: the robot type of every value; at every operation, per type,
  // its inputs of that type plus the carriers of that type passing through
  // (a kept transfer into a later operation, its source's type) fit the count.
  mzn << "% Team: " << csp.type_count() << " robot type(s); Y<v> = the type (1-based) of each value of variable v.\n";
  mzn << "int: NT = " << csp.type_count() << ";\narray[1..NT] of int: team;\n";
  dzn << "team = [";
  for (int t = 0; t < csp.type_count(); ++t) dzn << (t ? ", " : "") << csp.team_type(t).count;
  dzn << "];  % ";
  for (int t = 0; t < csp.type_count(); ++t) dzn << (t ? ", " : "") << csp.team_type(t).name;
  dzn << "\n";
  for (int v = 0; v < V; ++v) {
    mzn << "array[int] of int: Y" << v + 1 << ";\n";
    dzn << "Y" << v + 1 << " = [";
    for (std::uint32_t i = 0; i < csp.variable(v).size; ++i) dzn << (i ? "," : "") << csp.variable(v).type[i] + 1;
    dzn << "];\n";
  }
  std::vector<int> target_index(V, -1);
  for (std::size_t k = 0; k < targets.size(); ++k) target_index[targets[k]] = static_cast<int>(k);
  for (int o = 0; o < csp.operation_count(); ++o) {
    mzn << "constraint forall(r in 1..NT)(0";
    for (int k = 0; k < csp.operation(o).variable_count; ++k) {
      const int v = csp.operation(o).first_variable + k;
      mzn << " + bool2int(Y" << v + 1 << "[x[" << v + 1 << "]] = r)";
    }
    for (int c : csp.spanning(o)) {
      const auto opts = csp.transfer_options(c);
      for (std::size_t i = 0; i < opts.size(); ++i)
        mzn << " + bool2int(t[" << target_index[c] + 1 << "] = " << i + 1 << " /\\ Y" << opts[i].source + 1 << "[x["
            << opts[i].source + 1 << "]] = r)";
    }
    mzn << " <= team[r]);  % robots at " << csp.operation(o).name << "\n";
  }
  mzn << "var int: regrasps = sum(k in index_set(t))(bool2int(t[k] = 0));\n";
  mzn << "solve minimize regrasps;\n";
  mzn << "output [\"regrasps=\\(regrasps)\\n\", \"x=\\(x)\\n\", \"t=\\(t)\\n\"];\n";
  // Both files whole or neither: the data first, then the model; a model that
  // cannot be written takes the new data file with it.
  formats::write_file_atomically(dir + "/teamgrasp.dzn", dzn.str());
  try {
    formats::write_file_atomically(dir + "/teamgrasp.mzn", mzn.str());
  } catch (...) {
    std::remove((dir + "/teamgrasp.dzn").c_str());
    throw;
  }
  return tuples;
}

std::function<int()> add_export(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand("export",
                                 "Export a cache's CSP for a general solver (--minizinc CACHE DIR), or a plan as a "
                                 "glTF 2.0 scene (--gltf PROBLEM PLAN OUT.glb)");
  auto* mz = cmd->add_flag("--minizinc", a->minizinc, "MiniZinc model and data of a cache: teamgrasp.mzn, teamgrasp.dzn in DIR");
  auto* gl = cmd->add_flag("--gltf", a->gltf,
                           "the plan as one glTF 2.0 binary scene: a node per operation (robots named after the plan's "
                           "robots, inputs after the operation's inputs), the environment, the regrasp set-downs");
  mz->excludes(gl);
  cmd->add_option("args", a->args, "--minizinc: CACHE.tgc DIR; --gltf: PROBLEM.json PLAN.json OUT.glb")->required();
  cmd->add_option("--package-path", a->package_path, "--gltf: folder searched for package:// URIs (repeatable)");
  return [a, cmd]() -> int {
    if (a->minizinc == a->gltf)
      throw formats::InputError("export", "", "say what to export: --minizinc CACHE DIR or --gltf PROBLEM PLAN OUT.glb");
    if (a->gltf) {
      if (a->args.size() != 3)
        throw formats::InputError("export", "", "--gltf takes PROBLEM.json PLAN.json OUT.glb");
      const std::string &problem = a->args[0], &plan = a->args[1], &out = a->args[2];
      formats::LoadOptions lo;
      lo.package_path = a->package_path;
      lo.visuals = true;
      const auto pb = formats::load_problem(problem, lo);
      const auto files = formats::input_files(pb);
      std::vector<std::string> inputs(files.begin(), files.end());
      inputs.push_back(problem);
      inputs.push_back(plan);
      formats::check_output_path(out, inputs);
      const auto pf = formats::read_plan(plan);
      const auto scene = render::build_scene(pb, pf);
      const auto bytes = render::export_glb(scene);
      formats::write_file_atomically(out, std::string(bytes.begin(), bytes.end()));
      std::size_t nodes = 0;
      for (const auto& v : scene.operations) nodes += render::flatten(v.root).size();
      std::cout << "wrote " << out << " (" << bytes.size() / 1024 << " KiB: " << scene.operations.size() << " operations, "
                << scene.regrasps.size() << " regrasp set-downs, " << scene.meshes.size() << " meshes for " << nodes
                << " robot and part shapes)\n";
      return kOk;
    }
    if (a->args.size() != 2) throw formats::InputError("export", "", "--minizinc takes CACHE.tgc DIR");
    a->cache = a->args[0];
    a->dir = a->args[1];
    {
      std::error_code ec;
      std::filesystem::create_directories(a->dir, ec);
      if (ec) throw formats::InputError(a->dir, "", "cannot make the output folder: " + ec.message());
    }
    for (const char* f : {"/teamgrasp.mzn", "/teamgrasp.dzn"}) formats::check_output_path(a->dir + f, {a->cache});
    const auto reader = formats::CacheReader::open(a->cache);
    const auto csp = planner::Csp::from_cache(reader);
    const auto tuples = export_minizinc(csp, a->dir);
    std::cout << "wrote " << a->dir << "/teamgrasp.mzn and teamgrasp.dzn (" << csp.variable_count() << " variables, "
              << tuples << " allowed pairs)\n"
              << "solve with: minizinc --solver gecode " << a->dir << "/teamgrasp.mzn " << a->dir << "/teamgrasp.dzn\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
