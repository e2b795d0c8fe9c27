// teamgrasp-bench render: the ray tracer on the chair's plan. The plan is made
// once through the real CLI (coarse precompute, seed 1, 2 threads; `plan
// --seed 1`) in a temporary folder, the scene built once; then, for every
// operation and thread count, --repetitions times: (a) the Tracer for the
// operation's view (Embree BVH of the environment and the view), (b)
// Tracer::render at --size with labels, (c) encode_png. Reported as the median
// (min..max) of each and of their sum, the rays/s of (b), and whether the PNG
// bytes are the same at every thread count (the subcommand fails if not).
#include <tbb/global_control.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "bench.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "render/raytrace.hpp"
#include "render/scene.hpp"

namespace teamgrasp::bench {

using Clock = std::chrono::steady_clock;

namespace {

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of the whole process (every thread), seconds.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A fresh folder under the system's temporary folder, removed with its contents at scope exit.
struct TempDir {
  std::string path;
  TempDir() {
    std::string t = (std::filesystem::temp_directory_path() / "teamgrasp-bench-render-XXXXXX").string();
    if (!mkdtemp(t.data())) throw std::runtime_error("cannot make a temporary folder");
    path = t;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

std::string ms(const Summary& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.4g (%.4g..%.4g)", s.median * 1e3, s.min * 1e3, s.max * 1e3);
  return buf;
}

void check_args(const RenderArgs& a, int& width, int& height) {
  if (a.repetitions < 1) throw std::runtime_error("--repetitions must be at least 1");
  if (a.threads.empty()) throw std::runtime_error("--threads needs at least one thread count");
  for (const int t : a.threads)
    if (t < 1) throw std::runtime_error("--threads: thread counts must be at least 1");
  render::parse_size(a.size, "--size", width, height);
}

// The chair's plan, made through the real CLI in a temporary folder.
struct ChairPlan {
  std::string precompute_cmd, plan_cmd, plan_path;
  double precompute_s = 0, plan_s = 0;
};

ChairPlan make_chair_plan(const TempDir& tmp, const std::string& problem_path) {
  ChairPlan p;
  const std::string cache = tmp.path + "/chair-coarse.tgc";
  p.plan_path = tmp.path + "/plan.json";
  p.precompute_cmd = teamgrasp_exe() + " precompute '" + problem_path + "' -o '" + cache +
                     "' --resolution coarse --seed 1 --threads 2";
  p.plan_cmd = teamgrasp_exe() + " plan '" + cache + "' -o '" + p.plan_path + "' --seed 1";
  std::string log;
  auto t0 = Clock::now();
  if (run_command(p.precompute_cmd, &log) != 0) throw std::runtime_error("precompute failed:\n" + log);
  p.precompute_s = secs(t0);
  t0 = Clock::now();
  if (run_command(p.plan_cmd, &log) != 0) throw std::runtime_error("plan failed:\n" + log);
  p.plan_s = secs(t0);
  return p;
}

// The source the program was built from (the context has no commit), and whether its tracked files are modified.
void source_state(std::string& commit, bool& modified) {
  std::string dirty;
  run_command("git -C '" TEAMGRASP_SOURCE_DIR "' rev-parse --short HEAD", &commit);
  run_command("git -C '" TEAMGRASP_SOURCE_DIR "' status --porcelain --untracked-files=no", &dirty);
  while (!commit.empty() && (commit.back() == '\n' || commit.back() == '\r')) commit.pop_back();
  modified = !dirty.empty();
}

nlohmann::json render_json(const RenderArgs& a, int width, int height, const std::string& font,
                           const std::string& problem_path, const ChairPlan& plan, double scene_s) {
  std::string commit;
  bool modified = false;
  source_state(commit, modified);
  return {{"bench", "render"},
          {"context", context()},
          {"source_commit", commit},
          {"source_tree_modified", modified},
          {"repetitions", a.repetitions},
          {"width", width},
          {"height", height},
          {"labels", true},
          {"label_font", font},
          {"threads", a.threads},
          {"problem", problem_path},
          {"precompute_command", plan.precompute_cmd},
          {"plan_command", plan.plan_cmd},
          {"precompute_s", plan.precompute_s},
          {"plan_s", plan.plan_s},
          {"build_scene_s", scene_s},
          {"rays_per_pixel_upper_bound", 2},
          {"note",
           "rays/s counts 2 rays per pixel (the primary ray and one shadow ray), an upper bound: sky pixels "
           "and surfaces facing away from the sun cast no shadow ray; render time includes the labels. "
           "render_cpu_over_wall: the process's CPU time over the wall time of (b), the cores it got "
           "(below the thread count when the machine is shared)"}};
}

// Warm-up, untimed: the Embree device, the font, the first-touch of the allocator.
void warm_up(const render::PlanScene& scene, int width, int height, int threads) {
  const render::Tracer tr(scene, scene.operations.at(0));
  render::RenderOptions o;
  o.width = width;
  o.height = height;
  o.threads = threads;
  (void)render::encode_png(tr.render(o));
}

// One thread count's measurements of one operation over the repetitions.
struct PerThreads {
  std::vector<double> build, render, png, total, render_cores;
  std::vector<std::uint8_t> bytes;
  bool repeatable = true;
  std::size_t triangles = 0;
};

// Every repetition at every thread count: (a) the tracer, (b) render, (c) encode_png, timed.
std::vector<PerThreads> time_operation(const render::PlanScene& scene, const render::View& view, const RenderArgs& a,
                                       int width, int height) {
  std::vector<PerThreads> per(a.threads.size());
  // Repetitions outside, thread counts inside: drift of the machine's speed hits every count alike.
  for (int rep = 0; rep < a.repetitions; ++rep)
    for (std::size_t k = 0; k < a.threads.size(); ++k) {
      const int T = a.threads[k];
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(T));
      render::RenderOptions o;
      o.width = width;
      o.height = height;
      o.threads = T;
      o.labels = true;
      const auto ta = Clock::now();
      auto tracer = std::make_unique<render::Tracer>(scene, view);
      const auto tb = Clock::now();
      const double cpu0 = cpu_seconds();
      const render::Image img = tracer->render(o);
      const double cpu1 = cpu_seconds();
      const auto tc = Clock::now();
      std::vector<std::uint8_t> png = render::encode_png(img);
      const auto td = Clock::now();
      auto& p = per[k];
      p.build.push_back(std::chrono::duration<double>(tb - ta).count());
      p.render.push_back(std::chrono::duration<double>(tc - tb).count());
      p.png.push_back(std::chrono::duration<double>(td - tc).count());
      p.total.push_back(std::chrono::duration<double>(td - ta).count());
      p.render_cores.push_back((cpu1 - cpu0) / std::max(1e-9, p.render.back()));
      p.triangles = tracer->triangles();
      if (rep == 0) p.bytes = std::move(png);
      else if (png != p.bytes) p.repeatable = false;
      tracer.reset();  // the BVH's release is not timed
    }
  return per;
}

// One line per thread count, and its JSON run.
nlohmann::json report_threads(const render::View& view, int threads, const PerThreads& p, double rays) {
  const Summary sa = summarize(p.build), sb = summarize(p.render), sc = summarize(p.png), st = summarize(p.total);
  const Summary cores = summarize(p.render_cores);
  char mrays[64];
  std::snprintf(mrays, sizeof mrays, "%.3g (%.3g..%.3g)", rays / sb.median * 1e-6, rays / sb.max * 1e-6,
                rays / sb.min * 1e-6);
  std::printf("%-20s %3d %10zu  %-26s %-26s %-26s %-26s %-22s %.2f (%.2f..%.2f)\n", view.name.c_str(), threads,
              p.triangles, ms(sa).c_str(), ms(sb).c_str(), ms(sc).c_str(), ms(st).c_str(), mrays, cores.median,
              cores.min, cores.max);
  return {{"threads", threads},
          {"triangles", p.triangles},
          {"tracer_build_s", to_json(sa)},
          {"render_s", to_json(sb)},
          {"encode_png_s", to_json(sc)},
          {"total_s", to_json(st)},
          {"rays_per_s_upper_bound",
           {{"at_median", rays / sb.median}, {"at_max_time", rays / sb.max}, {"at_min_time", rays / sb.min}}},
          {"render_cpu_over_wall", to_json(cores)},
          {"png_repeatable", p.repeatable}};
}

// The speed-ups from the first thread count to each other one (medians).
void report_speedups(const RenderArgs& a, const std::vector<PerThreads>& per, nlohmann::json& jo) {
  for (std::size_t k = 1; k < a.threads.size(); ++k) {
    const double r = summarize(per[0].total).median / summarize(per[k].total).median;
    const double rr = summarize(per[0].render).median / summarize(per[k].render).median;
    const double rb = summarize(per[0].build).median / summarize(per[k].build).median;
    std::printf("%-20s     speed-up %d -> %d threads (medians): total %.2f, render %.2f, tracer/BVH %.2f\n", "",
                a.threads[0], a.threads[k], r, rr, rb);
    jo["speedup"].push_back({{"from_threads", a.threads[0]}, {"to_threads", a.threads[k]}, {"total", r},
                             {"render", rr}, {"tracer_build", rb}});
  }
}

// Operation op: timed, its picture written, reported; returns whether its PNG bytes are the same everywhere.
bool render_operation(const render::PlanScene& scene, std::size_t op, const RenderArgs& a, int width, int height,
                      nlohmann::json& j) {
  const auto& view = scene.operations[op];
  const std::vector<PerThreads> per = time_operation(scene, view, a, width, height);
  bool identical = true;
  for (const auto& p : per) identical = identical && p.repeatable && p.bytes == per[0].bytes;
  const std::string file = std::to_string(op + 1) + "_" + render::file_safe(view.name) + ".png";
  std::filesystem::create_directories(a.out + "/render");
  write_text(a.out + "/render/" + file, std::string(per[0].bytes.begin(), per[0].bytes.end()));

  nlohmann::json jo{{"operation", view.name},
                    {"title", view.title},
                    {"picture", "render/" + file},
                    {"png_bytes", per[0].bytes.size()},
                    {"png_identical_across_threads_and_repetitions", identical}};
  const double rays = 2.0 * width * height;
  for (std::size_t k = 0; k < a.threads.size(); ++k) jo["runs"].push_back(report_threads(view, a.threads[k], per[k], rays));
  report_speedups(a, per, jo);
  std::printf("%-20s     PNG %zu bytes, %s\n", "", per[0].bytes.size(),
              a.threads.size() < 2 ? "(one thread count: nothing to compare)"
              : identical          ? "identical bytes at every thread count and repetition"
                                   : "BYTES DIFFER between thread counts or repetitions");
  j["operations"].push_back(jo);
  return identical;
}

}  // namespace

int run_render(const RenderArgs& a) {
  int width = 0, height = 0;
  check_args(a, width, height);
  TempDir tmp;
  const std::string problem_path = TEAMGRASP_SOURCE_DIR "/examples/chair/problem.json";
  const ChairPlan plan_made = make_chair_plan(tmp, problem_path);

  const auto pb = formats::load_problem(problem_path, formats::LoadOptions{.package_path = {}, .visuals = true});
  const auto plan = formats::read_plan(plan_made.plan_path);
  const auto t0 = Clock::now();
  const auto scene = render::build_scene(pb, plan);
  const double scene_s = secs(t0);
  const std::string font = render::label_font();
  nlohmann::json j = render_json(a, width, height, font, problem_path, plan_made, scene_s);
  std::printf("render: the chair's plan (%zu operations), %dx%d with labels%s, %d repetitions; median (min..max)\n",
              scene.operations.size(), width, height, font.empty() ? " (no font found: no text drawn)" : "",
              a.repetitions);
  std::printf("  plan made in %.2f s (precompute) + %.2f s (plan); scene built once in %.3f s\n", plan_made.precompute_s,
              plan_made.plan_s, scene_s);
  warm_up(scene, width, height, a.threads.back());

  std::printf("%-20s %3s %10s  %-26s %-26s %-26s %-26s %-22s %s\n", "operation", "T", "triangles", "(a) tracer/BVH ms",
              "(b) render ms", "(c) encode_png ms", "total ms", "(b) Mrays/s (<=)", "(b) cores busy");
  bool all_identical = true;
  for (std::size_t op = 0; op < scene.operations.size(); ++op)
    all_identical = render_operation(scene, op, a, width, height, j) && all_identical;
  j["png_identical_across_threads"] = all_identical;
  write_json(a.out + "/render.json", j);
  std::printf("wrote %s/render.json and the pictures in %s/render/\n", a.out.c_str(), a.out.c_str());
  if (!all_identical) {
    std::fprintf(stderr, "teamgrasp-bench: error: the PNG bytes differ between thread counts or repetitions\n");
    return 1;
  }
  return 0;
}

}  // namespace teamgrasp::bench
