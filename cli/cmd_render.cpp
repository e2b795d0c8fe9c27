// `teamgrasp render PROBLEM.json PLAN.json -o DIR`: ray-traced pictures of a
// plan: one PNG per operation, the overview, one per regrasp set-down.
#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/atomic_write.hpp"
#include "formats/error.hpp"
#include "formats/input_file.hpp"
#include "formats/input_hash.hpp"
#include "formats/output_path.hpp"
#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "render/raytrace.hpp"
#include "render/scene.hpp"
#include "validate/motions.hpp"

namespace teamgrasp::cli {

namespace {
struct RenderArgs {
  std::string problem, plan, dir, size = "1280x960", tile, camera, motions, transition;
  std::vector<std::string> operations, package_path;
  int threads = 0, frames = 8;
  bool no_labels = false, no_overview = false;
};

}  // namespace

std::function<int()> add_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand(
      "render",
      "Ray-traced pictures of a plan (Embree, all cores): DIR/<k>_<operation>.png per operation, DIR/overview.png "
      "(the operations side by side), DIR/regrasp_<assembly>_<operation>_<k>.png per regrasp set-down. Same inputs, "
      "same bytes at any thread count.");
  cmd->add_option("problem", a->problem, "problem file (.json)")->required();
  cmd->add_option("plan", a->plan, "plan file (.json) from `teamgrasp plan`")->required();
  cmd->add_option("-o,--output", a->dir, "output folder (made when missing)")->required();
  cmd->add_option("--size", a->size, "picture size WxH")->capture_default_str();
  cmd->add_option("--operation", a->operations, "only this operation's picture (repeatable); the overview keeps them all");
  cmd->add_option("--camera", a->camera, "camera ex,ey,ez,tx,ty,tz[,fov_deg] for every picture (default: framed per picture)");
  cmd->add_option("--tile", a->tile, "overview tile size WxH (default: half of --size)");
  cmd->add_option("--threads", a->threads, "threads (0: every core)")->check(CLI::Range(0, 1024));
  cmd->add_flag("--no-labels", a->no_labels, "no labels, title or legend");
  cmd->add_option("--motions", a->motions, "a motions file from teamgrasp motion: pictures of the team moving instead");
  cmd->add_option("--transition", a->transition, "with --motions: only this transition's moves (\"op1 -> op2\"; all when absent)");
  cmd->add_option("--frames", a->frames, "with --motions: pictures evenly over the moves")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_flag("--no-overview", a->no_overview, "skip the overview picture");
  cmd->add_option("--package-path", a->package_path, "folder searched for package:// URIs (repeatable)");
  return [a]() -> int {
    render::PlanPictures what;
    render::parse_size(a->size, "--size", what.options.width, what.options.height);
    if (!a->tile.empty()) render::parse_size(a->tile, "--tile", what.tile_width, what.tile_height);
    if (!a->camera.empty()) what.options.camera = render::parse_camera(a->camera);
    what.options.threads = a->threads;
    what.options.labels = !a->no_labels;
    what.operations = a->operations;
    what.overview = !a->no_overview;

    formats::LoadOptions lo;
    lo.package_path = a->package_path;
    lo.visuals = true;
    const auto pb = formats::load_problem(a->problem, lo);
    print_mesh_repairs(pb);  // and the visual meshes drawn with collision geometry instead
    const auto plan = formats::read_plan(a->plan);
    // Bounded work: one picture per operation, the overview and one per
    // regrasp set-down, at most limits::kPictures (formats/README.md, "Limits").
    {
      std::size_t pictures = plan.operations.size() + 1;
      for (const auto& rg : plan.regrasp_steps) pictures += rg.steps.size();
      if (pictures > formats::limits::kPictures)
        throw formats::InputError(a->plan, "/regrasp_steps",
                                  "the plan asks for " + std::to_string(pictures) + " pictures; render draws at most " +
                                      std::to_string(formats::limits::kPictures) + " (formats/README.md, \"Limits\")");
    }
    std::error_code ec;
    std::filesystem::create_directories(a->dir, ec);
    if (!std::filesystem::is_directory(a->dir))
      throw formats::InputError(a->dir, "", "cannot make the output folder" + (ec ? ": " + ec.message() : std::string()));
    const auto files = formats::input_files(pb);
    std::vector<std::string> inputs(files.begin(), files.end());
    inputs.push_back(a->problem);
    inputs.push_back(a->plan);

    formats::MotionsFile motions;
    std::vector<std::vector<formats::MotionPartPose>> parts;
    render::MotionFrames frames;
    render::SceneOptions so;
    if (!a->motions.empty()) {  // frames of the motions take the operations' place
      inputs.push_back(a->motions);
      motions = formats::read_motions(a->motions);
      parts = validate::replay_parts(pb, plan, motions);
      frames = {&motions, &parts, a->transition, a->frames};
      so.motion_frames = &frames;
      what.overview = false;
      what.operations.clear();
    }
    const auto scene = render::build_scene(pb, plan, so);
    if (what.options.labels && render::label_font().empty())
      std::cerr << "teamgrasp: warning: no TrueType font for labels (install fonts-dejavu-core or set TEAMGRASP_FONT); "
                   "pictures have no text\n";
    const bool tty = stderr_is_tty();
    const auto t0 = std::chrono::steady_clock::now();
    const auto pictures = render::render_plan(scene, what, [&](const std::string& file) {
      if (tty) std::cerr << "render: " << file << " ...\n";
    });
    for (const auto& p : pictures) {
      const std::string path = (std::filesystem::path(a->dir) / p.file).string();
      formats::check_output_path(path, inputs);
      const auto bytes = render::encode_png(p.image);
      formats::write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
      std::cout << "wrote " << path << " (" << p.image.width << "x" << p.image.height << ", " << bytes.size() / 1024
                << " KiB): " << p.what << "\n";
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "rendered " << pictures.size() << " pictures in " << s << " s\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
