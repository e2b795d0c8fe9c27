// teamgrasp-bench: throughput benchmarks and the seed paper's experiment.
// Every subcommand prints a table and writes JSON (with the machine, build
// type, program version and seeds) under --out.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "bench.hpp"

int main(int argc, char** argv) {
  using namespace teamgrasp::bench;
  CLI::App app{"teamgrasp-bench: benchmarks of teamgrasp against the seed paper and reference libraries"};
  app.require_subcommand(1);
  std::string out = "bench-out";
  app.add_option("--out", out, "folder for the JSON, SVG and PNG results")->capture_default_str();
  PaperArgs paper;
  auto* p = app.add_subcommand("paper", "The seed's chair experiment: 10 seeds of Alg. 1, naive, exact, portfolio");
  p->add_option("--cache", paper.cache, "chair cache to use (default: made at the default resolution)");
  p->add_option("--runs", paper.runs, "runs (seeds 1..runs)")->capture_default_str();
  p->add_option("--time-limit", paper.time_limit, "seconds per run")->capture_default_str();
  BlockArgs blocks;
  auto* ik = app.add_subcommand("ik", "The extras against KDL's LMA on the youBot and realstyle, then TRAC-IK's protocol "
                                      "(ours against KDL NR_JL, 5 ms per pose) on the youBot, realstyle, 7- and 8-joint "
                                      "chains; --poses reachable poses per model (bench_ik, a process without OMPL)");
  ik->add_flag("--protocol-only", blocks.protocol_only, "only TRAC-IK's protocol, not the LMA extras");
  ik->add_option("--poses", blocks.ik_poses, "targets per model (TRAC-IK's protocol: 10,000)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  auto* col = app.add_subcommand("collision", "Our pair test and unary filters against FCL on the chair's configurations");
  auto* csp = app.add_subcommand("csp", "Our exact optimum against MiniZinc + Gecode on the chair's coarse and default "
                                        "CSPs and the hard instances, with and without loading, process start and flattening");
  csp->add_option("--cap", blocks.cap, "seconds per MiniZinc, Gecode and plan_exact run")
      ->check(CLI::PositiveNumber)->capture_default_str();
  csp->add_option("--only", blocks.only, "only the cases whose name matches this regular expression (chair-coarse, hard/...)");
  bool no_wasm = false;
  csp->add_flag("--no-wasm", no_wasm, "skip MiniZinc's WebAssembly build (npm package minizinc: Chuffed, COIN-BC, HiGHS, Gecode)");
  auto* pre = app.add_subcommand("precompute", "Grasps/s, IK/s, pair tests/s and totals at 1 and 2 threads");
  for (auto* c : {ik, col, csp, pre}) {
    c->add_option("--repetitions", blocks.repetitions)->check(CLI::Range(1, 1000))->capture_default_str();
    c->add_option("--seed", blocks.seed, "random seed of the poses, pairs and configurations")->capture_default_str();
  }
  ScalingArgs scaling;
  auto* sc = app.add_subcommand("scaling", "Generated sequences and trees of N operations, every algorithm");
  sc->add_option("--sizes", scaling.sizes, "numbers of operations")->capture_default_str();
  sc->add_option("--cap", scaling.cap, "seconds per planning run")->capture_default_str();
  sc->add_option("--repetitions", scaling.repetitions, "runs of every algorithm (seeds 1..R), in a shuffled order")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sc->add_option("--resolution", scaling.resolution, "precompute resolution: coarse (60 values per variable) or default (2,000)")
      ->check(CLI::IsMember({"coarse", "default"}))->capture_default_str();
  bool chains_only = false;
  sc->add_flag("--chains-only", chains_only, "skip the trees");
  bool trees_only = false;
  sc->add_flag("--trees-only", trees_only, "skip the chains");
  RegraspArgs regrasp;
  auto* rg = app.add_subcommand("regrasp", "The regrasp stage (stable_placements, build_regrasp_graphs) on meshes of 1k-100k triangles");
  rg->add_option("--triangles", regrasp.triangles, "mesh sizes (triangles, about)")->capture_default_str();
  rg->add_option("--repetitions", regrasp.repetitions)->capture_default_str();
  rg->add_option("--resolution", regrasp.resolution, "precompute resolution of the grasps and values")
      ->check(CLI::IsMember({"coarse", "default", "fine"}))->capture_default_str();
  RenderArgs render;
  auto* rd = app.add_subcommand("render", "The ray tracer on the chair's plan: tracer (BVH) build, render, encode_png per "
                                          "operation at 1 and 2 threads; same PNG bytes at every thread count");
  rd->add_option("--repetitions", render.repetitions)->check(CLI::PositiveNumber)->capture_default_str();
  rd->add_option("--size", render.size, "picture size WxH")->capture_default_str();
  rd->add_option("--threads", render.threads, "thread counts (the first is the speed-up's base)")
      ->check(CLI::Range(1, 1024))->capture_default_str();
  MotionBenchArgs motion;
  auto* mo = app.add_subcommand("motion", "The motion stage on the chair, the tree and the cluttered chair: planning time, "
                                          "path length, makespan, validate's re-check");
  mo->add_option("--repetitions", motion.repetitions, "seeds 1..R")->check(CLI::Range(1, 1000))->capture_default_str();
  mo->add_option("--threads", motion.threads, "threads planning moves side by side")->check(CLI::Range(1, 64))->capture_default_str();
  mo->add_option("--resolution", motion.resolution, "precompute resolution of the plans' caches")
      ->check(CLI::IsMember({"coarse", "default"}))
      ->capture_default_str();
  HardArgs hard;
  auto* hd = app.add_subcommand("hard", "Hard synthetic CSPs with known optima > 0 (bench/instances): exact, naive, "
                                        "Alg. 1, portfolio and the brute-force oracle, the shape of the seed's Table I");
  hd->add_option("--cap", hard.cap, "seconds per run, the same for every algorithm")->check(CLI::PositiveNumber)->capture_default_str();
  hd->add_option("--runs", hard.runs, "runs per algorithm (seeds 1..runs)")->check(CLI::Range(1, 1000))->capture_default_str();
  bool full = false;
  hd->add_option("--only", hard.only, "only the rows whose name matches this regular expression (chain-7x3, cluttered_chair, ...)");
  hd->add_flag("--full", full, "the full Table I: --cap 300 --runs 10 (hours: bench/README.md, \"hard\")");
  OnlineArgs online;
  auto* on = app.add_subcommand("online", "Online figures cold and warm on the default chair and the cluttered chair (coarse, "
                                          "optimum 1): bench_online and bench_planner on each, drop_caches as root");
  on->add_option("--runs", online.runs, "timed runs per measurement (bench_online)")->check(CLI::Range(1, 10000))->capture_default_str();
  on->add_option("--requests", online.requests, "requests per latency measurement (bench_planner)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  on->add_option("--chair-resolution", online.chair_resolution, "precompute resolution of the chair's cache")
      ->check(CLI::IsMember({"coarse", "default"}))->capture_default_str();
  bool no_drop = false;
  on->add_flag("--no-drop-caches", no_drop, "skip the arm after /proc/sys/vm/drop_caches (it empties the whole page cache)");
  bool no_geometry = false;
  hd->add_flag("--no-geometry", no_geometry, "skip the cluttered chair (its precompute)");
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out);
    paper.out = blocks.out = scaling.out = regrasp.out = render.out = hard.out = motion.out = online.out = out;
    online.drop_caches = !no_drop;
    scaling.trees = !chains_only;
    scaling.chains = !trees_only;
    if (app.got_subcommand("paper")) return run_paper(paper);
    if (app.got_subcommand("ik")) {
      // In bench_ik, which loads no OMPL (bench/driver/ik_main.cpp says why).
      std::vector<std::string> args = {BENCH_IK_BIN, "--out", out, "--repetitions", std::to_string(blocks.repetitions),
                                       "--seed", std::to_string(blocks.seed), "--poses", std::to_string(blocks.ik_poses)};
      if (blocks.protocol_only) args.push_back("--protocol-only");
      std::vector<char*> av;
      for (auto& s : args) av.push_back(s.data());
      av.push_back(nullptr);
      std::cout.flush();
      ::execv(av[0], av.data());
      throw std::runtime_error(std::string("cannot run ") + BENCH_IK_BIN + ": " + std::strerror(errno));
    }
    if (app.got_subcommand("collision")) return run_collision(blocks);
    blocks.wasm = !no_wasm;
    if (app.got_subcommand("csp")) return run_csp(blocks);
    if (app.got_subcommand("precompute")) return run_precompute(blocks);
    if (app.got_subcommand("scaling")) return run_scaling(scaling);
    if (app.got_subcommand("regrasp")) return run_regrasp(regrasp);
    if (app.got_subcommand("render")) return run_render(render);
    hard.geometry = !no_geometry;
    if (full) hard.cap = 300, hard.runs = 10;
    if (app.got_subcommand("hard")) return run_hard(hard);
    if (app.got_subcommand("motion")) return run_motion(motion);
    if (app.got_subcommand("online")) return run_online(online);
  } catch (const std::exception& e) {
    std::cerr << "teamgrasp-bench: error: " << e.what() << "\n";
    return 3;
  }
  return 3;
}
