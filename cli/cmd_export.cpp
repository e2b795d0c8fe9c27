// `teamgrasp export --minizinc CACHE.tgc DIR`: the cache's CSP for a general
// solver, DIR/teamgrasp.mzn (the model) and DIR/teamgrasp.dzn (the data),
// written by planner::minizinc_export (planner/minizinc.hpp describes the
// model: positive tables for the collision constraints, transfer tables over
// (source value, consumer value, kept), the team limits as a cardinality
// constraint per operation, minimise the regrasps, with a search annotation).
// `teamgrasp export --gltf PROBLEM PLAN OUT.glb`: a plan as a glTF scene.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <cstdio>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "formats/atomic_write.hpp"
#include "formats/input_hash.hpp"
#include "formats/output_path.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "planner/csp.hpp"
#include "planner/minizinc.hpp"
#include "render/gltf.hpp"

namespace teamgrasp::cli {

namespace {
struct ExportArgs {
  std::string cache, dir;
  bool minizinc = false, gltf = false;
  std::vector<std::string> args, package_path;
};
}  // namespace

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
      print_mesh_repairs(pb);  // and the visual meshes drawn with collision geometry instead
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
    const auto ex = planner::minizinc_export(csp);
    // Both files whole or neither: the data first, then the model; a model
    // that cannot be written takes the new data file with it.
    formats::write_file_atomically(a->dir + "/teamgrasp.dzn", ex.data);
    try {
      formats::write_file_atomically(a->dir + "/teamgrasp.mzn", ex.model);
    } catch (...) {
      std::remove((a->dir + "/teamgrasp.dzn").c_str());
      throw;
    }
    std::cout << "wrote " << a->dir << "/teamgrasp.mzn and teamgrasp.dzn (" << csp.variable_count() << " variables, "
              << ex.stats.collision_tuples << " allowed pairs in " << ex.stats.collision_tables << " collision tables, "
              << ex.stats.transfer_options << " transfer options)\n"
              << "solve with: minizinc --solver gecode " << a->dir << "/teamgrasp.mzn " << a->dir << "/teamgrasp.dzn\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
