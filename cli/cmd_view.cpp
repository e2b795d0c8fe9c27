// `teamgrasp view PROBLEM.json PLAN.json [--motions M] -o plan.html`: one self-contained
// HTML page of a plan (viewer/README.md): the plan's glTF scene
// (render/gltf.hpp) and the viewer's metadata inlined into the page of
// viewer/viewer_page.hpp with three.js bundled. This file parses, loads and writes.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/atomic_write.hpp"
#include "formats/input_hash.hpp"
#include "formats/motions.hpp"
#include "formats/output_path.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "render/gltf.hpp"
#include "render/scene.hpp"
#include "validate/motions.hpp"
#include "viewer/viewer_page.hpp"

namespace teamgrasp::cli {

namespace {
struct ViewArgs {
  std::string problem, plan, output, title, motions;
  std::vector<std::string> package_path;
};

std::string human_size(std::size_t bytes) {
  char buf[32];
  if (bytes >= 1000 * 1000) std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  else if (bytes >= 1000) std::snprintf(buf, sizeof buf, "%.0f kB", bytes / 1e3);
  else std::snprintf(buf, sizeof buf, "%zu bytes", bytes);
  return buf;
}
}  // namespace

std::function<int()> add_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand(
      "view", "Write a plan as one self-contained HTML page with a 3-D viewer (three.js " +
                  std::string(viewer::three_version()) + " bundled, the glTF scene embedded)");
  cmd->footer(
      "The page shows every operation's robots posed at their bases and joint values and its parts,\n"
      "the floor and obstacles, with orbit controls, a slider and list to step through the operations\n"
      "(or all of them), each input's robot, type, base pose and joint values, the robots that carry\n"
      "an assembly on, and the set-down frames of every regrasp. It opens from the file system in a\n"
      "current browser (WebGL) and needs no network.");
  cmd->add_option("problem", a->problem, "problem file (JSON)")->required();
  cmd->add_option("plan", a->plan, "plan file (JSON) from teamgrasp plan")->required();
  cmd->add_option("-o,--output", a->output, "HTML file to write (written to a temporary file, then renamed)")
      ->required();
  cmd->add_option("--title", a->title, "the page's title (default: the problem's name)");
  cmd->add_option("--motions", a->motions,
                  "a motions file from teamgrasp motion: the page also plays the team through the whole assembly "
                  "(play, pause, scrub, speed)");
  cmd->add_option("--package-path", a->package_path, "directory searched for package:// URIs (repeatable)");
  return [a]() -> int {
    formats::LoadOptions lo;
    lo.package_path = a->package_path;
    lo.visuals = true;  // the page shows the robots' visual meshes
    const formats::Problem pb = formats::load_problem(a->problem, lo);
    print_mesh_repairs(pb);  // and the visual meshes drawn with collision geometry instead
    const formats::PlanFile plan = formats::read_plan(a->plan);
    {
      // The output must be none of the inputs, in a folder that exists: checked before any work.
      const auto files = formats::input_files(pb);
      std::vector<std::string> inputs(files.begin(), files.end());
      inputs.push_back(a->problem);
      inputs.push_back(a->plan);
      if (!a->motions.empty()) inputs.push_back(a->motions);
      formats::check_output_path(a->output, inputs);
    }
    if (!plan.has_plan) {
      // As validate: a plan without an assignment is "no solution" (exit 1).
      std::cerr << "teamgrasp: no solution: " << a->plan << ": the plan holds no assignment (status " << plan.status
                << (plan.reason.empty() ? "" : ": " + plan.reason) << "): there is nothing to show\n";
      return kNoSolution;
    }
    formats::MotionsFile motions;
    std::vector<std::vector<formats::MotionPartPose>> parts;
    render::SceneOptions so;
    if (!a->motions.empty()) {
      motions = formats::read_motions(a->motions);
      parts = validate::replay_parts(pb, plan, motions);
      so.motion_nodes = true;
    }
    const render::PlanScene scene = render::build_scene(pb, plan, so);
    const std::vector<std::uint8_t> glb = render::export_glb(scene);
    const render::MotionView mv{&pb, &motions, &parts};
    const std::string metadata = render::viewer_metadata(plan, scene, a->motions.empty() ? nullptr : &mv);
    const std::string title = a->title.empty() ? scene.title : a->title;
    const std::string html = viewer::page(title, glb, metadata);
    formats::write_file_atomically(a->output, html);
    std::cout << "wrote " << a->output << " (" << human_size(html.size()) << ": " << scene.operations.size()
              << " operation(s), " << scene.regrasps.size() << " regrasp frame(s), glTF " << human_size(glb.size())
              << ", three.js " << viewer::three_version() << ")\n"
              << "open it in a browser (file://, no network needed)\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
